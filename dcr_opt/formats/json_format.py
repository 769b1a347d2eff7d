"""The project's JSON instance format (schema: ``dcr_opt/data/instance.schema.json``).

``{"name", "depot": {"x", "y"}, "end": {"x", "y"} (optional), "transmission_range",
"budget" (optional quantity), "nodes": [{"id" >= 1, "x", "y", "packets"}]}``.
"""

from __future__ import annotations

import json
import math
from typing import Any

from ..energy import parse_budget
from ..errors import DcrError, FormatError
from ..instance import Instance

_TOP = {"name", "depot", "end", "transmission_range", "budget", "nodes"}
_REQUIRED = ("name", "depot", "transmission_range", "nodes")
_NODE = {"id", "x", "y", "packets"}


def sniff(text: str) -> bool:
    return text.lstrip().startswith("{")


class _Constant(str):
    """``NaN``, ``Infinity`` or ``-Infinity`` in a JSON file (not a number here)."""

    def __repr__(self) -> str:
        return str(self)


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise FormatError(f"{where} must be a finite number, got {v!r}")
    if not math.isfinite(v):
        raise FormatError(f"{where} must be finite, got {v!r}")
    return float(v)


def _point(obj: Any, where: str) -> tuple[float, float]:
    if not isinstance(obj, dict) or set(obj) != {"x", "y"}:
        raise FormatError(f"{where} must be an object with exactly x and y")
    return _number(obj["x"], f"{where}.x"), _number(obj["y"], f"{where}.y")


def parse(text: str, default_name: str = "instance") -> Instance:
    try:
        data = json.loads(text, parse_constant=_Constant)
    except json.JSONDecodeError as exc:
        raise FormatError(f"malformed JSON: {exc.msg} at line {exc.lineno}") from None
    except RecursionError:
        raise FormatError("malformed JSON: nested too deeply") from None
    if not isinstance(data, dict):
        raise FormatError("a JSON instance must be an object")
    extra = sorted(set(data) - _TOP)
    if extra:
        raise FormatError(f"unknown key(s) {extra} (allowed: {sorted(_TOP)})")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise FormatError(f"missing key(s) {missing}")
    if not isinstance(data["name"], str):
        raise FormatError("name must be a string")
    depot = _point(data["depot"], "depot")
    end = _point(data["end"], "end") if data.get("end") is not None else None
    tr = _number(data["transmission_range"], "transmission_range")
    budget = data.get("budget")
    if budget is not None:
        if not isinstance(budget, str | int | float) or isinstance(budget, bool):
            raise FormatError("budget must be a quantity string such as '80Wh'")
        try:
            parse_budget(budget)
        except DcrError as exc:
            raise FormatError(f"budget: {exc}") from None
        budget = str(budget)
    nodes = data["nodes"]
    if not isinstance(nodes, list):
        raise FormatError("nodes must be a list")
    sensors = []
    for k, node in enumerate(nodes):
        where = f"nodes[{k}]"
        if not isinstance(node, dict) or set(node) != _NODE:
            raise FormatError(f"{where} must have exactly the keys {sorted(_NODE)}")
        nid = node["id"]
        if isinstance(nid, bool) or not isinstance(nid, int) or nid < 1:
            raise FormatError(f"{where}.id must be an integer >= 1 (0 is the depot), got {nid!r}")
        pk = node["packets"]
        if isinstance(pk, bool) or not isinstance(pk, int):
            raise FormatError(f"{where}.packets must be an integer, got {pk!r}")
        if pk < 0:
            raise FormatError(f"{where}.packets must be >= 0, got {pk}")
        sensors.append((nid, _number(node["x"], f"{where}.x"), _number(node["y"], f"{where}.y"),
                        pk))
    return Instance.from_points(data["name"], depot, sensors, end=end, transmission_range=tr,
                                budget=budget)


def to_dict(instance: Instance) -> dict[str, Any]:
    if instance.distance_rule != "euclidean":
        raise DcrError(f"the JSON format stores Euclidean instances only; {instance.name!r} uses "
                       f"{instance.distance_rule}")
    if instance.packets[instance.start] or instance.packets[instance.end]:
        raise DcrError("the JSON format has no packets at the depot or end node")
    out: dict[str, Any] = {
        "name": instance.name,
        "depot": {"x": float(instance.xy[0, 0]), "y": float(instance.xy[0, 1])},
    }
    if instance.end_is_distinct:
        e = instance.end
        out["end"] = {"x": float(instance.xy[e, 0]), "y": float(instance.xy[e, 1])}
    out["transmission_range"] = instance.transmission_range
    if instance.budget is not None:
        out["budget"] = instance.budget
    out["nodes"] = [
        {"id": instance.ids[i], "x": float(instance.xy[i, 0]), "y": float(instance.xy[i, 1]),
         "packets": int(instance.packets[i])}
        for i in instance.sensors
    ]
    return out


def dumps(instance: Instance) -> str:
    return json.dumps(to_dict(instance), indent=1) + "\n"
