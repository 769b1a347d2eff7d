"""The SQLite store of finished runs: one row per run, written as soon as it finishes."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

STORE_NAME = "runs.sqlite"


class RunStore:
    """``runs(key TEXT PRIMARY KEY, row TEXT)``; each ``put`` commits (WAL journal), so a
    sweep killed at any point keeps every run that had finished."""

    def __init__(self, folder: str | Path, fresh: bool = False) -> None:
        self.path = Path(folder) / STORE_NAME
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if fresh and self.path.exists():
            self.path.unlink()
        self.db = sqlite3.connect(self.path)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("CREATE TABLE IF NOT EXISTS runs (key TEXT PRIMARY KEY, row TEXT)")
        self.db.commit()

    def keys(self) -> set[str]:
        return {k for (k,) in self.db.execute("SELECT key FROM runs")}

    def put(self, key: str, row: dict[str, Any]) -> None:
        self.db.execute("INSERT OR REPLACE INTO runs (key, row) VALUES (?, ?)",
                        (key, json.dumps(row)))
        self.db.commit()

    def rows(self) -> list[dict[str, Any]]:
        return [json.loads(r) for (r,) in self.db.execute("SELECT row FROM runs ORDER BY rowid")]

    def close(self) -> None:
        self.db.close()
