"""gap-report under faults, with real processes: Ctrl-C, kill -9 of the sweep, two sweeps on
one store, damaged stores, error rows, a Dask cluster that loses a worker mid-sweep."""

from __future__ import annotations

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dcr_opt.gapreport.experiment import Experiment, expand
from dcr_opt.gapreport.rows import RunRow
from dcr_opt.gapreport.runner import run_all
from dcr_opt.gapreport.store import RunStore

CLI = [sys.executable, "-m", "dcr_opt.cli"]

#: 4 quick greedy2 runs and 4 CBC runs that each take up to 30 s.
SLOW_SWEEP = ["gap-report", "--generate", "thesis-large", "--seeds", "1-4", "--budgets", "40km",
              "--methods", "greedy2,mtz", "--solvers", "cbc", "--warm-starts", "none",
              "--time-limit", "30", "--jobs", "2", "--no-plots"]


def children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parent: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parent[int(entry.name)] = int(fields[1])
    out, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parent.items() if pp in frontier} - out
        out |= frontier
    return out


def alive(pids: set[int]) -> set[int]:
    live = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            live.add(p)
    return live


def stored_rows(folder: Path) -> list[dict]:
    path = folder / "runs.sqlite"
    if not path.exists():
        return []
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5) as db:
            return [json.loads(r) for (r,) in db.execute("SELECT row FROM runs")]
    except sqlite3.OperationalError:
        return []


def wait_for(cond, timeout: float, what: str) -> None:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if cond():
            return
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def _default_sigint() -> None:
    """Ctrl-C as a user's terminal delivers it: a test run started as a background job of a
    non-interactive shell ignores SIGINT, children inherit that, and Python then keeps
    ignoring it (every full CI dry run of session 4 timed out here for that reason)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_sweep(out: Path, *extra: str) -> subprocess.Popen:
    """The slow sweep in the background, its output in files beside the store (never in
    pipes nobody reads until it ends: a full pipe blocks the sweep and its exit)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out.parent / "sweep.out", "w") as so, open(out.parent / "sweep.err", "w") as se:
        return subprocess.Popen([*CLI, *SLOW_SWEEP, "--out", str(out), *extra], stdout=so,
                                stderr=se, text=True, preexec_fn=_default_sigint)


def sweep_stderr(out: Path) -> str:
    return (out.parent / "sweep.err").read_text()


def cbc_running(proc: subprocess.Popen) -> bool:
    for p in children(proc.pid):
        try:
            if "cbc" in Path(f"/proc/{p}/cmdline").read_bytes().decode(errors="replace"):
                return True
        except OSError:
            pass
    return False


@pytest.mark.slow
@pytest.mark.parametrize("isolate", [[], ["--isolate"]], ids=["pool", "isolated"])
def test_ctrl_c_stops_within_seconds_keeps_finished_runs_and_leaves_no_process(tmp_path,
                                                                             isolate):
    out = tmp_path / "sweep"
    proc = start_sweep(out, *isolate)
    try:
        wait_for(lambda: len(stored_rows(out)) >= 2 and cbc_running(proc), 90,
                 "finished runs and a CBC process")
        tree = children(proc.pid)
        finished = {r["key"] for r in stored_rows(out)}
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=15)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and took < 10, (proc.returncode, took)
    assert "interrupted" in sweep_stderr(out)
    wait_for(lambda: not alive(tree), 10, "workers and CBC to exit")
    rows = stored_rows(out)
    assert finished <= {r["key"] for r in rows} and len(rows) < 8
    assert all(r["status"] != "error" for r in rows)
    # the store is usable again at once (the lock went with the process)
    with RunStore(out) as store:
        assert len(store.done_keys()) == len(rows)


@pytest.mark.slow
@pytest.mark.parametrize("isolate", [[], ["--isolate"]], ids=["pool", "isolated"])
def test_kill_9_of_the_sweep_takes_its_workers_and_solvers_down(tmp_path, isolate):
    out = tmp_path / "sweep"
    proc = start_sweep(out, *isolate)
    try:
        wait_for(lambda: cbc_running(proc), 90, "a CBC process")
        tree = children(proc.pid)
        proc.kill()  # SIGKILL: no handler of the sweep runs
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    wait_for(lambda: not alive(tree), 15, "orphaned workers and CBC to exit")


@pytest.mark.slow
def test_a_second_sweep_on_the_same_store_is_refused(tmp_path):
    out = tmp_path / "sweep"
    first = start_sweep(out)
    try:
        wait_for(lambda: (out / "runs.sqlite").exists() and cbc_running(first), 90,
                 "the first sweep to start")
        before = len(stored_rows(out))
        for extra in ([], ["--fresh"]):
            second = subprocess.run([*CLI, *SLOW_SWEEP, "--out", str(out), *extra],
                                    capture_output=True, text=True, timeout=60)
            assert second.returncode == 2, second.stderr
            lines = second.stderr.strip().splitlines()
            assert "another gap-report is writing" in lines[-1] and len(lines) <= 2
        assert len(stored_rows(out)) >= before  # --fresh deleted nothing
    finally:
        first.send_signal(signal.SIGINT)
        first.wait(timeout=30)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "foreign", "folder"])
def test_damaged_or_foreign_store_is_a_one_line_error(tmp_path, damage):
    out = tmp_path / "sweep"
    out.mkdir()
    path = out / "runs.sqlite"
    if damage == "garbage":
        path.write_bytes(b"this is not a database" * 100)
    elif damage == "truncated":
        with RunStore(out) as store:
            for k in range(200):
                store.put(f"k{k}", RunRow(f"k{k}", "x", 0, "tsp", "1", "greedy2",
                                          status="feasible", extra={"pad": "x" * 200}))
        for suffix in ("-wal", "-shm"):
            Path(str(path) + suffix).unlink(missing_ok=True)
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 3])
    elif damage == "foreign":
        with sqlite3.connect(path) as db:
            db.execute("CREATE TABLE accounts (id INTEGER, owner TEXT)")
    else:
        path.mkdir()
    before = path.read_bytes() if path.is_file() else None
    for argv in (["gap-report", "@example", "--budgets", "30Wh", "--methods", "greedy2",
                  "--out", str(out), "--quiet", "--no-plots"],
                 ["gap-report", "--from", str(out), "--no-plots"]):
        proc = subprocess.run([*CLI, *argv], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, (damage, proc.stderr)
        err = proc.stderr.strip().splitlines()
        assert len(err) == 1 and "runs.sqlite" in err[0] and "Traceback" not in proc.stderr
    if before is not None:
        assert path.read_bytes() == before  # nothing overwritten


def _fake_cbc(tmp_path: Path) -> str:
    exe = tmp_path / "cbc"
    exe.write_text("#!/bin/sh\necho 'CBC broke' >&2\nexit 3\n")
    exe.chmod(0o755)
    return str(exe)


def test_error_rows_are_run_again_and_the_exit_status_says_so(tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    argv = [*CLI, "gap-report", "@example", "--budgets", "30Wh", "--methods", "greedy2,mtz",
            "--solvers", "cbc", "--out", str(out), "--quiet", "--no-plots", "--jobs", "1"]
    env = dict(os.environ, DCR_OPT_CBC=_fake_cbc(tmp_path))
    broken = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=120)
    assert broken.returncode == 1, broken.stderr
    assert "1 of 2 runs ended in error" in broken.stderr
    assert [r["status"] for r in stored_rows(out) if r["method"] == "mtz"] == ["error"]
    fixed = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert fixed.returncode == 0, fixed.stderr
    assert "2 runs, 1 already in" in fixed.stderr  # the error row is not a result
    rows = stored_rows(out)
    assert len(rows) == 2 and all(r["status"] == "optimal" or r["method"] == "greedy2"
                                  for r in rows)


def test_resume_skips_results_but_reruns_errors(tmp_path):
    exp = Experiment(instances=["@example"], budgets=["30Wh"], methods=["greedy1", "greedy2"])
    runs = expand(exp)
    with RunStore(tmp_path) as store:
        store.put(runs[0].key, RunRow(runs[0].key, "x", 0, "tsp", "1", "greedy2",
                                      status="error", error="boom"))
        outcome = run_all(runs, store, jobs=1)
        assert outcome.executed == 2 and outcome.errors == 0
        assert {r.status for r in store.rows()} == {"feasible"}
        assert run_all(runs, store, jobs=1).executed == 0


@pytest.mark.parametrize("flags, needle", [
    (["--budgets", "30Wh,banana"], "banana"),
    (["--solvers", "gurobi9"], "unknown solver"),
    (["--warm-starts", "nope"], "unknown method"),
    (["--warm-starts", "lazy"], "must be a heuristic"),
    (["--time-limit", "-1"], "time limit"),
    (["--method-seeds", "3-1"], "empty"),
    (["--method-seeds", "0-99999999999"], "seed"),
    (["--budgets", "30"], None),  # a bare number is a valid budget: the control case
])
def test_experiment_is_checked_before_the_first_run(tmp_path, flags, needle):
    out = tmp_path / "sweep"
    proc = subprocess.run([*CLI, "gap-report", "@example", "--methods", "greedy2,lazy",
                           "--out", str(out), "--quiet", "--no-plots", "--jobs", "1", *flags],
                          capture_output=True, text=True, timeout=120)
    if needle is None:
        assert proc.returncode == 0, proc.stderr
        return
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and needle in err[0], proc.stderr
    assert not (out / "runs.sqlite").exists()  # nothing ran, nothing was written


# --------------------------------------------------------------------------- Dask
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_dask_sweep_survives_a_killed_worker(tmp_path):
    pytest.importorskip("distributed")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    common = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path,
                  start_new_session=True)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              **common)]
    try:
        time.sleep(2)
        for _ in range(2):  # default: several threads per worker, as the issue reported
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker",
                                           addr, "--nthreads", "2", "--no-dashboard"],
                                          **common))
        out = tmp_path / "sweep"
        sweep = subprocess.Popen(
            [*CLI, "gap-report", "@example", "@thesis-small:1", "--budgets", "30Wh,45Wh",
             "--problems", "tsp,csp", "--methods", "greedy1,greedy2,ils,lazy",
             "--option", "ils.iterations=2000", "--time-limit", "20", "--scheduler", addr,
             "--out", str(out), "--quiet", "--no-plots"], stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True)
        wait_for(lambda: len(stored_rows(out)) >= 3 or sweep.poll() is not None, 180,
                 "the first Dask runs")
        killed = procs.pop()  # a whole worker (nanny and worker process) dies
        os.killpg(killed.pid, signal.SIGKILL)
        rows_at_kill = len(stored_rows(out))
        stdout, stderr = sweep.communicate(timeout=300)
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    rows = stored_rows(out)
    errors = [r for r in rows if r["status"] == "error"]
    numbers = {"runs": 32, "workers_killed": 1, "rows_at_kill": rows_at_kill,
               "rows_at_end": len(rows), "rows_in_error": len(errors)}
    print("dask fault test:", numbers)
    assert sweep.returncode == 0, stderr
    assert len(rows) == 32 and not errors, [r.get("error") for r in errors]
    assert rows_at_kill < 32  # the kill did happen mid-sweep
