"""Running the runs of an experiment: worker processes, results into the store at once."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Any

from ..errors import DcrError
from ..registry import get_method
from ..stats import ExactStats, HeuristicStats
from .environment import describe
from .experiment import RunSpec
from .rows import RunRow
from .store import RunStore


def run_one(spec: RunSpec) -> RunRow:
    """Execute one run; never raises (a failure is a row with status ``error``)."""
    from ..solve import solve
    from ..sources import load_instance

    row = _base_row(spec)
    row["environment"] = describe()
    row["started_at"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    t0 = time.perf_counter()
    try:
        inst = load_instance(spec.instance, spec.fmt, spec.tr)
        if inst.content_hash() != spec.instance_hash:
            raise DcrError(f"instance {spec.instance} changed since the sweep was planned")
        accepted = get_method(spec.method).options
        # "none" is said explicitly: an exact method's own default is an ils warm start.
        opts = {k: v for k, v in (("solver", spec.solver),
                                  ("warm_start", spec.warm_start or "none"),
                                  ("seed", spec.seed), ("time_limit", spec.time_limit))
                if v is not None and k in accepted}
        opts.update(spec.options)
        res = solve(inst, spec.problem, spec.budget, spec.method, **opts)  # validated
        row.update(
            status=res.status.value, objective=res.objective, bound=res.bound, gap=res.gap,
            runtime_s=res.runtime_s, validated=res.validated, route=list(res.route or []),
            length=res.length, budget_distance=res.budget, notes=list(res.notes),
            error="; ".join(res.notes) if res.status.value == "error" else None,
            **_exact_columns(res.stats))
    except Exception as exc:  # recorded, never stops the sweep
        row.update(status="error", runtime_s=time.perf_counter() - t0, validated=False,
                   error=f"{exc.__class__.__name__}: {exc}",
                   traceback=None if isinstance(exc, DcrError) else traceback.format_exc())
    return RunRow.from_dict(row)


@dataclass
class SweepOutcome:
    """What :func:`run_all` did: runs executed, how many ended in error, how many were lost
    (a worker died before reporting; they run again on the next resume)."""

    executed: int = 0
    errors: int = 0
    lost: int = 0


def run_all(runs: Sequence[RunSpec], store: RunStore, jobs: int = 1,
            progress: Callable[[int, int, float], None] | None = None,
            scheduler: str | None = None, isolate: bool = False) -> SweepOutcome:
    """Run what the store does not hold yet (or holds as an error); say what happened.

    ``jobs`` local worker processes, or the Dask distributed cluster at ``scheduler``
    (``tcp://HOST:PORT``, optional extra ``dcr-opt[dask]``), where every run executes in a
    process of its own. ``isolate``: every local run in a fresh process of its own too (a
    second or two of start-up each), so its ``peak_rss_mb`` is its own peak memory, as on
    Dask. Each finished run is stored at once by this process, whichever executed it. On
    Ctrl-C the workers and their solver processes are stopped and the finished runs stay
    stored; ``KeyboardInterrupt`` is raised again.
    """
    done = store.done_keys()
    todo = [r for r in runs if r.key not in done]
    outcome = SweepOutcome()
    if not todo:
        return outcome
    t0 = time.perf_counter()

    def record(k: int, row: RunRow) -> None:
        store.put(row.key, row)
        outcome.executed += 1
        outcome.errors += row.status == "error"
        if progress:
            progress(k, len(todo), time.perf_counter() - t0)

    if scheduler:
        _run_dask(todo, scheduler, record, outcome)
    elif isolate:
        _run_isolated_local(todo, max(1, int(jobs)), record)
    else:
        _run_local(todo, max(1, int(jobs)), record, outcome)
    return outcome


def _die_with_parent(sig: int) -> None:
    """Linux: this process gets ``sig`` when its parent dies (even by ``kill -9``)."""
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, sig)  # PR_SET_PDEATHSIG


def _worker_init() -> None:
    """A pool worker leads its own process group (its CBC processes join it), ignores Ctrl-C
    (the sweep's process handles it) and takes its group down on SIGTERM or when the sweep's
    process dies."""
    os.setpgrp()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda *_: os.killpg(os.getpgrp(), signal.SIGKILL))
    _die_with_parent(signal.SIGTERM)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """SIGKILL each worker's process group (the worker and its CBC processes) from here.

    A worker's own SIGTERM handler runs only between Python bytecodes: a worker busy in C
    (a numba compile, an extension import) keeps running, and the interpreter's exit, which
    joins the pool, would keep the interrupted sweep alive until it is done.
    Nothing is lost: finished runs are stored by this process, never by a worker.
    """
    for pid in list(getattr(pool, "_processes", {}) or {}):  # no public accessor exists
        try:
            os.killpg(pid, signal.SIGKILL)  # a worker leads its own group (_worker_init)
        except (ProcessLookupError, PermissionError):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)  # not yet in its own group


def _run_local(todo: Sequence[RunSpec], jobs: int, record: Callable[[int, dict], None],
               outcome: SweepOutcome) -> None:
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(todo)), initializer=_worker_init)
    clean = False
    try:
        futures = [pool.submit(run_one, spec) for spec in todo]
        for k, fut in enumerate(as_completed(futures), 1):
            try:
                row = fut.result()
            except BrokenProcessPool:  # a worker died: its runs were never reported
                outcome.lost += 1
                continue
            record(k, row)
        clean = True
    finally:
        if not clean:  # Ctrl-C, or the caller's progress callback raised
            _stop_workers(pool)
        pool.shutdown(wait=clean, cancel_futures=True)


def _run_dask(todo: Sequence[RunSpec], scheduler: str, record: Callable[[int, dict], None],
              outcome: SweepOutcome) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise DcrError("--scheduler needs Dask: pip install 'dcr-opt[dask]'") from None
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise DcrError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
    try:
        # Each run in a process of its own: Dask runs tasks on several threads of a worker,
        # and solver log capture and compiled kernels are not thread-safe there. A killed
        # worker's task is retried on another worker by the scheduler.
        futures = client.map(run_isolated, [spec.to_dict() for spec in todo], pure=False)
        for k, fut in enumerate(dask_completed(futures), 1):
            try:
                row = RunRow.from_dict(fut.result())
            except Exception:  # the scheduler gave the run up (KilledWorker ...)
                outcome.lost += 1
                continue
            record(k, row)
    finally:
        client.close()


def _run_isolated_local(todo: Sequence[RunSpec], jobs: int,
                        record: Callable[[int, RunRow], None]) -> None:
    """Each run in a fresh process (:func:`run_isolated`), ``jobs`` at once; on Ctrl-C (or
    a failing callback) every running process group is killed, the finished runs kept."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    live: dict[int, Any] = {}
    lock = threading.Lock()
    stopping = threading.Event()

    def one(spec: RunSpec) -> dict[str, Any] | None:
        return None if stopping.is_set() else run_isolated(spec.to_dict(), (live, lock))

    pool = ThreadPoolExecutor(max_workers=min(jobs, len(todo)))
    clean = False
    try:
        futures = [pool.submit(one, spec) for spec in todo]
        for k, fut in enumerate(as_completed(futures), 1):
            row = fut.result()
            if row is not None:
                record(k, RunRow.from_dict(row))
        clean = True
    finally:
        if not clean:
            stopping.set()
            with lock:
                for pid in list(live):
                    with contextlib.suppress(ProcessLookupError, PermissionError):
                        os.killpg(pid, signal.SIGKILL)  # the run and its solver processes
        pool.shutdown(wait=True, cancel_futures=True)


def run_isolated(spec: dict[str, Any], live: tuple[dict, Any] | None = None
                 ) -> dict[str, Any]:
    """:func:`run_one` in a fresh Python process of its own (the Dask path, and a local
    sweep with ``isolate``), its row as a dict (what travels back to a Dask client), with
    the process's own peak memory (``peak_rss_mb``); never raises. ``live``: a registry
    ``({pid: process}, lock)`` of the running processes, for a caller that may kill them."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="dcr-opt-run-") as tmp:
        src, dst = os.path.join(tmp, "spec.json"), os.path.join(tmp, "row.json")
        with open(src, "w", encoding="utf-8") as fh:
            json.dump(spec, fh)
        with open(os.path.join(tmp, "stderr.txt"), "w+", encoding="utf-8") as err:
            # its own session: the run and its CBC processes die together (killpg)
            proc = subprocess.Popen([sys.executable, "-m", "dcr_opt.gapreport.runner", src,
                                     dst], stdin=subprocess.DEVNULL,
                                    stdout=subprocess.DEVNULL, stderr=err,
                                    start_new_session=True,
                                    preexec_fn=lambda: _die_with_parent(signal.SIGTERM))
            if live is not None:
                with live[1]:
                    live[0][proc.pid] = proc
            try:
                _, status, usage = os.wait4(proc.pid, 0)
            finally:
                if live is not None:
                    with live[1]:
                        live[0].pop(proc.pid, None)
            proc.returncode = os.waitstatus_to_exitcode(status)
            peak = round(usage.ru_maxrss / 1024, 1)  # Linux: KiB
            if proc.returncode == 0 and os.path.exists(dst):
                with open(dst, encoding="utf-8") as fh:
                    return {**json.load(fh), "peak_rss_mb": peak}
            err.seek(0)
            tail = " ".join(err.read().split()[-30:])
        run = RunSpec.from_dict(spec)
        return _error_row(run, f"run process exited with status {proc.returncode}: "
                               f"{tail}").to_dict()


def _exact_columns(stats: ExactStats | HeuristicStats) -> dict[str, Any]:
    """The row's columns that only exact runs fill (None for a heuristic)."""
    exact = isinstance(stats, ExactStats)
    cols = {k: getattr(stats, k) if exact else None for k in (
        "root_bound", "root_lp_bound", "time_to_first_s", "time_to_best_s", "nodes", "cuts")}
    cols["trace"] = [list(p) for p in stats.trace] if exact else []
    return cols


def _base_row(spec: RunSpec) -> dict[str, Any]:
    """What a stored row says of its run, whatever happened in it."""
    return {"key": spec.key, "instance": spec.instance_name, "n": spec.n,
            "problem": spec.problem, "budget": spec.budget, "method": spec.method,
            "solver": spec.solver, "warm_start": spec.warm_start or "none", "seed": spec.seed,
            "source": spec.instance, "tr": spec.tr, "options": dict(spec.options),
            "group": spec.group, "time_limit": spec.time_limit}


def _error_row(spec: RunSpec, error: str) -> RunRow:
    return RunRow.from_dict({**_base_row(spec), "status": "error", "error": error,
                             "validated": False})


def progress_bar(k: int, n: int, elapsed: float) -> None:
    """A one-line progress bar with ETA on stderr; plain lines when it is not a terminal."""
    eta = elapsed / k * (n - k) if k else 0.0
    if not sys.stderr.isatty():
        step = max(1, n // 20)
        if k == n or k % step == 0:
            sys.stderr.write(f"{k}/{n} runs, elapsed {elapsed:.1f} s, ETA {eta:.1f} s\n")
            sys.stderr.flush()
        return
    width = 30
    filled = int(width * k / max(n, 1))
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {k}/{n} "
                     f"elapsed {elapsed:6.1f} s, ETA {eta:6.1f} s")
    if k == n:
        sys.stderr.write("\n")
    sys.stderr.flush()


def _main(argv: Sequence[str]) -> int:
    """``python -m dcr_opt.gapreport.runner SPEC ROW``: one run, for :func:`run_isolated`.

    It leads its own session (its CBC processes join it) and takes the session down on
    SIGTERM, which it also gets when the process that started it dies."""
    signal.signal(signal.SIGTERM, lambda *_: os.killpg(os.getpgrp(), signal.SIGKILL))
    src, dst = argv
    with open(src, encoding="utf-8") as fh:
        spec = RunSpec.from_dict(json.load(fh))
    row = run_one(spec)
    with open(dst, "w", encoding="utf-8") as fh:
        json.dump(row.to_dict(), fh)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
