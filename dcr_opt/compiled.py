"""Where numba keeps the compiled heuristics kernels, and the ``jit`` decorator they use.

numba's own default writes its cache beside the source module: in a regular install that is
inside ``site-packages/dcr_opt/heuristics/__pycache__``, which outlives ``pip uninstall``
and once shadowed a later editable install. Here the cache goes where a user cache belongs:

1. ``$DCR_OPT_CACHE_DIR/numba`` when that variable is set;
2. else ``$NUMBA_CACHE_DIR`` when the user set numba's own variable;
3. else ``$XDG_CACHE_HOME/dcr-opt/numba`` (default ``~/.cache/dcr-opt/numba``);

and, when that folder cannot be written, a per-user folder in the temporary directory;
within it, a folder named after the kernels' sources (:func:`kernels_digest`). It is never
inside the installed package.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any


def cache_dir() -> Path:
    """The folder of numba's compiled-kernel cache (see the module docstring)."""
    own = os.environ.get("DCR_OPT_CACHE_DIR")
    if own:
        return Path(own) / "numba"
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    if numba_dir:
        return Path(numba_dir)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dcr-opt" / "numba"


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


_configured: str | None = None


def configure_numba() -> str:
    """Point numba's cache at :func:`cache_dir` (once per process); return the folder."""
    global _configured
    if _configured is None:
        from numba.core import config

        path = cache_dir()
        if not _writable(path):
            path = Path(tempfile.gettempdir()) / f"dcr-opt-numba-{os.getuid()}"
        path = path / f"k-{kernels_digest()}"  # see kernels_digest
        path.mkdir(parents=True, exist_ok=True)
        config.CACHE_DIR = str(path)
        _configured = str(path)
    return _configured


#: numba's options for every kernel: cached, and releasing the GIL, so that ``ils
#: --threads 2`` runs two searches on two cores from Python threads (a kernel touches only
#: its arguments; numba's generator is per thread). Part of :func:`kernels_digest`.
JIT_OPTIONS = {"cache": True, "nogil": True}


class LazyKernel:
    """A kernel that imports numba and becomes a ``numba.njit(cache=True)`` dispatcher on its
    first call, so that importing a heuristic costs nothing until one runs.

    On the first call of any kernel, every kernel declared so far becomes a dispatcher, and
    the module globals that named a ``LazyKernel`` are rebound to it: a compiled kernel that
    calls another must see a dispatcher in its globals, not this wrapper.
    """

    def __init__(self, func: Callable[..., Any]) -> None:
        self.py_func = func
        self.dispatcher: Any = None
        functools.update_wrapper(self, func)

    def __call__(self, *args: Any) -> Any:
        if self.dispatcher is None:
            _materialize()
        return self.dispatcher(*args)


_PENDING: list[LazyKernel] = []
_LOCK = threading.Lock()


def _materialize() -> None:
    """Turn every pending kernel into a dispatcher and rebind the names that held one."""
    with _LOCK:
        _materialize_locked()


def _materialize_locked() -> None:
    configure_numba()
    import numba

    for k in _PENDING:
        k.dispatcher = numba.njit(**JIT_OPTIONS)(k.py_func)
    _PENDING.clear()
    for name, module in list(sys.modules.items()):
        if not name.startswith("dcr_opt") or module is None:
            continue
        for attr, value in list(vars(module).items()):
            if isinstance(value, LazyKernel) and value.dispatcher is not None:
                setattr(module, attr, value.dispatcher)


#: The modules that define compiled kernels (globs relative to the ``dcr_opt`` package, or
#: to a checkout's root): their sources, numba's and Python's versions name the cache folder.
KERNEL_MODULES = ("heuristics/kernels/*.py", "heuristics/marl_kernels.py", "models/min_cut.py")


def kernels_digest() -> str:
    """A digest of every kernel module's source, numba's and Python's versions.

    numba keys a cached kernel by its own file only: a kernel that calls a kernel of another
    module would be loaded stale after that module changed. The cache lives in a folder
    named after this digest, so any change of any kernel compiles them all again.
    """
    import hashlib
    from importlib import metadata

    h = hashlib.sha256(sys.version.encode())
    h.update(repr(sorted(JIT_OPTIONS.items())).encode())
    with contextlib.suppress(metadata.PackageNotFoundError):
        h.update(metadata.version("numba").encode())
    base = Path(__file__).resolve().parent
    for pattern in KERNEL_MODULES:
        for root in (base, base.parent):  # installed (dcr_opt/models) or a checkout (models/)
            found = sorted(root.glob(pattern))
            if found:
                for path in found:
                    h.update(path.name.encode())
                    h.update(path.read_bytes())
                break
    return h.hexdigest()[:16]


@contextlib.contextmanager
def compile_notice(what: str) -> Iterator[None]:
    """Say once on stderr that the kernels of ``what`` are being compiled, when this
    machine has not compiled these sources before (a marker in numba's cache folder, which
    is named after the sources), so a first run's 10-30 s of compilation does not look
    like a hang; silent afterwards."""
    folder = Path(configure_numba())
    marker = folder / f"compiled-{what}"
    if marker.exists():
        yield
        return
    print(f"dcr-opt: compiling the {what} kernels (first run with this version only; "
          f"cached in {folder})", file=sys.stderr, flush=True)
    yield
    with contextlib.suppress(OSError):
        marker.write_text("")


def jit(func: Callable[..., Any]) -> Any:
    """``numba.njit(**JIT_OPTIONS)`` with the cache in :func:`cache_dir`, compiled on first use
    (:class:`LazyKernel`); once numba is loaded, a new kernel is a dispatcher at once.

    No kernel asks numba to inline (``inline="always"``) or takes a slice assignment: both
    multiply the time to compile the kernels on a fresh cache several times over, and
    neither makes the search faster (docs/benchmarks.md).
    """
    if "numba" in sys.modules and _configured is not None and not _PENDING:
        import numba

        return numba.njit(**JIT_OPTIONS)(func)
    kernel = LazyKernel(func)
    _PENDING.append(kernel)
    return kernel
