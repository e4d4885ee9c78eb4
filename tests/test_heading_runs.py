"""The heading autopilot in the loop (issue 20): the bundled turns through our master with the real FMUs meet
their targets, both controller builds give the same bits, and switched off nothing changes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fmu_common.units import DEG, FT
from orchestrator.master import run
from orchestrator.report import summarize
from orchestrator.scenario import load_scenario


@pytest.fixture(scope="module")
def turn_15kn(native_plant_fmu, native_fmu):
    return run(load_scenario("turn-90-15kn"), native_plant_fmu, native_fmu)


def test_the_90_degree_turn_at_15_knots_meets_its_targets(turn_15kn):
    s = summarize(turn_15kn)
    assert s.heading_step_deg == pytest.approx(90.0)
    assert s.heading_settling_time_s is not None and s.heading_settling_time_s <= 150.0
    assert s.heading_overshoot_deg < 5.0
    depth = turn_15kn["plant.depth"] / FT
    assert np.all(np.abs(depth - 160.0) <= 5.0)            # throughout, not only after the turn
    assert s.turn_depth_excursion_ft <= 5.0
    # the rudder really is the 8080's: the plant follows the controller's order, not the scenario's 0
    order, rudder = turn_15kn["controller.rudder_order"], turn_15kn["plant.rudder"]
    assert np.max(np.abs(order)) > 10 * DEG and np.max(np.abs(rudder)) > 10 * DEG
    assert abs(rudder[-1] - order[-2]) < 0.5 * DEG     # settled: the rudder sits at the last order


def test_the_90_degree_turn_at_5_knots_reaches_the_order(native_plant_fmu, native_fmu):
    s = summarize(run(load_scenario("turn-90-5kn"), native_plant_fmu, native_fmu))
    assert s.heading_settling_time_s is not None and s.heading_overshoot_deg < 5.0


def test_the_turn_is_bit_identical_with_either_controller_build(fmu_dir, native_fmu, native_plant_fmu):
    scenario = dataclasses.replace(load_scenario("turn-90-15kn"), duration=120.0)
    python = run(scenario, native_plant_fmu, fmu_dir / "Controller8080.fmu")
    native = run(scenario, native_plant_fmu, native_fmu)
    assert sorted(python.signals) == sorted(native.signals)
    for name in python.signals:
        assert np.array_equal(python[name], native[name]), name
    assert np.max(np.abs(native["controller.rudder_order"])) > 10 * DEG


def test_switched_off_the_scenario_rudder_steers_and_the_autopilot_sends_nothing(native_plant_fmu, native_fmu):
    """thesis-turn (an open-loop 20 deg rudder): with heading_autopilot absent the plant's rudder follows the
    scenario, the controller's rudder D/A word stays at 8000H (0), and the default map has no connection
    from controller.rudder_order."""
    r = run(load_scenario("thesis-turn"), native_plant_fmu, native_fmu)
    assert r["plant.rudder"][-1] == pytest.approx(20 * DEG, abs=0.51 * DEG)   # within the 0.5 deg dead zone
    assert np.all(r["controller.dac_rudder"] == 0x8000) and np.all(r["controller.rudder_order"] == 0.0)
    assert np.all(r["controller.dac_trim_pump"] == 0x8000) and np.all(r["controller.dac_ballast_pump"] == 0x8000)


def test_a_controller_without_the_autopilot_is_refused(plant_fmu, float_lqr_fmu, float_lqr_map):
    """The float64 LQR FMU has no heading inputs: today's runs still go (the optional commands are not
    delivered), a scenario that switches the autopilot on is refused naming the variable."""
    from fmu_common.errors import InputError
    from orchestrator.connections import load_map
    cmap = load_map(float_lqr_map)
    short = dataclasses.replace(load_scenario("thesis-depth-60ft"), duration=5.0)
    assert len(run(short, plant_fmu, float_lqr_fmu, cmap).time) == 11
    turn = dataclasses.replace(load_scenario("turn-90-15kn"), duration=5.0)
    with pytest.raises(InputError, match=r"uses '(heading_autopilot|ordered_heading)', but the controller FMU "
                                         r"\(.*\) has no variable"):
        run(turn, plant_fmu, float_lqr_fmu, cmap)
