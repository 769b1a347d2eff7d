"""SCIP's Gomory cuts on and off under ``lazy``'s in-tree separation, side by side.

Usage::

    python benchmarks/scip_gomory.py [--time-limit 180] [--out DIR]
        [CASE ...]

``scip_settings.py --settings gomory-on,shipped`` with the rows written as before: a
``gomory`` column (``on``: ``ExactSettings(gomory=True)``; ``off``: as
shipped) in ``scip_gomory.csv``. Cases as in ``scip_settings.py`` (the same default list,
behind the table in ``docs/models.md``); the two settings of a case run at once.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)
from scip_settings import CASES, ROOT, compare


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=CASES)
    ap.add_argument("--time-limit", type=float, default=180.0)
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "scip_gomory")
    args = ap.parse_args(argv)
    rows = compare(args.cases, ["gomory-on", "shipped"], args.time_limit)
    for row in rows:
        row["gomory"] = "on" if row.pop("setting") == "gomory-on" else "off"
    write_rows(rows, args.out / "scip_gomory.csv")


if __name__ == "__main__":
    main()
