"""How a stored run is named in tables and figures (shared by the report, its headline
and its figures)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .rows import RunRow


def method_label(row: RunRow) -> str:
    """``method[options]/solver+warm_start``, e.g. ``lazy/scip+ils``, ``ils[iterations=9]``."""
    label = row.method
    if row.options:
        label += "[" + ",".join(f"{k}={v}" for k, v in sorted(row.options.items())) + "]"
    if row.solver:
        label += f"/{row.solver}"
    if row.warm_start not in (None, "none"):
        label += f"+{row.warm_start}"
    return label
