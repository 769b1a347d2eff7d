"""SCIP search settings under ``lazy``'s in-tree separation, compared side by side.

Usage::

    python benchmarks/scip_settings.py [--settings shipped,no-priority] [--time-limit 180]
        [--out DIR] [CASE ...]

A case is ``spec,tr,budget,problem`` (``-`` for an OPLib file's own range and budget), for
example ``@T1,200,200Wh,csp``; the default list is the 9 Gen3 instances and 2 fields of
``docs/models.md``'s Gomory table. Each setting is an ``ExactSettings``
(``models/settings.py``) passed to ``solve``, in its own child process:

- ``shipped``: as shipped;
- ``gomory-on``: SCIP's Gomory separator back on (``ExactSettings.gomory``);
- ``no-priority``: the formulation's branching priorities (``lazy``'s stops ``y`` before
  its edges, ``ExactSettings.stop_priority`` 0) not passed to SCIP, as before they shipped;
  the results named ``y-priority`` were run before then, when the priority was this
  script's setting and ``shipped`` had none;
- ``no-conflicts``: ``lazy`` without its conflict rows (``ExactSettings.conflict_rows``), as
  before they shipped;
- ``eager-logic``: ``lazy``'s logical rows ``x[e] <= y[v]`` in SCIP's first LP, as before
  they were lazy rows (``ExactSettings.lazy_logical_rows``);
- ``paths``: ``lazy``'s separation with infeasible-path inequalities when no GSEC is
  violated (``ExactSettings.path_cuts``); the results named ``no-paths`` were run while
  they were on in ``shipped``, and ``no-paths`` turned them off;
- ``no-rounding``: SCIP's randomized rounding and shifting heuristics off (at the root
  they run after every LP round);
- ``no-heuristics``: every primal heuristic of SCIP's off (``_SCIP_HEURISTICS``); the
  Separation's own LP-rounding route is still offered to SCIP;
- ``pscost``: SCIP's pseudo-cost branching instead of reliability branching, so no strong
  branching (``branching/pscost/priority`` above every other rule);
- ``light-sb``: reliability branching with less strong branching (at most 20 candidates
  instead of 100, a lookahead of 4 instead of 9, reliable after 2 strong branchings
  instead of 5: ``branching/relpscost/initcand``, ``maxlookahead``, ``maxreliable``);
- ``estimate-nodes``: SCIP's default node selection (``estimate``, with plunging) instead
  of the shipped best bound first without plunging
  (``ExactSettings.best_bound_first`` false); the results named ``best-bound``
  were run when best bound first was this script's setting and ``shipped`` had SCIP's
  default;
- ``no-priced-rows``: the priced root's tight GSECs not added as rows of the MIP it
  restricts (``ExactSettings.priced_root_rows``);
- ``no-improving``: the priced root without the rows of the sets every route better than
  the warm start leaves (``ExactSettings.improving_rows``, :mod:`dcr_opt.models.improving`),
  as before 24 December (fifth session);
- ``tree-improving``: those rows also separated in SCIP's tree for the incumbent of the
  moment (``ExactSettings.tree_improving_rows``); the results named
  ``no-tree-improving`` were run while they were on in ``shipped``, and
  ``no-tree-improving`` turned them off;
- ``no-dual-reds``: SCIP's dual reductions off (``ExactSettings.dual_reductions``),
  as before 18 December; SCIP's reduced-cost fixing is one of them, so it does not run;
- ``no-restarts``: no restart of SCIP after its root fixings (``presolving/maxrestarts``
  0);
- ``no-cutset-branching``: no branching on cut sets, only SCIP's variable branching
  (``ExactSettings.cutset_branching``), as before 18 December;
- ``pool-every-node``: SCIP separates its global cut pool (where the handler's rows are)
  at every node, not at every tenth depth (``separating/poolfreq`` 1 instead of 10);
- ``no-probing``: SCIP's probing presolver off (``propagating/probing/maxprerounds`` 0);
- ``no-prop-conflicts``: no conflict analysis of propagation conflicts
  (``conflict/useprop`` false);
- ``constraint-rows``: the handler's rows as SCIP linear constraints (removable) that
  SCIP's linear handler does not separate, not as cuts in SCIP's global cut pool
  (``ExactSettings.pool_cuts``); the results of 19 December named
  ``pool-cuts`` were run when the constraints of ``constraint-rows`` were separated by
  SCIP on BC-CSP (``separate=True``) and not on BC-TSP, as shipped before pool cuts (on
  BC-TSP the two are the same); the
  results named ``own-rows`` compare SCIP separating such constraints (``shipped`` then)
  with not (``own-rows``, on both problems);
- ``primal-search``: the in-tree primal heuristic runs 200 ``ils`` iterations from each
  new repaired LP rounding (``ExactSettings.primal_search``, within its share of the time);
- ``warm-stall``: the default warm start also stops once it has gone as long without a new
  best route as it took to find the last one (``ExactSettings.warm_start_stall`` 1), not
  only at its tenth of the limit;
- settings joined with ``+`` combine, e.g. ``no-priority+pscost``.

For each case the settings run two at a time (two processes at once on the 2-core machine),
so the two of a pair are comparable with each other. Rows go to
``scip_settings_<settings>.csv`` (``scip_settings_shipped_no-priority.csv`` for the default).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _results import add_data_option, data_dir, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]
GEN3 = data_dir() / "oplib" / "instances" / "gen3"
CASES = [f"{GEN3 / (name + '-gen3-50.oplib')},-,-,tsp" for name in (
    "kroA100", "lin105", "bier127", "pr136", "rat99", "pr124", "pr107", "pr144", "gr137")] + [
    "@T1,200,200Wh,csp", "@T3,200,200Wh,csp"]
#: SCIP 10's primal heuristics that run by default (``freq`` >= 0), but for ``trysol``,
#: ``completesol`` and ``reoptsols``, which only pass on solutions found elsewhere.
_SCIP_HEURISTICS = (
    "padm", "ofins", "trivialnegation", "trivial", "clique", "locks", "vbounds",
    "shiftandpropagate", "simplerounding", "randrounding", "zirounding", "rounding",
    "shifting", "intshifting", "oneopt", "indicator", "adaptivediving", "indicatordiving",
    "farkasdiving", "feaspump", "conflictdiving", "pscostdiving", "fracdiving", "nlpdiving",
    "veclendiving", "distributiondiving", "objpscostdiving", "rootsoldiving",
    "linesearchdiving", "guideddiving", "rens", "alns", "rins", "gins", "crossover", "lpface",
    "undercover", "subnlp", "mpec", "multistart")
#: Settings that only add SCIP parameters (``ExactSettings.scip_params``).
SCIP_PARAMS: dict[str, dict[str, float]] = {
    "pscost": {"branching/pscost/priority": 100000},
    "light-sb": {"branching/relpscost/initcand": 20, "branching/relpscost/maxlookahead": 4,
                 "branching/relpscost/maxreliable": 2.0},
    "no-rounding": {"heuristics/randrounding/freq": -1, "heuristics/shifting/freq": -1},
    "no-heuristics": {f"heuristics/{h}/freq": -1 for h in _SCIP_HEURISTICS},
    "no-restarts": {"presolving/maxrestarts": 0},
    "pool-every-node": {"separating/poolfreq": 1},
    "no-probing": {"propagating/probing/maxprerounds": 0},
    "no-prop-conflicts": {"conflict/useprop": False},
}
#: Settings, combined with "+".
SETTINGS = ("shipped", "gomory-on", "no-priority", "no-conflicts", "eager-logic", "paths",
            "estimate-nodes", "no-dual-reds", "no-cutset-branching", "constraint-rows",
            "no-priced-rows", "no-improving", "tree-improving", "primal-search",
            "warm-stall", *SCIP_PARAMS)

#: What each setting changes of :class:`dcr_opt.models.settings.ExactSettings`.
SETTING_FIELDS: dict[str, dict] = {
    "shipped": {}, "gomory-on": {"gomory": True}, "no-priority": {"stop_priority": 0},
    "no-conflicts": {"conflict_rows": False}, "eager-logic": {"lazy_logical_rows": False},
    "paths": {"path_cuts": True}, "estimate-nodes": {"best_bound_first": False},
    "no-dual-reds": {"dual_reductions": False},
    "no-cutset-branching": {"cutset_branching": False},
    "constraint-rows": {"pool_cuts": False},
    "no-priced-rows": {"priced_root_rows": False},
    "no-improving": {"improving_rows": False},
    "tree-improving": {"tree_improving_rows": True},
    "primal-search": {"primal_search": 200},
    "warm-stall": {"warm_start_stall": 1.0},
}


def settings_of(setting: str) -> dict:
    """The ExactSettings fields of a setting (parts joined with "+"), as a JSON-ready dict;
    a part of :data:`SCIP_PARAMS` adds SCIP parameters."""
    fields: dict = {}
    params: dict = {}
    for part in setting.split("+"):
        fields.update(SETTING_FIELDS.get(part, {}))
        params.update(SCIP_PARAMS.get(part, {}))
    return {**fields, "scip_params": params}


#: One run in its own process, its settings passed through the API (``settings=``); prints
#: the Result's fields as JSON. The last argument is the setting's ExactSettings, as JSON.
_RUN = """
import json, resource, sys
from dcr_opt import solve
from dcr_opt.energy import budget_distance
from dcr_opt.models.settings import ExactSettings
from dcr_opt.sources import load_instance
spec, tr, budget, problem, limit, setting, fields = sys.argv[1:]
settings = ExactSettings.from_value(json.loads(fields))
inst = load_instance(spec, tr=None if tr == "-" else float(tr))
b = float(inst.budget) if budget == "-" else budget_distance(budget, inst.unit)
r = solve(inst, problem, b, "lazy", solver="scip", time_limit=float(limit), threads=1,
          settings=settings)
st = r.stats
print(json.dumps({"status": r.status.value, "objective": r.objective, "bound": r.bound,
                  "runtime_s": r.runtime_s, "nodes": st.nodes, "cuts": st.cuts,
                  "warm_start_objective": st.warm_start_objective,
                  "time_to_first_s": st.time_to_first_s, "time_to_best_s": st.time_to_best_s,
                  "kept_edges": st.kept_edges, "usable_edges": st.usable_edges,
                  "leave_rows": st.leave_rows, "tree_leave_rows": st.tree_leave_rows,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def case_label(case: str) -> str:
    """``pr107-gen3-50`` for an OPLib file at its own budget, ``@T1@200Wh`` for a field (the
    budget is part of the label: one field at two budgets is two cases)."""
    spec, _tr, budget, _problem = case.split(",")
    name = Path(spec).stem if not spec.startswith("@") else spec
    return name if budget == "-" else f"{name}@{budget}"


def run(case: str, limit: float, setting: str, program: str = _RUN) -> dict:
    """One run of ``case`` under ``setting`` in a new process (``program``: the child's
    script, with the arguments of :data:`_RUN`)."""
    out = subprocess.run([sys.executable, "-c", program, *case.split(","), str(limit), setting,
                          json.dumps(settings_of(setting))], capture_output=True, text=True)
    row = {"case": case_label(case), "setting": setting, "time_limit": limit}
    try:
        row.update(json.loads(out.stdout.strip().splitlines()[-1]))
    except (IndexError, json.JSONDecodeError):
        row["status"] = "crashed"
    return row


def compare(cases: list[str], settings: list[str], limit: float,
            program: str = _RUN) -> list[dict]:
    """Every case under every setting, two runs at a time (a case's settings together)."""
    rows = []
    with ThreadPoolExecutor(2) as pool:
        for case in cases:
            for row in pool.map(lambda s, c=case: run(c, limit, s, program), settings):
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def parse_settings(ap: argparse.ArgumentParser, text: str, known: tuple[str, ...]
                   ) -> list[str]:
    """The comma-separated settings of ``text``; an unknown part is ``ap``'s error."""
    settings = text.split(",")
    for s in settings:
        if any(p not in known for p in s.split("+")):
            ap.error(f"unknown setting {s!r}; known: {', '.join(known)}")
    return settings


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("cases", nargs="*", default=CASES)
    ap.add_argument("--settings", default="shipped,no-priority",
                    help=f"comma-separated, from {', '.join(SETTINGS)} (join with + to combine)")
    ap.add_argument("--time-limit", type=float, default=180.0)
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "scip_settings")
    args = ap.parse_args(argv)
    settings = parse_settings(ap, args.settings, SETTINGS)
    rows = compare(args.cases, settings, args.time_limit)
    write_rows(rows, args.out / f"scip_settings_{'_'.join(settings)}.csv")


if __name__ == "__main__":
    main()
