import json

import numpy as np
import pytest

from dcr_opt import Instance, distances, read_instance, write_json
from dcr_opt.data import DATA_DIR, network_path
from dcr_opt.errors import FormatError, InstanceError
from dcr_opt.formats.oplib import STALE_GEN3, parse_solution
from dcr_opt.solution import evaluate


def test_json_round_trip(tmp_path):
    inst = Instance.from_points("rt", (1.5, -2), [(3, 10.25, 4, 7), (9, 0, 0, 0)], end=(5, 5),
                                transmission_range=12.5, budget="80Wh")
    path = tmp_path / "i.json"
    write_json(inst, path)
    back = read_instance(path)
    assert back.content_hash() == inst.content_hash()
    assert back.budget == "80Wh" and back.name == "rt" and back.ids == inst.ids


def _write(tmp_path, obj, name="x.json"):
    p = tmp_path / name
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return p


GOOD = {"name": "g", "depot": {"x": 0, "y": 0}, "transmission_range": 10,
        "nodes": [{"id": 1, "x": 1, "y": 1, "packets": 3}]}


@pytest.mark.parametrize("mutate, msg", [
    (lambda d: d.pop("nodes"), "missing"),
    (lambda d: d.update(extra=1), "unknown key"),
    (lambda d: d["nodes"][0].update(packets=-1), "packets"),
    (lambda d: d["nodes"][0].update(packets=2.5), "packets"),
    (lambda d: d["nodes"][0].update(id=0), "id"),
    (lambda d: d["nodes"].append(dict(d["nodes"][0])), "duplicate"),
    (lambda d: d.update(budget="5 furlongs"), "budget"),
    (lambda d: d.update(depot={"x": 0}), "depot"),
])
def test_json_errors_name_the_problem(tmp_path, mutate, msg):
    d = json.loads(json.dumps(GOOD))
    mutate(d)
    with pytest.raises((FormatError, InstanceError), match=msg):
        read_instance(_write(tmp_path, d))


def test_json_nan_and_malformed(tmp_path):
    text = json.dumps(GOOD).replace('"x": 1,', '"x": NaN,')
    with pytest.raises(FormatError, match="finite"):
        read_instance(_write(tmp_path, text))
    with pytest.raises(FormatError, match="malformed JSON"):
        read_instance(_write(tmp_path, "{not json"))


def test_schema_file_matches_reader():
    from dcr_opt.data import schema_path

    schema = json.loads(schema_path().read_text())
    assert set(schema["required"]) == {"name", "depot", "transmission_range", "nodes"}
    assert set(schema["properties"]) == {"name", "depot", "end", "transmission_range", "budget",
                                         "nodes"}
    assert schema["properties"]["nodes"]["items"]["properties"]["id"]["minimum"] == 1


def _ea4op_pairs(bench, max_n=400):
    for sol in sorted((bench / "oplib" / "solutions" / "ea4op").glob("gen*/*.sol")):
        inst_path = bench / "oplib" / "instances" / sol.parent.name / (sol.stem + ".oplib")
        base, gen = sol.stem.split("-")[:2]
        if inst_path.exists() and not (gen == "gen3" and base in STALE_GEN3):
            yield inst_path, sol


def _rescore(pairs) -> tuple[int, set[str]]:
    """Re-score EA4OP routes with the toolkit's rules; (routes checked, distance rules)."""
    rules = set()
    count = 0
    for inst_path, sol_path in pairs:
        inst = read_instance(inst_path)
        sol = parse_solution(sol_path.read_text())
        if inst.size > 1100:
            # Too large for a dense matrix in a unit test: apply the rule to the route only.
            idx = inst.to_indices(sol.route)
            d = distances.matrix(inst.distance_rule, inst.xy[idx])
            length = float(np.diag(d, 1).sum())
            score = int(inst.packets[sorted(set(idx))].sum())
        else:
            ev = evaluate(inst, "tsp", float(inst.budget), sol.route)
            length, score = ev.length, ev.objective
        assert score == sol.score, inst_path.name
        assert length == pytest.approx(sol.cost, abs=1e-9), inst_path.name
        rules.add(inst.distance_rule)
        count += 1
    return count, rules


def test_shipped_ea4op_routes_rescore():
    """The EA4OP routes shipped with the package re-score to their ROUTE_SCORE and
    ROUTE_COST (EUC_2D and ATT rules): runs everywhere, CI included."""
    shipped = DATA_DIR / "oplib"
    pairs = [(shipped / f"{sol.stem}.oplib", sol)
             for sol in sorted((shipped / "ea4op").glob("*.sol"))]
    assert len(pairs) == 5
    count, rules = _rescore(pairs)
    assert count == 5 and rules == {"EUC_2D", "ATT"}


def test_ea4op_routes_rescore(bench):
    """Every EA4OP route of the shared benchmarks re-scores likewise (every rule)."""
    count, rules = _rescore(_ea4op_pairs(bench))
    assert count > 100
    assert rules == {"EUC_2D", "CEIL_2D", "ATT", "GEO", "EXPLICIT"}


def test_oplib_depot_and_ids():
    inst = read_instance(DATA_DIR / "oplib" / "eil51-gen2-50.oplib")  # shipped with the package
    assert inst.ids[0] == 0 and 1 not in inst.ids and inst.size == 51
    assert inst.packets[0] > 0  # the depot's score counts
    assert inst.unit is None and inst.budget is not None


def test_oplib_unsupported_section(tmp_path):
    text = (DATA_DIR / "oplib" / "eil51-gen1-50.oplib").read_text()
    text = text.replace("DEPOT_SECTION", "FIXED_EDGES_SECTION\n1 2\n-1\nDEPOT_SECTION")
    with pytest.raises(FormatError, match="FIXED_EDGES_SECTION"):
        read_instance(_write(tmp_path, text, "bad.oplib"))
    text2 = (DATA_DIR / "oplib" / "eil51-gen1-50.oplib").read_text().replace(
        "EUC_2D", "MAN_2D")
    with pytest.raises(FormatError, match="MAN_2D"):
        read_instance(_write(tmp_path, text2, "bad2.oplib"))


def test_oplib_explicit_formats_agree(tmp_path):
    """The same symmetric matrix written in each EXPLICIT layout reads back identically."""
    rng = np.random.default_rng(0)
    n = 5
    a = rng.integers(1, 50, (n, n)).astype(float)
    m = np.triu(a, 1) + np.triu(a, 1).T
    layouts = {
        "FULL_MATRIX": [m[i, j] for i in range(n) for j in range(n)],
        "UPPER_ROW": [m[i, j] for i in range(n) for j in range(i + 1, n)],
        "LOWER_ROW": [m[i, j] for i in range(n) for j in range(i)],
        "UPPER_DIAG_ROW": [m[i, j] for i in range(n) for j in range(i, n)],
        "LOWER_DIAG_ROW": [m[i, j] for i in range(n) for j in range(i + 1)],
    }
    for fmt, vals in layouts.items():
        text = (f"NAME : t\nTYPE : OP\nDIMENSION : {n}\nCOST_LIMIT : 40\n"
                f"EDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : {fmt}\nEDGE_WEIGHT_SECTION\n"
                + " ".join(f"{v:g}" for v in vals)
                + "\nNODE_SCORE_SECTION\n" + "\n".join(f"{i + 1} {i}" for i in range(n))
                + "\nDEPOT_SECTION\n1\n-1\nEOF\n")
        inst = read_instance(_write(tmp_path, text, f"{fmt}.oplib"))
        assert np.array_equal(inst.dist, m), fmt


def test_tsiligirides():
    inst = read_instance(DATA_DIR / "tsiligirides" / "tsiligirides_problem_1_budget_05.txt")
    assert inst.end_is_distinct and inst.end == inst.size - 1
    assert inst.n_sensors == 30 and float(inst.budget) == 5.0
    assert inst.dist[0, 1] == pytest.approx(np.hypot(18 - 10.5, 15.9 - 14.4))  # first sensor
    assert inst.dist[0, inst.end] == pytest.approx(np.hypot(11.2 - 10.5, 14.1 - 14.4))


def test_thesis_network():
    inst = read_instance(network_path("Network1"))  # shipped with the package
    assert inst.n_sensors == 99 and inst.unit == "m" and inst.transmission_range == 500
    assert read_instance(network_path("N1"), transmission_range=200
                         ).transmission_range == 200


def test_format_override_and_detection(tmp_path):
    p = _write(tmp_path, "0 0 0 0\n1 3 4 5\n", "net.dat")
    assert read_instance(p).n_sensors == 1
    with pytest.raises(FormatError):
        read_instance(p, format="json")
    with pytest.raises(FormatError, match="cannot tell"):
        read_instance(_write(tmp_path, "hello\n", "what.dat"))


@pytest.mark.parametrize("rule", ["euclidean", "EUC_2D", "CEIL_2D", "ATT", "GEO"])
def test_blocked_distance_matrix_equals_the_direct_one(rule):
    """:func:`distances.matrix` fills the matrix in row blocks; the result is the rule
    applied to all pairs at once, with a zero diagonal, bit for bit."""
    rng = np.random.default_rng(1)
    n = distances.ROW_BLOCK + 45
    xy = np.round(rng.uniform(-80, 80, size=(n, 2)), 2)
    xy[7] = xy[3]  # co-located points keep the rule's own value (GEO: 1)
    direct = distances.RULES[rule](xy, xy)
    np.fill_diagonal(direct, 0.0)
    assert np.array_equal(distances.matrix(rule, xy), direct)


# ------------------------------------------------------------------ routes as files
def _cli(capsys, *argv):
    from ..conftest import run_main

    return run_main(capsys, *argv)


@pytest.mark.parametrize("source, extra", [
    (str(DATA_DIR / "oplib" / "eil51-gen2-50.oplib"), []),        # OPLib ids, depot 1
    ("@example", ["--budget", "40Wh", "--problem", "csp"]),        # ids 0..n, depot 0
    ("@N1", ["--budget", "60Wh"]),
])
def test_saved_routes_validate_and_round_trip(tmp_path, capsys, source, extra):
    """``solve --save-route`` writes an OPLib solution that ``validate --route`` accepts,
    with the same route, score and cost as the run reported."""
    sol = tmp_path / "r.sol"
    code, out, err = _cli(capsys, "solve", source, "--method", "ils", "--option",
                          "iterations=100", *extra, "--save-route", str(sol), "--json")
    assert code == 0, err
    result = json.loads(out)
    parsed = parse_solution(sol.read_text())
    assert list(parsed.route) == result["route"] and parsed.score == result["objective"]
    assert parsed.cost == pytest.approx(result["length"])
    code, out, err = _cli(capsys, "validate", source, *extra, "--route", str(sol), "--json")
    assert code == 0, err
    checked = json.loads(out)
    assert checked["agrees"] and checked["objective"] == result["objective"]


def test_a_path_route_round_trips(tmp_path):
    from dcr_opt.formats.oplib import format_solution

    inst = Instance.from_points("p", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)], end=(10, 0))
    route = (0, 1, 2, inst.ids[inst.end])
    ev = evaluate(inst, "tsp", 40.0, route)
    text = format_solution(inst, route, ev.objective, ev.length, 40.0)
    assert "TOUR_TYPE : path" in text and parse_solution(text).route == route


def test_a_file_that_disagrees_exits_1(tmp_path, capsys):
    src = DATA_DIR / "oplib" / "eil51-gen1-50.oplib"
    text = (DATA_DIR / "oplib" / "ea4op" / "eil51-gen1-50.sol").read_text()
    bad = tmp_path / "bad.sol"
    bad.write_text(text.replace("ROUTE_SCORE : 29", "ROUTE_SCORE : 30"))
    code, out, _ = _cli(capsys, "validate", str(src), "--route", str(bad))
    assert code == 1 and "DISAGREES" in out
    code, _, err = _cli(capsys, "validate", str(src), "--route", str(tmp_path / "none.sol"))
    assert code == 2 and "none.sol" in err
    code, _, err = _cli(capsys, "validate", str(src), "0", "--route", str(bad))
    assert code == 2 and "not both" in err


def test_committed_best_routes_validate_and_beat_the_table(bench):
    """Every route committed in benchmarks/results/best-routes/ (a route above the
    best-known table) is a valid route of its OPLib file, scores what its file says, and
    is above the table's value."""
    import csv
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "best-routes"
    routes = sorted(folder.glob("*.sol"))
    if not routes:
        pytest.skip("no committed best routes")
    with open(bench / "best_known.csv", encoding="utf-8") as fh:
        table = {r["instance"]: float(r["best_known"]) for r in csv.DictReader(fh)}
    for sol_path in routes:
        gen = sol_path.stem.split("-")[1]
        inst = read_instance(bench / "oplib" / "instances" / gen / f"{sol_path.stem}.oplib")
        sol = parse_solution(sol_path.read_text())
        ev = evaluate(inst, "tsp", float(inst.budget), sol.route)  # raises if invalid
        assert ev.objective == sol.score and ev.length == pytest.approx(sol.cost)
        assert ev.objective > table[sol_path.stem], sol_path.name
        assert "dcr-opt" in sol_path.read_text().split("NODE_SEQUENCE_SECTION")[0]
