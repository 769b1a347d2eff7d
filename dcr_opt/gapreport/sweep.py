"""The gap report as one library call: run an experiment's sweep into a folder's store and
write the report (:func:`run`), or write it again from the store alone (:func:`rebuild`).
The command line only parses its flags into an experiment and calls these."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import DcrError
from ..folders import out_dir
from .experiment import Experiment, RunSpec, expand
from .rows import RunRow
from .store import RunStore


@dataclass(frozen=True)
class GapReport:
    """What a gap report wrote: its files, the per-method summary, and how its sweep went
    (``errors``: runs that ended in error; ``lost``: runs a failed worker lost, run again
    by the next resume)."""

    folder: Path
    files: dict[str, Path]
    summary: list[dict[str, Any]]
    runs: int
    errors: int = 0
    lost: int = 0
    rows: list[RunRow] = field(default_factory=list, repr=False)

    @property
    def ok(self) -> bool:
        return not self.errors and not self.lost


def run(experiment: Experiment | Sequence[RunSpec], out: str | Path, *,
        jobs: int | None = None, scheduler: str | None = None, fresh: bool = False,
        isolate: bool | None = None,
        plots: bool = True, longevity_rounds: int | None = None,
        progress: Callable[[int, int, float], None] | None = None,
        on_start: Callable[[int, int, Path], None] | None = None) -> GapReport:
    """Run ``experiment`` (or its expanded runs) into ``out/runs.sqlite`` and write the report.

    Parameters
    ----------
    experiment
        An :class:`.Experiment` (checked and expanded first: a mistake raises
        :class:`~dcr_opt.errors.DcrError` before anything runs) or a list of runs.
    out
        The folder of the store and the report (made if missing). A run already in the
        store is not run again (a resume); ``fresh=True`` starts over.
    jobs, scheduler
        Local worker processes (default one per core), or a Dask scheduler address.
    isolate
        Every local run in a fresh process of its own, recording its own peak memory
        (default: the experiment's ``isolate``).
    plots, longevity_rounds
        Write the figures; add a longevity section of that many rounds.
    progress, on_start
        ``progress(done, total, elapsed_s)`` after each run; ``on_start(total, already,
        store)`` before the first.

    Examples
    --------
    >>> import tempfile
    >>> from dcr_opt.gapreport import Experiment, run
    >>> exp = Experiment(instances=["@example"], budgets=["30Wh"], methods=["greedy2"])
    >>> report = run(exp, tempfile.mkdtemp(), jobs=1, plots=False)
    >>> report.runs, report.ok
    (1, True)
    """
    from .runner import run_all

    if jobs is not None and jobs < 1:
        raise DcrError(f"jobs must be >= 1, got {jobs}")
    if longevity_rounds is not None and longevity_rounds < 1:
        raise DcrError(f"longevity rounds must be >= 1, got {longevity_rounds}")
    if isolate is None:
        isolate = isinstance(experiment, Experiment) and experiment.isolate
    runs = expand(experiment) if isinstance(experiment, Experiment) else list(experiment)
    folder = out_dir(out)
    with RunStore(folder, fresh=fresh) as store:
        keys = {r.key for r in runs}
        if on_start is not None:
            on_start(len(runs), len(keys & store.done_keys()), store.path)
        outcome = run_all(runs, store, jobs=jobs or (os.cpu_count() or 1), progress=progress,
                          scheduler=scheduler, isolate=isolate)
        rows = [r for r in store.rows() if r.key in keys]
    errors = sum(r.status == "error" for r in rows)
    return _write(folder, rows, plots, longevity_rounds, errors=errors, lost=outcome.lost)


def rebuild(folder: str | Path, *, plots: bool = True,
            longevity_rounds: int | None = None) -> GapReport:
    """Write the report of ``folder`` again from its store alone (nothing runs)."""
    with RunStore(folder, writer=False) as store:
        rows = store.rows()
    return _write(Path(folder), rows, plots, longevity_rounds, errors=0, lost=0)


def _write(folder: Path, rows: list[RunRow], plots: bool,
           longevity_rounds: int | None, *, errors: int, lost: int) -> GapReport:
    from .report import extra_sections, write

    sections = extra_sections(rows, longevity_rounds=longevity_rounds)
    files, summary = write(rows, folder, plots=plots, sections=sections)
    return GapReport(folder, files, summary, len(rows), errors, lost, rows)
