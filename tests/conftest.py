from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("DCR_OPT_SHARED", ROOT.parent / "shared"))
BENCH = SHARED / "benchmarks"


@pytest.fixture(scope="session")
def bench() -> Path:
    if not BENCH.is_dir():
        pytest.skip(f"shared benchmarks not found at {BENCH} (set DCR_OPT_SHARED)")
    return BENCH
