"""matplotlib with the Agg back end, the figure-saving helper, and one style per method
(imported only when a command writes figures).

A method label (``lazy/scip+ils``, ``ils[iterations=200]``) is drawn in the colour of its
method *family* (``lazy``, ``mtz``, ``ils`` ...), with a line style (or bar hatch) per
solver and a marker per warm start, so that 12 or more labels stay apart.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plt", "save", "style", "hatch"]

#: Colours of the method families; an unknown family takes the next free one.
FAMILY_COLOURS = {
    "greedy1": "#7f7f7f", "greedy2": "#bcbd22", "yang": "#8c564b", "yang-packets": "#c49c94",
    "marl": "#9467bd", "ils": "#2ca02c", "mtz": "#1f77b4", "mtz-dl": "#17becf",
    "lazy": "#d62728", "scf": "#ff7f0e", "mcf": "#e377c2",
}
_SPARE = ["#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#e6550d"]
SOLVER_STYLES = {None: "-", "highs": "-", "cbc": "--", "scip": ":", "gurobi": "-."}
SOLVER_HATCHES = {None: "", "highs": "", "cbc": "//", "scip": "..", "gurobi": "xx"}
_LABEL = re.compile(r"^(?P<method>[^/\[+]+)(\[[^\]]*\])?(/(?P<solver>[^+]+))?(\+(?P<warm>.+))?$")


def parse_label(label: str) -> tuple[str, str | None, str | None]:
    """(method, solver, warm start) of a label such as ``lazy/scip+ils``."""
    m = _LABEL.match(label)
    if m is None:
        return label, None, None
    return m["method"], m["solver"], m["warm"]


def style(label: str) -> dict[str, Any]:
    """matplotlib line keywords for a method label: colour by family, line style by solver,
    a marker when warm-started."""
    method, solver, warm = parse_label(label)
    if method not in FAMILY_COLOURS:
        FAMILY_COLOURS[method] = _SPARE[len(FAMILY_COLOURS) % len(_SPARE)]
    return {"color": FAMILY_COLOURS[method], "linestyle": SOLVER_STYLES.get(solver, "-."),
            "marker": None if warm is None else "o", "markevery": 0.2 if warm else None,
            "markersize": 3.5}


def hatch(label: str) -> str:
    """Bar hatch of a label's solver (bars take the colour of :func:`style`)."""
    return SOLVER_HATCHES.get(parse_label(label)[1], "oo")


def save(fig, path: Path, dpi: int = 110) -> Path:
    """Lay out, write and close a figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
