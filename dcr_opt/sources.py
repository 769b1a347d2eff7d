"""Instance sources: a file path, or a built-in written ``@NAME`` (one place for all)."""

from __future__ import annotations

import dataclasses
import re

from .data import example_path, network_path
from .errors import DcrError
from .formats import read_instance
from .generator import PRESETS, generate_preset
from .instance import Instance

INSTANCE_HELP = (
    "instance file (JSON, OPLib, Tsiligirides/Chao, thesis network), or a built-in: "
    "@example, @NAME for a thesis network (@N1, @Network1, @T1 ...), "
    "@PRESET:SEED for a generated field (@thesis-small:3)"
)


def load_instance(spec: str, fmt: str | None = None, tr: float | None = None) -> Instance:
    """Resolve an INSTANCE argument: a path or an ``@`` built-in."""
    if spec.startswith("@"):
        name = spec[1:]
        m = re.fullmatch(r"([\w-]+):(\d+)", name)
        if m and m.group(1) in PRESETS:
            return generate_preset(m.group(1), int(m.group(2)), transmission_range=tr)
        path = example_path() if name == "example" else network_path(name)
        if not path.exists():
            raise DcrError(f"unknown built-in instance {spec!r} (use @example, @N1..@N8, "
                           f"@Network1..@Network5, @T1..@T5 or @PRESET:SEED with presets "
                           f"{', '.join(PRESETS)})")
        inst = read_instance(path, transmission_range=tr)
        return inst if name == "example" else dataclasses.replace(inst, name=name)
    return read_instance(spec, fmt, transmission_range=tr)
