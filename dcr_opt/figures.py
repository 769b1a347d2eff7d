"""matplotlib with the Agg back end, the figure-saving helper, and one style per method
(imported only when a command writes figures).

A method label (``lazy/scip+ils``, ``ils[iterations=200]``) is drawn in the colour of its
method *family* (``lazy``, ``mtz``, ``ils`` ...), with a line style (or bar hatch) per
solver and a marker per warm start, so that 12 or more labels stay apart.
"""

from __future__ import annotations

import re
import sys
import warnings
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plt", "save", "style", "hatch", "file_stem"]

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


def save(fig, path: Path, dpi: int = 110, rect: tuple[float, ...] | None = None) -> Path:
    """Lay out (within ``rect``, when given), write and close a figure. Characters that the
    font lacks (a CJK instance name in DejaVu Sans) are drawn as boxes, and said once per
    process on stderr instead of one matplotlib warning per glyph."""
    global _missing_said
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fig.tight_layout(**({} if rect is None else {"rect": rect}))
        fig.savefig(path, dpi=dpi)
    plt.close(fig)
    missing = [w for w in caught if _MISSING_GLYPH.search(str(w.message))]
    for w in caught:
        if w not in missing:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if missing and not _missing_said:
        _missing_said = True
        print(f"dcr-opt: note: some characters of the figure labels are not in the font "
              f"{plt.rcParams['font.family'][0]!r} and are drawn as boxes (first: "
              f"{path.name})", file=sys.stderr)
    return path


_MISSING_GLYPH = re.compile(r"Glyph \d+ .*missing from")
_missing_said = False


def file_stem(text: str, limit: int = 60) -> str:
    """``text`` as part of a file name: letters, digits and ``-_.`` kept, the rest ``_``;
    longer than ``limit`` characters, cut and made unique by a hash of the whole."""
    import hashlib

    out = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)
    if len(out) <= limit:
        return out
    return out[:limit - 11] + "-" + hashlib.sha256(text.encode()).hexdigest()[:10]
