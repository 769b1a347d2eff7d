"""Writing benchmark rows to CSV (shared by the benchmark scripts)."""

from __future__ import annotations

import csv
from pathlib import Path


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
