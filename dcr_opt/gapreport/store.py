"""The SQLite store of finished runs: one row per run, written as soon as it finishes.

A sweep that writes holds an exclusive lock on ``runs.sqlite.lock`` beside the store for as
long as it runs (released by the operating system even when the process is killed), so two
sweeps on one folder never run the same runs twice and ``--fresh`` never deletes a store
that another sweep is writing. A file that is not a dcr-opt store (damaged, truncated,
another program's database) is a one-line error naming it; nothing in it is overwritten.
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
from pathlib import Path
from typing import Any

from ..errors import DcrError
from .rows import RunRow

STORE_NAME = "runs.sqlite"
LOCK_NAME = STORE_NAME + ".lock"


class StoreError(DcrError):
    """The run store cannot be used (locked by another sweep, damaged, or foreign)."""


#: Lock files this process holds; a forked child (a pool worker) closes its copies, so a
#: worker that outlives the sweep never keeps the folder locked.
_HELD: set[Any] = set()


def _close_inherited() -> None:
    # Point the inherited descriptor at /dev/null: the lock's file is no longer referenced
    # and the file object stays valid for the child's own clean-up.
    for fh in list(_HELD):
        with contextlib.suppress(OSError, ValueError):
            null = os.open(os.devnull, os.O_RDONLY)
            os.dup2(null, fh.fileno())
            os.close(null)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_inherited)


def _lock(path: Path) -> Any:
    """An exclusive, non-blocking lock on ``path``; StoreError if another process holds it."""
    import fcntl

    fh = open(path, "a+")  # noqa: SIM115  (held open for the lock's lifetime)
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.seek(0)
        owner = fh.read().strip() or "another process"
        fh.close()
        raise StoreError(f"{path.parent}: another gap-report is writing to this folder "
                         f"({owner}); wait for it or choose another --out") from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"pid {os.getpid()}")
    fh.flush()
    _HELD.add(fh)
    return fh


class RunStore:
    """``runs(key TEXT PRIMARY KEY, row TEXT)``; each ``put`` commits (WAL journal), so a
    sweep killed at any point keeps every run that had finished.

    ``writer=True`` (a sweep) takes the folder's lock first; ``writer=False`` (``--from``)
    only reads.
    """

    def __init__(self, folder: str | Path, fresh: bool = False, writer: bool = True) -> None:
        self.path = Path(folder) / STORE_NAME
        self._lock = None
        if writer:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._lock = _lock(self.path.parent / LOCK_NAME)
        elif not self.path.is_file():
            raise StoreError(f"{self.path}: no run store to read")
        try:
            if fresh and self.path.exists():
                for suffix in ("", "-wal", "-shm"):
                    with contextlib.suppress(FileNotFoundError):
                        Path(str(self.path) + suffix).unlink()
            self.db = self._open()
        except BaseException:
            self._release()
            raise

    def _open(self) -> sqlite3.Connection:
        if self.path.is_dir():
            raise StoreError(f"{self.path}: is a folder, not a run store")
        try:
            db = sqlite3.connect(self.path, timeout=30)
            tables = {name for (name,) in db.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            if tables and tables != {"runs"}:
                db.close()
                raise StoreError(f"{self.path}: not a dcr-opt run store (tables: "
                                 f"{', '.join(sorted(tables))}); use another --out")
            if tables:
                cols = [r[1] for r in db.execute("PRAGMA table_info(runs)")]
                if cols != ["key", "row"]:
                    db.close()
                    raise StoreError(f"{self.path}: not a dcr-opt run store (columns "
                                     f"{cols}); use another --out")
                (ok,) = db.execute("PRAGMA quick_check").fetchone()
                if ok != "ok":
                    db.close()
                    raise StoreError(f"{self.path}: damaged run store ({ok}); move it away "
                                     "or use --fresh")
            if self._lock is not None:
                db.execute("PRAGMA journal_mode=WAL")
                db.execute("CREATE TABLE IF NOT EXISTS runs (key TEXT PRIMARY KEY, row TEXT)")
                db.commit()
            return db
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a readable run store ({exc}); move it away "
                             "or use --fresh") from None

    def _rows(self, sql: str) -> list[Any]:
        try:
            return list(self.db.execute(sql))
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: damaged run store ({exc})") from None

    def keys(self) -> set[str]:
        """Keys of every stored run, errors included."""
        return {k for (k,) in self._rows("SELECT key FROM runs")}

    def done_keys(self) -> set[str]:
        """Keys of the runs that finished with a result: an ``error`` row is run again."""
        return {k for (k, r) in self._rows("SELECT key, row FROM runs")
                if _status(r) != "error"}

    def put(self, key: str, row: RunRow) -> None:
        if self._lock is None:
            raise StoreError(f"{self.path}: opened read-only")
        try:
            self.db.execute("INSERT OR REPLACE INTO runs (key, row) VALUES (?, ?)",
                            (key, json.dumps(row.to_dict())))
            self.db.commit()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: cannot write a run ({exc})") from None

    def rows(self) -> list[RunRow]:
        """Every stored run, in the order stored."""
        out = []
        for (r,) in self._rows("SELECT row FROM runs ORDER BY rowid"):
            try:
                out.append(RunRow.from_dict(json.loads(r)))
            except (TypeError, ValueError, AttributeError):
                raise StoreError(f"{self.path}: a stored run is not JSON (damaged store)"
                                 ) from None
        return out

    def _release(self) -> None:
        if self._lock is not None:
            _HELD.discard(self._lock)
            self._lock.close()
            self._lock = None

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.db.close()
        self._release()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _status(text: str) -> str | None:
    try:
        return json.loads(text).get("status")
    except (TypeError, ValueError, AttributeError):
        return "error"
