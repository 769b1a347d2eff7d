"""Where numba keeps the compiled heuristics kernels, and the ``jit`` decorator they use.

numba's own default writes its cache beside the source module: in a regular install that is
inside ``site-packages/dcr_opt/heuristics/__pycache__``, which outlives ``pip uninstall``
and once shadowed a later editable install. Here the cache goes where a user cache belongs:

1. ``$DCR_OPT_CACHE_DIR/numba`` when that variable is set;
2. else ``$NUMBA_CACHE_DIR`` when the user set numba's own variable;
3. else ``$XDG_CACHE_HOME/dcr-opt/numba`` (default ``~/.cache/dcr-opt/numba``);

and, when that folder cannot be written, a per-user folder in the temporary directory.
It is never inside the installed package.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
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
            path.mkdir(parents=True, exist_ok=True)
        config.CACHE_DIR = str(path)
        _configured = str(path)
    return _configured


def jit(func: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit(cache=True)`` with the cache in :func:`cache_dir`."""
    configure_numba()
    import numba

    return numba.njit(cache=True)(func)
