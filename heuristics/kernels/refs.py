"""The granular kernels' instance and state as numba structrefs (imported on first use).

A structref passes to a compiled kernel as one pointer, where the namedtuples of
:mod:`.layout` would pass 12 and 19 arrays: a kernel with 31 array arguments takes about
a second to compile, and the whole set several minutes on a fresh cache. A structref
here holds the namedtuple's own arrays (no copies); Python reads the fields from that
namedtuple, kept on the proxy, so no compiled getter runs outside the kernels.
"""

from __future__ import annotations

from typing import Any

from numba.core import types
from numba.experimental import structref

from dcr_opt.compiled import jit

from .layout import Data, State


class _Unliteral(types.StructRef):
    def preprocess_fields(self, fields: Any) -> tuple:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


@structref.register
class DataType(_Unliteral):
    """numba type of a :class:`DataRef`."""


@structref.register
class StateType(_Unliteral):
    """numba type of a :class:`StateRef`."""


class _Fields(structref.StructRefProxy):
    """A structref whose fields Python reads from the namedtuple it was made of."""

    __slots__ = ("fields",)

    def __getattr__(self, name: str) -> Any:
        try:
            fields = object.__getattribute__(self, "fields")
        except AttributeError:
            raise AttributeError(name) from None
        return getattr(fields, name)


class DataRef(_Fields):
    """The kernels' :data:`.layout.Data`."""


class StateRef(_Fields):
    """The kernels' :data:`.layout.State`."""


structref.define_proxy(DataRef, DataType, list(Data._fields))
structref.define_proxy(StateRef, StateType, list(State._fields))


@jit
def _data_ref(dist, sym, cand, is_cand, near, rev_ptr, rev_idx, cov_ptr, cov_idx, by_ptr,
              by_idx, packets):
    return DataRef(dist, sym, cand, is_cand, near, rev_ptr, rev_idx, cov_ptr, cov_idx, by_ptr,
                   by_idx, packets)


@jit
def _state_ref(route, meta, fmeta, pos, inroute, cnt, gain, ext, ea, eb, dirty, touched, tmark,
               queue, inq, blocked, noise, mark, buf, drop):
    return StateRef(route, meta, fmeta, pos, inroute, cnt, gain, ext, ea, eb, dirty, touched,
                    tmark, queue, inq, blocked, noise, mark, buf, drop)


def _made(ctor: Any, arrays: Any) -> Any:
    """``ctor(*arrays)``, the namedtuple kept on the proxy for Python to read."""
    ref = ctor(*arrays)
    ref.fields = arrays
    return ref


def make_data(data: Data) -> DataRef:
    """The structref of a :data:`.layout.Data` (its arrays shared, not copied)."""
    return _made(_data_ref, data)


def make_state(state: State) -> StateRef:
    """The structref of a :data:`.layout.State` (its arrays shared, not copied)."""
    return _made(_state_ref, state)
