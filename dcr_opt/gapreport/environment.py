"""What a run ran on: the toolkit's version and commit, the solver stack's versions, the
CPU and its cores. Read once per process (package metadata, no solver imported) and stored
with every run, so a report says where its numbers come from even when a Dask cluster ran
them."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

#: Packages whose versions a report states: the toolkit, the solver stack and the kernels.
PACKAGES = ("dcr-opt", "pyomo", "highspy", "pyscipopt", "pulp", "numba", "numpy", "cvxpy")


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _commit() -> str | None:
    """The git commit of the source tree this package runs from (an editable install or a
    checkout), with ``+dirty`` when it has uncommitted changes; None elsewhere."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
                              capture_output=True, text=True, timeout=5, check=True)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


@functools.lru_cache(maxsize=1)
def describe() -> dict[str, Any]:
    """This process's environment (computed once)."""
    return {"versions": {p: v for p in PACKAGES if (v := _version(p)) is not None},
            "commit": _commit(), "python": platform.python_version(), "cpu": _cpu_model(),
            "cores": os.cpu_count() or 1, "os": f"{platform.system()} {platform.release()}"}
