"""Readers and writers of instance files. Raw file contents never leave this package.

Formats, by name: ``json`` (the project's own), ``oplib`` (TSPLIB-style OPLib),
``tsiligirides`` (Tsiligirides / Chao start-end path files) and ``thesis`` (the thesis
simulator's ``id x y packets`` networks). :func:`read_instance` picks the format from
the file's extension or content; ``format=`` overrides.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import FormatError, InstanceError, UnknownNameError
from ..instance import Instance
from . import json_format, oplib, thesis_network, tsiligirides


@dataclass(frozen=True)
class FormatSpec:
    name: str
    read: Callable[..., Instance]
    extensions: tuple[str, ...]
    sniff: Callable[[str], bool]


FORMATS: dict[str, FormatSpec] = {
    spec.name: spec
    for spec in (
        FormatSpec("json", json_format.parse, (".json",), json_format.sniff),
        FormatSpec("oplib", oplib.parse, (".oplib", ".op"), oplib.sniff),
        FormatSpec("tsiligirides", tsiligirides.parse, (), tsiligirides.sniff),
        FormatSpec("thesis", thesis_network.parse, (), thesis_network.sniff),
    )
}


def detect_format(path: Path, text: str) -> str:
    """The format of a file: by extension first, then by content."""
    for spec in FORMATS.values():
        if path.suffix.lower() in spec.extensions:
            return spec.name
    for spec in FORMATS.values():
        if spec.sniff(text):
            return spec.name
    raise FormatError(f"{path}: cannot tell the file format (use --format: "
                      f"{', '.join(FORMATS)})")


def read_instance(path: str | Path, format: str | None = None, *,
                  transmission_range: float | None = None) -> Instance:
    """Read an instance file.

    Parameters
    ----------
    path
        The file.
    format
        One of :data:`FORMATS`; detected from extension and content when ``None``.
    transmission_range
        Overrides the file's (or the format's default) ``Tr``.

    Examples
    --------
    >>> from dcr_opt.formats import read_instance
    >>> from dcr_opt.data import example_path
    >>> read_instance(example_path()).n_sensors
    12
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{p}: cannot read file ({exc.__class__.__name__}: {exc})") from None
    name = format or detect_format(p, text)
    try:
        spec = FORMATS[name]
    except KeyError:
        raise UnknownNameError(f"unknown format {name!r} (known: {', '.join(FORMATS)})") from None
    try:
        inst = spec.read(text, default_name=p.stem)
    except (FormatError, InstanceError) as exc:
        raise type(exc)(f"{p}: {exc}") from None
    if transmission_range is not None:
        inst = inst.with_transmission_range(transmission_range)
    return inst


def write_json(instance: Instance, path: str | Path) -> None:
    """Write ``instance`` in the project's JSON format."""
    Path(path).write_text(json_format.dumps(instance), encoding="utf-8")


__all__ = ["FORMATS", "detect_format", "read_instance", "write_json"]
