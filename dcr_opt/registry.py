"""Registries of methods (heuristics and exact formulations) and solver back ends.

Methods and solvers register themselves by name with the decorators below; the
built-in ones live in :mod:`dcr_opt.heuristics` and :mod:`dcr_opt.models` and are
imported the first time a registry is read. Nothing dispatches with if/elif chains.

Examples
--------
>>> from dcr_opt.registry import get_method
>>> get_method("greedy2").kind.value
'heuristic'
"""

from __future__ import annotations

import enum
import importlib
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .errors import SolverUnavailableError, UnknownNameError

#: Modules whose import registers the built-in methods and solvers.
BUILTIN_MODULES = ("dcr_opt.heuristics", "dcr_opt.models")


class MethodKind(str, enum.Enum):
    """A heuristic returns a validated route; an exact method also a bound and a proof."""

    HEURISTIC = "heuristic"
    EXACT = "exact"


@dataclass(frozen=True)
class MethodSpec:
    """A registered method.

    ``func(instance, problem, budget, **options) -> Result``; ``budget`` is a distance.
    ``options`` names the keyword options the method accepts (others are refused).
    """

    name: str
    func: Callable[..., Any]
    kind: MethodKind
    summary: str
    options: frozenset[str] = field(default_factory=frozenset)
    randomized: bool = False
    #: Called by ``solve()`` before the clock starts: compiles or loads compiled kernels,
    #: so that ``runtime_s`` measures the algorithm. Receives the call's options.
    prepare: Callable[[dict[str, Any]], None] | None = None
    #: The count option of an open-ended search (``"iterations"``, ``"episodes"``): given a
    #: time limit and no count, the method runs until the limit; with neither, it runs
    #: ``default_count``.
    until_limit: str | None = None
    default_count: int | None = None


@dataclass(frozen=True)
class SolverSpec:
    """A registered MIP solver back end; ``probe()`` returns ``None`` or why it is missing.

    ``entry`` (``"module:attribute"``) names a factory that is imported on first use, so
    listing solvers imports no solver; ``in_tree`` then says what the factory would tell.
    """

    name: str
    _factory: Callable[..., Any] | None
    probe: Callable[[], str | None]
    summary: str
    entry: str | None = None
    in_tree: bool | None = None

    @property
    def factory(self) -> Callable[..., Any]:
        if self._factory is None:
            module, _, attr = str(self.entry).partition(":")
            object.__setattr__(self, "_factory", getattr(importlib.import_module(module), attr))
        return self._factory

    def availability(self) -> str | None:
        return self.probe()

    @property
    def separates_in_tree(self) -> bool:
        """Whether the back end separates cuts inside its own tree (it implements
        ``set_separation`` of :class:`dcr_opt.models.backend.SeparatingBackend`)."""
        if self.in_tree is not None:
            return self.in_tree
        return callable(getattr(self.factory, "set_separation", None))

    def require(self) -> None:
        why = self.probe()
        if why is not None:
            raise SolverUnavailableError(f"solver {self.name!r} is not available: {why}")


_METHODS: dict[str, MethodSpec] = {}
_REPAIR: list[tuple[Callable[..., Any], Callable[[], None] | None]] = []
_SOLVERS: dict[str, SolverSpec] = {}
_loaded = False
#: Held while the built-ins are imported: a Dask worker runs tasks on several threads, and a
#: thread must never read a half-filled registry.
_LOCK = threading.RLock()


def register_method(name: str, *, kind: MethodKind | str, summary: str,
                    options: tuple[str, ...] = (),
                    randomized: bool = False,
                    prepare: Callable[[dict[str, Any]], None] | None = None,
                    until_limit: str | None = None, default_count: int | None = None
                    ) -> Callable[[Callable], Callable]:
    """Decorator registering ``func`` as method ``name``."""
    if until_limit is not None and (until_limit not in options or default_count is None):
        raise ValueError(f"until_limit {until_limit!r} must be one of the options, with a "
                         "default_count")
    try:
        kind = MethodKind(kind)
    except ValueError:
        raise ValueError(f"kind must be 'heuristic' or 'exact', got {kind!r}") from None

    def deco(func: Callable) -> Callable:
        with _LOCK:
            if name in _METHODS and _METHODS[name].func is not func:
                raise ValueError(f"method {name!r} is already registered")
            _METHODS[name] = MethodSpec(name, func, kind, summary, frozenset(options),
                                        randomized, prepare, until_limit, default_count)
        return func

    return deco


def register_solver(name: str, *, probe: Callable[[], str | None], summary: str
                    ) -> Callable[[Callable], Callable]:
    """Decorator registering a solver back-end factory under ``name``."""

    def deco(factory: Callable) -> Callable:
        with _LOCK:
            if name in _SOLVERS and _SOLVERS[name]._factory is not factory:
                raise ValueError(f"solver {name!r} is already registered")
            _SOLVERS[name] = SolverSpec(name, factory, probe, summary)
        return factory

    return deco


def register_solver_entry(name: str, entry: str, *, probe: Callable[[], str | None],
                          summary: str, in_tree: bool) -> None:
    """Register a solver whose factory ``entry`` (``"module:attribute"``) is imported only
    when a run needs it (the built-in back ends: listing them costs no Pyomo import)."""
    with _LOCK:
        if name in _SOLVERS and _SOLVERS[name].entry != entry:
            raise ValueError(f"solver {name!r} is already registered")
        _SOLVERS[name] = SolverSpec(name, None, probe, summary, entry, in_tree)


def register_route_repair(prepare: Callable[[], None] | None = None
                          ) -> Callable[[Callable], Callable]:
    """Decorator registering the route repair of the exact methods' cut loop and primal
    heuristic: ``func(instance, problem, budget, route)`` returns ``route`` (indices, or
    None) dropped to the budget and made locally optimal; ``prepare()`` compiles what it
    needs, off the clock. The heuristics register theirs; the exact driver asks for it
    here, so it never imports the heuristics itself."""

    def deco(func: Callable) -> Callable:
        with _LOCK:
            _REPAIR[:] = [(func, prepare)]
        return func

    return deco


def route_repair() -> Callable[..., Any]:
    """The registered route repair (see :func:`register_route_repair`)."""
    _load_builtins()
    if not _REPAIR:
        raise LookupError("no route repair is registered (dcr_opt.heuristics registers one)")
    return _REPAIR[0][0]


def prepare_route_repair() -> None:
    """Compile (or load) the registered route repair's kernels."""
    _load_builtins()
    if _REPAIR and _REPAIR[0][1] is not None:
        _REPAIR[0][1]()


def _load_builtins() -> None:
    """Import the built-in methods and solvers once; other threads wait until it is done."""
    global _loaded
    if _loaded:
        return
    with _LOCK:
        if not _loaded:
            for mod in BUILTIN_MODULES:
                importlib.import_module(mod)
            _loaded = True


#: The solver of exact methods when none is named: SCIP separates GSECs in its own tree
#: (the only in-tree branch-and-cut here without a licence) and proves the most at scale;
#: ``highs``' re-solve loop is often as fast on 100-sensor fields (docs/models.md).
DEFAULT_SOLVER = "scip"


def methods() -> dict[str, MethodSpec]:
    _load_builtins()
    return dict(sorted(_METHODS.items()))


def solvers() -> dict[str, SolverSpec]:
    _load_builtins()
    return dict(sorted(_SOLVERS.items()))


def get_method(name: str) -> MethodSpec:
    table = methods()
    try:
        return table[name]
    except KeyError:
        raise UnknownNameError(f"unknown method {name!r} (known: {', '.join(table)})") from None


def get_solver(name: str) -> SolverSpec:
    table = solvers()
    try:
        return table[name]
    except KeyError:
        known = ", ".join(table) or "none"
        raise UnknownNameError(f"unknown solver {name!r} (known: {known})") from None
