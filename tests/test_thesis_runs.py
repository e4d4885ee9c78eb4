"""The thesis's runs (section III.A.2, Figs. 8-11) with the real FMUs: SubmarinePlant and Controller8080
(the 8080 firmware on the emulated CPU), our master, Gauss-Seidel at 0.5 s. Each expectation is a
physical statement with a bound around what we measured (numbers in docs/orchestrator.md)."""


import numpy as np
import pytest

from orchestrator.master import run
from orchestrator.report import summarize
from fmu_common.thesis import SPEED_STEP_FTPS
from fmu_common.units import DEG, FT
from orchestrator.scenario import load_scenario, parse_toml

LIMIT = 36.0  # deg, PLGEN


@pytest.fixture(scope="module")
def controller_8080(fmu_dir):
    return fmu_dir / "Controller8080.fmu"


@pytest.fixture(scope="module")
def runs(plant_fmu, controller_8080):
    names = ("thesis-speed-change", "thesis-turn", "thesis-depth-60ft", "thesis-depth-60ft-unconstrained",
             "thesis-depth-60ft-slow-planes")
    return {name: run(load_scenario(name), plant_fmu, controller_8080) for name in names}


def test_depth_change_reaches_160_ft_within_the_plane_limits(runs):
    r = runs["thesis-depth-60ft"]
    s = summarize(r)
    depth = r["plant.depth"] / FT
    assert np.all(np.abs(depth[r.time < 100] - 100.0) < 0.05)      # held before the order
    assert abs(depth[-1] - 160.0) < 1.0                             # there at 400 s
    assert s.overshoot_ft < 2.0                                     # measured 0.56 ft
    assert s.settling_time_s < 150.0                                # measured 116 s into +-1.2 ft
    assert s.max_abs_stern_deg <= LIMIT and s.max_abs_bow_deg <= LIMIT
    assert s.max_abs_pitch_deg < 5.0                                # measured 2.5 deg
    assert s.overruns == 0 and s.max_busy_fraction < 0.1            # a 17 ms pass in a 0.5 s period


def test_the_card_deck_run_is_the_toml_run(runs, plant_fmu, controller_8080):
    cards = run(load_scenario("thesis-depth-60ft-cards"), plant_fmu, controller_8080)
    assert np.array_equal(cards["plant.depth"], runs["thesis-depth-60ft"]["plant.depth"])


def test_without_limiter_and_plane_limits_the_planes_go_far_past_36_degrees(runs):
    """Thesis Fig. 11: 'large deflections of the planes ... not achievable'. With our boat the unlimited
    law does worse than the thesis shows: the orders run to the D/A limit and the boat departs."""
    s = summarize(runs["thesis-depth-60ft-unconstrained"])
    assert s.max_abs_bow_deg > 90.0 and s.max_abs_stern_deg > 90.0   # measured 458 deg (D/A stop)
    assert s.overshoot_ft > 50.0                                      # measured 165 ft (225 ft before the free surface)


def test_with_5_degree_per_second_planes_the_lqr_law_limit_cycles(runs):
    r = runs["thesis-depth-60ft-slow-planes"]
    s = summarize(r)
    assert s.overshoot_ft > 10.0                                      # measured 20.3 ft
    assert s.settling_time_s is None                                  # never settles in 400 s
    bow = r["plant.bow_plane"] / DEG
    at_stop = np.abs(bow) > LIMIT - 0.6
    assert np.count_nonzero(np.diff(at_stop.astype(int)) == 1) >= 3   # reaches the stops again and again


def test_turn_holds_depth_while_the_boat_slows_and_circles(runs):
    r = runs["thesis-turn"]
    depth = r["plant.depth"] / FT
    assert np.max(np.abs(depth - 100.0)) < 2.0                        # measured 1.06 ft
    speed = r["plant.speed"] / FT
    assert 15.0 < speed[-1] < 21.0                                    # measured 17.5 ft/s from 25.34
    heading = r["plant.heading"] / DEG
    assert abs(heading[-1]) > 360.0                                   # more than a full circle


def test_speed_change_holds_depth_and_slows_towards_15_21_ft_s(runs):
    r = runs["thesis-speed-change"]
    depth = r["plant.depth"] / FT
    assert np.max(np.abs(depth - 100.0)) < 0.1
    speed = r["plant.speed"] / FT
    after = r.time >= 50.0
    assert np.all(np.diff(speed[after]) <= 1e-12)                     # monotone slow-down
    assert 15.21 < speed[-1] < 17.5                                   # measured 16.62 ft/s at 400 s (tau ~200 s)


def test_the_table_index_follows_the_speed(runs):
    r = runs["thesis-speed-change"]
    iu = r["controller.table_index"]
    speed = r["plant.speed"] / FT
    # IU = floor(u / 1.689 ft/s) of the speed the controller sampled (one step earlier in the record)
    expect = np.clip(np.floor(speed[:-1] / SPEED_STEP_FTPS + 1e-9), 1, 18)
    assert np.mean(iu[1:] == expect) > 0.98
    assert iu[1] == 15 and iu[-1] == 9


def _twenty_feet_down(name: str, sample_period: float):
    """200 s from 100 ft at 25.34 ft/s; at 10 s the ordered depth becomes 120 ft."""
    return parse_toml(f"""
[scenario]
name = "{name}"
duration_s = 200.0
sample_period_s = {sample_period}
[initial]
depth_ft = 100.0
speed_ftps = 25.34
[[change]]
time_s = 10.0
ordered_depth_ft = 120.0
""", f"{name}.toml")


def test_our_8080_controller_drives_a_plain_linear_plant_fmu(linear_plant_fmu, controller_8080):
    """Swap the plant: Controller8080 against the thesis's linear model (full variant) as an FMU."""
    scenario = _twenty_feet_down("linear-20ft", 0.5)
    from orchestrator.connections import default_map
    cmap = default_map()
    for key in ("command_speed", "rudder"):
        cmap.commands[key] = None
    for key in ("plane_limits", "initial_speed"):
        cmap.options[key] = None
    r = run(scenario, linear_plant_fmu, controller_8080, cmap)
    depth = r["plant.depth"] / FT
    assert abs(depth[-1] - 120.0) < 1.0
    assert np.max(depth) < 125.0


def test_full_model_gains_settle_faster_than_the_thesis_gains(runs, plant_fmu, controller_8080):
    full = summarize(run(load_scenario("full-depth-60ft"), plant_fmu, controller_8080))
    thesis = summarize(runs["thesis-depth-60ft"])
    assert full.settling_time_s < 0.8 * thesis.settling_time_s     # measured 78 s against 116 s
    assert full.overshoot_ft < 0.5                                  # measured 0.17 ft
    assert full.max_abs_stern_deg <= LIMIT and full.max_abs_bow_deg <= LIMIT


def test_a_quarter_second_sample_period_reaches_the_firmware(plant_fmu, controller_8080):
    """The master passes the scenario's period to controller.sample_period, so the 8080's rate weights
    (1/(70 h)) match and the loop behaves: a 20 ft depth change at h = 0.25 s."""
    scenario = _twenty_feet_down("quarter", 0.25)
    r = run(scenario, plant_fmu, controller_8080)
    assert len(r.time) == 801
    depth = r["plant.depth"] / FT
    assert abs(depth[-1] - 120.0) < 1.0 and np.max(depth) < 121.5


def test_cli_compare_overlays_two_runs_and_tabulates_them(plant_fmu, controller_8080, tmp_path, capsys):
    from orchestrator.__main__ import main
    code = main(["compare", "thesis-depth-60ft", "full-depth-60ft", "--plant", str(plant_fmu),
                 "--controller", str(controller_8080), "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert (tmp_path / "compare_thesis-depth-60ft_full-depth-60ft.png").stat().st_size > 20_000
    settle = next(line for line in out.splitlines() if line.startswith("settling time (s)")).split()[-2:]
    assert float(settle[1]) < float(settle[0])   # full gains settle sooner (78 s against 116 s)
