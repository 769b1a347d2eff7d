"""What the benchmark scripts share: where the benchmark data is (``--data``), and writing
their rows to CSV."""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The 15 OPLib files with 400-1002 nodes (rd400, pcb442, att532, u724, pr1002, Gen1-3), as
#: paths under ``oplib/instances`` without ``.oplib``: the ``ils`` comparisons' default files.
FILES_400_1002 = tuple(f"gen{g}/{b}-gen{g}-50" for g in (1, 2, 3)
                       for b in ("rd400", "pcb442", "att532", "u724", "pr1002"))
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


def run_cli(argv: list[str], env: dict[str, str] | None = None
            ) -> tuple[dict | None, float, float]:
    """``python -m dcr_opt.cli ARGV`` in a new process (with ``env``, default this one's):
    ``(its --json output or None, wall seconds, peak RSS in MB)``, the RSS from ``wait4``
    (so the child is reaped here)."""
    t = time.perf_counter()
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen([sys.executable, "-m", "dcr_opt.cli", *argv],
                                stdout=subprocess.PIPE, stderr=err, text=True, env=env)
        out = proc.stdout.read() if proc.stdout else ""
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = 0
        try:
            res = json.loads(out)
        except json.JSONDecodeError:  # what went wrong, in the row: the end of its stderr
            err.seek(0)
            tail = err.read()[-400:].strip().replace("\n", " | ")
            res = None
            print(f"run failed (wait status {status}): {tail}", file=sys.stderr, flush=True)
    wall = time.perf_counter() - t
    return res, wall, usage.ru_maxrss / 1024


def read_rows(path: Path) -> list[dict]:
    """The rows of a results CSV written by :func:`write_rows` (none if it is missing), as
    strings: a resumed benchmark skips the cases they hold."""
    if not path.exists():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))
