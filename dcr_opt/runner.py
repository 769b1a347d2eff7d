"""Running the runs of an experiment: one process per run slot, results into the store."""

from __future__ import annotations

import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from .errors import DcrError
from .experiment import RunSpec
from .registry import get_method
from .store import RunStore


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Execute one run; never raises (a failure is a row with status ``error``)."""
    from .solve import solve
    from .sources import load_instance

    row: dict[str, Any] = {
        "key": spec.key, "instance": spec.instance_name, "n": spec.n, "problem": spec.problem,
        "budget": spec.budget, "method": spec.method, "solver": spec.solver,
        "warm_start": spec.warm_start or "none", "seed": spec.seed,
        "source": spec.instance, "tr": spec.tr, "options": dict(spec.options),
        "group": spec.group,
    }
    t0 = time.perf_counter()
    try:
        inst = load_instance(spec.instance, spec.fmt, spec.tr)
        if inst.content_hash() != spec.instance_hash:
            raise DcrError(f"instance {spec.instance} changed since the sweep was planned")
        accepted = get_method(spec.method).options
        opts = {k: v for k, v in (("solver", spec.solver), ("warm_start", spec.warm_start),
                                  ("seed", spec.seed), ("time_limit", spec.time_limit))
                if v is not None and k in accepted}
        opts.update(spec.options)
        res = solve(inst, spec.problem, spec.budget, spec.method, **opts)  # validated
        st = res.stats
        row.update(
            status=res.status.value, objective=res.objective, bound=res.bound, gap=res.gap,
            root_bound=st.get("root_bound"), root_lp_bound=st.get("root_lp_bound"),
            runtime_s=res.runtime_s, time_to_first_s=st.get("time_to_first_s"),
            time_to_best_s=st.get("time_to_best_s"), nodes=st.get("nodes"),
            cuts=st.get("cuts"), validated=res.validated, route=list(res.route or []),
            length=res.length, budget_distance=res.budget,
            trace=[list(p) for p in st.get("trace", [])], notes=list(res.notes), error=None)
    except Exception as exc:  # recorded, never stops the sweep
        row.update(status="error", runtime_s=time.perf_counter() - t0, validated=False,
                   error=f"{exc.__class__.__name__}: {exc}",
                   traceback=None if isinstance(exc, DcrError) else traceback.format_exc())
    return row


def run_all(runs: Sequence[RunSpec], store: RunStore, jobs: int = 1,
            progress: Callable[[int, int, float], None] | None = None,
            scheduler: str | None = None) -> int:
    """Run what the store does not hold yet; return how many runs were executed.

    ``jobs`` local processes, or the Dask distributed cluster at ``scheduler``
    (``tcp://HOST:PORT``, optional extra ``dcr-opt[dask]``). Each finished run is stored
    at once by this process, whichever executed it.
    """
    done = store.keys()
    todo = [r for r in runs if r.key not in done]
    t0 = time.perf_counter()
    if scheduler:
        return _run_dask(todo, store, scheduler, progress, t0)
    if jobs <= 1 or len(todo) <= 1:
        for k, spec in enumerate(todo, 1):
            store.put(spec.key, run_one(spec))
            if progress:
                progress(k, len(todo), time.perf_counter() - t0)
        return len(todo)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_one, spec): spec for spec in todo}
        for k, fut in enumerate(as_completed(futures), 1):
            spec = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:  # a worker died
                row = {"key": spec.key, "instance": spec.instance_name, "problem": spec.problem,
                       "budget": spec.budget, "method": spec.method, "status": "error",
                       "error": f"worker failed: {exc}", "validated": False}
            store.put(spec.key, row)
            if progress:
                progress(k, len(todo), time.perf_counter() - t0)
    return len(todo)


def _run_dask(todo: Sequence[RunSpec], store: RunStore, scheduler: str,
              progress: Callable[[int, int, float], None] | None, t0: float) -> int:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise DcrError("--scheduler needs Dask: pip install 'dcr-opt[dask]'") from None
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise DcrError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
    try:
        futures = client.map(run_one, list(todo), pure=False)
        for k, fut in enumerate(dask_completed(futures), 1):
            row = fut.result()
            store.put(row["key"], row)
            if progress:
                progress(k, len(todo), time.perf_counter() - t0)
    finally:
        client.close()
    return len(todo)


def progress_bar(k: int, n: int, elapsed: float) -> None:
    """A one-line progress bar with ETA on stderr."""
    width = 30
    filled = int(width * k / max(n, 1))
    eta = elapsed / k * (n - k) if k else 0.0
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {k}/{n} "
                     f"elapsed {elapsed:6.1f} s, ETA {eta:6.1f} s")
    if k == n:
        sys.stderr.write("\n")
    sys.stderr.flush()
