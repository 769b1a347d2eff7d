"""What the benchmark scripts share: where the benchmark data is (``--data``), and writing
their rows to CSV."""

from __future__ import annotations

import argparse
import csv
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA_HELP = ("folder of the benchmark data (OPLib instances, known_values.csv); default "
             "../shared/benchmarks, or $DCR_OPT_SHARED/benchmarks")


def data_dir(argv: list[str] | None = None) -> Path:
    """The benchmark data folder: ``--data DIR`` on the command line (read here, before a
    script's own parser, because the scripts name their cases at import), else
    ``$DCR_OPT_SHARED/benchmarks``, else ``../shared/benchmarks`` beside the checkout."""
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--data", type=Path)
    known, _ = ap.parse_known_args(sys.argv[1:] if argv is None else argv)
    if known.data is not None:
        return known.data.resolve()
    return Path(os.environ.get("DCR_OPT_SHARED", ROOT.parent / "shared")) / "benchmarks"


def add_data_option(ap: argparse.ArgumentParser) -> None:
    """``--data DIR`` in a script's own parser (its value is read by :func:`data_dir`)."""
    ap.add_argument("--data", type=Path, metavar="DIR", help=DATA_HELP)


def write_rows(rows: list[dict], path: Path, quiet: bool = False) -> None:
    """Write ``rows`` with the union of their keys as columns (``part`` first)."""
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k != "part", k))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    if not quiet:
        print(f"wrote {path}")
