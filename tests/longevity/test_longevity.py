import dataclasses
import json

import pytest

import dcr_opt.longevity.simulation as lg
from dcr_opt import Instance, generate
from dcr_opt.cli import main
from dcr_opt.data import network_path
from dcr_opt.errors import DcrError
from dcr_opt.formats import read_instance

E_ELEC_K = 100e-9 * 3200  # J per packet, electronics
AMP_K = 100e-12 * 3200  # J per packet per m^2


def two_sensors():
    return Instance.from_points("two", (0, 0), [(1, 30, 0, 0), (2, 40, 0, 0)],
                                transmission_range=12.0)


def test_energy_bookkeeping_matches_hand_calculation():
    cfg = lg.LongevityConfig(rounds=1, packets_per_round=(5, 5), battery_j=1.0, store_j=0.01)
    tsp, csp = lg.simulate(two_sensors(), [lg.Strategy.parse("tsp:greedy2"),
                                           lg.Strategy.parse("csp:greedy2")], 100.0, cfg)
    # TSP: both visited; each pays 5 * 0.01 storing and 5 * E_elec*k uploading at d = 0.
    e_tsp = 1.0 - 0.05 - 5 * E_ELEC_K
    r = tsp.rounds[0]
    assert r.delivered == 10 and r.lost == 0 and r.buffered == 0
    assert r.min_energy_j == pytest.approx(e_tsp) and r.mean_energy_j == pytest.approx(e_tsp)
    # CSP with budget 65: stop at sensor 1 (0-1-0 = 60 m) covers sensor 2 at 10 m.
    cfg65 = dataclasses.replace(cfg)
    (csp,) = lg.simulate(two_sensors(), [lg.Strategy.parse("csp:greedy2")], 65.0, cfg65)
    r = csp.rounds[0]
    e1 = 1.0 - 0.05 - 5 * E_ELEC_K
    e2 = 1.0 - 0.05 - 5 * (E_ELEC_K + AMP_K * 10.0**2)
    assert r.delivered == 10
    assert r.min_energy_j == pytest.approx(e2)
    assert r.mean_energy_j == pytest.approx((e1 + e2) / 2)


def _run(seed=0, **kw):
    inst = generate(15, 600, 600, seed=3, transmission_range=150)
    cfg = lg.LongevityConfig(rounds=60, packets_per_round=(0, 40), battery_j=60.0, buffer=50,
                             seed=seed, **kw)
    return lg.simulate(inst, [lg.Strategy.parse("tsp:greedy2"),
                              lg.Strategy.parse("csp:greedy2")], 900.0, cfg)


def test_nothing_vanishes_every_round():
    for h in _run():
        before = 0
        for r in h.rounds:
            assert before + r.sensed == r.delivered + r.lost + r.buffered
            before = r.buffered
        s = h.summary()
        assert s["sensed"] == s["delivered"] + s["lost"] + s["buffered"]
        assert h.fnd is not None  # the small battery makes sensors die


def test_same_seed_same_history():
    a, b, c = _run(seed=4), _run(seed=4), _run(seed=5)
    assert [h.rounds for h in a] == [h.rounds for h in b]
    assert [h.rounds for h in a] != [h.rounds for h in c]


def test_dead_sensors_are_never_visited_or_counted(monkeypatch):
    seen = []
    real = lg.solve

    def spy(inst, problem, budget, method, **kw):
        seen.append(set(inst.ids))
        return real(inst, problem, budget, method, **kw)

    monkeypatch.setattr(lg, "solve", spy)
    inst = generate(15, 600, 600, seed=3, transmission_range=150)
    cfg = lg.LongevityConfig(rounds=60, packets_per_round=(0, 40), battery_j=60.0, seed=1)
    (h,) = lg.simulate(inst, [lg.Strategy.parse("csp:greedy2")], 900.0, cfg)
    assert h.fnd is not None
    for k in range(1, len(seen)):
        assert seen[k] <= seen[k - 1]  # once dead, never planned on again
        assert len(seen[k]) - 1 <= h.rounds[k - 1].alive


def test_thesis_preset_tsp_outlives_csp():
    inst = read_instance(network_path("T1"), transmission_range=200)
    cfg = dataclasses.replace(lg.THESIS, rounds=2000, until="fnd")
    tsp, csp = lg.simulate(inst, [lg.Strategy.parse("tsp:greedy2"),
                                  lg.Strategy.parse("csp:greedy2")], lg.THESIS_BUDGET, cfg)
    assert tsp.fnd is not None and csp.fnd is not None and tsp.fnd > csp.fnd


def test_cli_longevity_outputs(tmp_path, capsys):
    out = tmp_path / "lg"
    code = main(["longevity", "@example", "--budget", "60Wh", "--rounds", "30",
                 "--packets-per-round", "0:50", "--buffer", "80", "--strategy", "tsp:greedy2",
                 "--strategy", "csp:ils", "--method-seed", "1", "--sweep", "0:50,50:100",
                 "--out", str(out)])
    assert code == 0
    header = (out / "rounds.csv").read_text().splitlines()[0]
    assert header == ("round,strategy,alive,min_energy_j,mean_energy_j,sensed,delivered,lost,"
                      "buffered")
    summary = json.loads((out / "summary.json").read_text())
    for key in ("fnd", "hnd", "lnd", "delivered", "lost", "delivered_fraction"):
        assert key in summary["strategies"]["tsp:greedy2"]
    assert len(summary["lifetime_sweep"]) == 4
    for png in ("alive.png", "delivered.png", "lifetime.png"):
        assert (out / png).stat().st_size > 1000
    assert "tsp:greedy2" in capsys.readouterr().out


@pytest.mark.parametrize("argv, needle", [
    (["--strategy", "vrp:greedy2"], "problem"),
    (["--strategy", "tsp:nope"], "unknown method"),
    (["--strategy", "greedy2"], "strategy"),
    (["--packets-per-round", "9:1"], "packets"),
])
def test_cli_longevity_errors(tmp_path, capsys, argv, needle):
    code = main(["longevity", "@example", "--budget", "60Wh", "--rounds", "2",
                 "--out", str(tmp_path), *argv])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_longevity_command_lists_every_file_it_writes(tmp_path, capsys):
    out = tmp_path / "lg"
    code = main(["longevity", "@T1", "--tr", "200", "--budget", "800Wh", "--rounds", "3",
                 "--sweep", "0:200", "--out", str(out)])
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert code == 0 and last.startswith("wrote ")
    listed = {p.strip() for p in last[len("wrote "):].split(",")}
    assert listed == {str(p) for p in out.iterdir()}


def test_a_budget_shorter_than_the_start_end_distance_is_refused():
    # Before, every round planned an infeasible route and the simulation ran on, with
    # nothing delivered: a result that looks like a network and says nothing.
    inst = Instance.from_points("open", (0, 0), [(1, 3, 4, 10)], end=(100, 0))
    with pytest.raises(DcrError, match="shorter than the start-end distance 100"):
        lg.simulate(inst, [lg.Strategy.parse("tsp:greedy2")], 50, lg.LongevityConfig(rounds=2))
    hist = lg.simulate(inst, [lg.Strategy.parse("tsp:greedy2")], 150,
                       lg.LongevityConfig(rounds=2))
    assert [r.round for r in hist[0].rounds] == [1, 2]
