"""Figure styles (``dcr_opt/figures.py``) and the gap report's figures (``gapreport/plots.py``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dcr_opt.figures import hatch, parse_label, style

ROOT = Path(__file__).resolve().parents[2]
#: The rows of a built-in example report (a copy of docs/example-report/results.jsonl)
DATA = ROOT / "tests" / "data"


@pytest.mark.parametrize("label,parsed", [
    ("lazy/scip+ils", ("lazy", "scip", "ils")),
    ("mtz-dl/highs", ("mtz-dl", "highs", None)),
    ("ils[iterations=200,seed=1]", ("ils", None, None)),
    ("marl[episodes=10]/x+greedy2", ("marl", "x", "greedy2")),
    ("greedy2", ("greedy2", None, None)),
])
def test_labels_parse_into_method_solver_and_warm_start(label, parsed):
    assert parse_label(label) == parsed


def test_twelve_and_more_labels_keep_distinct_styles():
    labels = [f"{m}/{s}{w}" for m in ("mtz", "mtz-dl", "lazy") for s in ("highs", "cbc", "scip")
              for w in ("", "+ils")] + ["greedy1", "greedy2", "ils", "marl", "yang"]
    keys = {(style(x)["color"], style(x)["linestyle"], style(x)["marker"]) for x in labels}
    assert len(labels) >= 12 and len(keys) == len(labels)
    # one colour per family, one line style / hatch per solver
    assert style("lazy/highs")["color"] == style("lazy/cbc+ils")["color"]
    assert style("lazy/cbc")["linestyle"] == style("mtz/cbc")["linestyle"]
    assert hatch("lazy/cbc") != hatch("lazy/highs") != hatch("lazy/scip")


def test_example_report_rows_draw_every_figure(tmp_path):
    from dcr_opt.gapreport.plots import plots

    rows = [json.loads(line) for line in
            (DATA / "example-report-rows.jsonl").read_text().splitlines()]
    from dcr_opt.gapreport.plots import MAX_BOUND_PANELS

    figs = plots(rows, tmp_path)
    assert "performance profile" in figs
    cases = {(r["instance"], r["problem"], r["budget"]) for r in rows if r.get("route")}
    assert sum(k.startswith("route ") for k in figs) == len(cases)
    # every case with a trace is drawn (it stopped at 6 of 8 without saying so)
    traced = {(r["instance"], r["problem"], r["budget"], r.get("seed")) for r in rows
              if r.get("trace")}
    pages = [k for k in figs if k.startswith("bounds over time")]
    assert len(traced) > MAX_BOUND_PANELS and len(pages) == -(-len(traced) // MAX_BOUND_PANELS)
    problems = {r["problem"] for r in rows}
    assert {f"gap to best, {p.upper()}" for p in problems} <= set(figs)
    assert all(path.stat().st_size > 5000 and caption for path, caption in figs.values())


def test_the_strength_section_compares_every_formulation_that_ran():
    from dcr_opt.gapreport.strength import strength_section

    rows = [json.loads(line) for line in
            (DATA / "example-report-rows.jsonl").read_text().splitlines()]
    text = strength_section(rows)
    ran = {r["method"] for r in rows if r.get("solver")}
    assert ran >= {"mtz", "mtz-dl", "scf", "mcf", "lazy"}
    assert all(f"| {form} |" in text for form in ran)
    assert "disagree with cvxpy: 0 of" in text
    only_lazy = [r for r in rows if r["method"] in ("lazy", "ils")]
    assert strength_section(only_lazy) is None
