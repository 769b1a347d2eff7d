"""Output folders of the commands (gap reports, longevity runs)."""

from __future__ import annotations

from pathlib import Path

from .errors import DcrError


def out_dir(path: str | Path) -> Path:
    """An output folder, made if missing; a one-line error when a file is in the way."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DcrError(f"--out {p}: a file is in the way (give a folder)")
    p.mkdir(parents=True, exist_ok=True)
    return p
