"""The gap report: experiments, running them, the run store, metrics, the report files.

- :mod:`.experiment`: what to run (flags or TOML), checked before anything runs;
- :mod:`.runner`: local worker processes or a Dask cluster, each result stored at once;
- :mod:`.store`: the SQLite store of finished runs, one sweep per folder;
- :mod:`.metrics`: gaps, primal integrals, shifted geometric means, performance profiles;
- :mod:`.report`: ``results.csv``, ``results.jsonl``, ``report.md`` and the figures;
- :mod:`.thesis`: the thesis's chapter 6 experiments and claims (``--preset thesis``);
- :mod:`.sweep`: the library call, :func:`run` (sweep and report) and :func:`rebuild`.
"""

from .experiment import Experiment, RunSpec
from .sweep import GapReport, rebuild, run

__all__ = ["Experiment", "GapReport", "RunSpec", "rebuild", "run"]
