"""Data shipped with the package: the built-in example, the JSON schema, the thesis networks."""

from __future__ import annotations

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent


def example_path() -> Path:
    """The built-in example instance (12 sensors on 1000 m x 1000 m, budget 60 Wh, Tr 200 m)."""
    return DATA_DIR / "example.json"


def schema_path() -> Path:
    """JSON Schema of the project's instance format."""
    return DATA_DIR / "instance.schema.json"


def network_path(name: str) -> Path:
    """One of the thesis simulator's networks (``N1``..``N8``, ``Network1``..5, ``T1``..5)."""
    return DATA_DIR / "networks" / f"{name}.txt"
