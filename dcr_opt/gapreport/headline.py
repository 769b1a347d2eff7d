"""The top of a gap report: what was compared and what won (per problem), then the
settings the numbers were measured under."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

from .labels import method_label
from .metrics import shifted_geometric_mean
from .rows import RunRow


def compared(rows: Sequence[RunRow]) -> str:
    """One line: how many runs of what (instances, problems, budgets, method labels)."""
    def names(key: str, limit: int = 6) -> str:
        vals = list(dict.fromkeys(str(getattr(r, key)) for r in rows))
        return ", ".join(vals[:limit]) + (f" and {len(vals) - limit} more"
                                          if len(vals) > limit else "")

    labels = {method_label(r) for r in rows}
    cases = {r.case for r in rows}
    return (f"{len(rows)} runs of {len(labels)} method labels (method, solver, warm start) on "
            f"{len(cases)} cases: instances {names('instance')}; problems "
            f"{names('problem').upper()}; budgets {names('budget')}.")


def headline(rows: Sequence[RunRow]) -> str:
    """Per problem: the exact label that proved the most cases (and the fastest of those),
    and the heuristic closest to the proved optima. ``rows`` carry ``gap_to_best``
    (:func:`.derived.derive`)."""
    lines = ["## Headline", ""]
    by_problem: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by_problem[r.problem].append(r)
    for problem, rs in sorted(by_problem.items()):
        cases = {r.case for r in rs}
        proved = {r.case for r in rs if r.status == "optimal"}
        parts = [f"**BC-{problem.upper()}** ({len(cases)} cases, {len(proved)} proved "
                 "optimal by some run):"]
        exact: dict[str, list[RunRow]] = defaultdict(list)
        heur: dict[str, list[RunRow]] = defaultdict(list)
        for r in rs:
            (exact if r.exact else heur)[method_label(r)].append(r)
        if exact:
            wins = {lab: {r.case for r in runs if r.status == "optimal"}
                    for lab, runs in exact.items()}
            top = max(len(v) for v in wins.values())
            leaders = sorted(lab for lab, v in wins.items() if len(v) == top)
            speed = {lab: shifted_geometric_mean(r.runtime_s for r in exact[lab]
                                                 if r.status == "optimal"
                                                 and r.runtime_s is not None)
                     for lab in leaders}
            leaders.sort(key=lambda lab: (speed[lab] if speed[lab] is not None else 0.0, lab))
            who = (f"all {len(cases)} cases" if top == len(cases) else
                   f"{top} of {len(cases)} cases, the most")
            parts.append(f"{len(leaders)} exact label{'s' if len(leaders) > 1 else ''} "
                         f"proved {who}.")
            if top:
                fastest = ", ".join(f"{lab} {speed[lab]:.3g} s" for lab in leaders[:3])
                parts.append(f"Fastest of those (shifted geometric mean over their proofs): "
                             f"{fastest}.")
        if heur and proved:
            gaps = {}
            for lab, runs in heur.items():
                g = [r.gap_to_best for r in runs if r.case in proved
                     and r.gap_to_best is not None]
                if g:
                    gaps[lab] = (sum(g) / len(g), max(g), len(g))
            if gaps:
                best = min(gaps, key=lambda lab: (gaps[lab][0], gaps[lab][1], lab))
                mean, worst, n = gaps[best]
                if worst == 0:
                    parts.append(f"Best heuristic: {best}, at the optimum in all {n} of its "
                                 "runs on proved cases.")
                else:
                    parts.append(f"Best heuristic: {best}, {100 * mean:.2f}% below the optimum "
                                 f"on average, {100 * worst:.2f}% at worst ({n} runs on "
                                 "proved cases).")
        elif heur:
            parts.append("No case was proved optimal: the heuristics' gaps are to the best "
                         "route found (column gap_to_best).")
        lines += ["- " + " ".join(parts)]
    return "\n".join(lines) + "\n"


def settings(rows: Sequence[RunRow]) -> str:
    """Time limits, threads, seeds, versions, machine and dates of the runs."""
    def distinct(values) -> list:
        return sorted({v for v in values if v is not None}, key=str)

    limits = distinct(r.time_limit for r in rows)
    threads = distinct((r.options or {}).get("threads", 1) for r in rows
                       if r.exact) or [1]
    seeds = distinct(r.seed for r in rows)
    envs = [r.environment for r in rows if isinstance(r.environment, dict)]
    dates = distinct(r.started_at for r in rows)
    lines = ["## Settings", "", "| setting | value |", "|---|---|",
             f"| time limit per run | {', '.join(f'{t:g} s' for t in limits) or 'none'} "
             "(wall clock; methods without a limit run to completion) |",
             f"| solver threads | {', '.join(map(str, threads))} |",
             f"| method seeds | {', '.join(map(str, seeds)) or 'none (deterministic)'} |"]
    if envs:
        def values(get) -> str:
            return ", ".join(distinct(str(get(e)) for e in envs if get(e) is not None)) or "-"

        lines += [
            f"| dcr-opt | {values(lambda e: e['versions'].get('dcr-opt'))} "
            f"(commit {values(lambda e: e.get('commit'))}) |",
            *(f"| {pkg} | {values(lambda e, p=pkg: e['versions'].get(p))} |"
              for pkg in ("highspy", "pyscipopt", "pyomo", "numba")),
            f"| CBC | the executable of pulp {values(lambda e: e['versions'].get('pulp'))} |",
            f"| CPU | {values(lambda e: e.get('cpu'))}, "
            f"{values(lambda e: e.get('cores'))} cores |",
            f"| Python, OS | {values(lambda e: e.get('python'))}, "
            f"{values(lambda e: e.get('os'))} |"]
        if len(envs) < len(rows):
            lines.append(f"| (environment) | not recorded for {len(rows) - len(envs)} older "
                         "runs |")
    else:
        lines.append("| environment | not recorded (runs made before dcr-opt recorded it) |")
    if dates:
        span = dates[0] if len(dates) == 1 else f"{dates[0]} to {dates[-1]}"
        lines.append(f"| runs started | {span} (UTC) |")
    return "\n".join(lines) + "\n"
