"""A pair of FMUs reset and run again (a sweep worker's reuse) gives the bits of a fresh pair, and the
master's batched get/set (FmuInstance.transfer) moves every value as the one-by-one get/set does."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from orchestrator.fmu_instance import FmuInstance
from orchestrator.master import run, run_instances
from orchestrator.scenario import load_scenario


def _short(name: str, duration: float):
    return replace(load_scenario(name), duration=duration)


@pytest.mark.parametrize("pair, second", [("native", "thesis-depth-60ft"), ("native", "depth-60ft-ss4"),
                                          ("pythonfmu", "thesis-depth-60ft")])
def test_a_reset_pair_runs_the_next_scenario_bit_identical_to_fresh_instances(pair, second, request):
    if pair == "native":
        plant, controller = request.getfixturevalue("native_plant_fmu"), request.getfixturevalue("native_fmu")
    else:
        fmus = request.getfixturevalue("fmu_dir")
        plant, controller = fmus / "SubmarinePlant.fmu", fmus / "Controller8080.fmu"
    first = _short("thesis-turn", 80.0)       # a turn first: the boat's state ends elsewhere
    scenario = _short(second, 130.0)           # its depth order at 100 s
    fresh = run(scenario, plant, controller)
    with FmuInstance(plant, "plant") as p, FmuInstance(controller, "controller") as c:
        before = run_instances(first, p, c)
        p.reset()
        c.reset()
        reused = run_instances(scenario, p, c)
    assert reused.signals.keys() == fresh.signals.keys()
    for name, values in fresh.signals.items():
        assert np.array_equal(reused[name], values), name
    assert abs(before["plant.heading"][-1] - fresh["plant.heading"][-1]) > 0.1   # rad: the first run turned
    assert np.ptp(fresh["plant.depth"]) > 0.3   # and this one moved: the order was obeyed


def test_a_transfer_moves_each_value_as_get_and_set_do(native_plant_fmu, native_fmu):
    """Every output of both native FMUs through one transfer, in a mixed order of types, equals get() of
    each; a set through a transfer reads back through get()."""
    with FmuInstance(native_plant_fmu, "plant") as p, FmuInstance(native_fmu, "controller") as c:
        for fmu in (p, c):
            fmu.initialize(0.0, 10.0)
            fmu.do_step(0.0, 0.5)
            outputs = [v.name for v in fmu.description.modelVariables if v.causality == "output"][::-1]
            get = fmu.transfer(outputs, "Get")
            get()
            assert [buf[i] for buf, i in get.slots] == [fmu.get(n) for n in outputs]
        put = c.transfer(["iw2", "depth", "iw1"], "Set")
        for (buf, i), value in zip(put.slots, [2, 33.5, 4]):
            buf[i] = value
        put()
        assert [c.get(n) for n in ("iw2", "depth", "iw1")] == [2, 33.5, 4]


FAN_OUT = """[connections]
"controller.depth" = "plant.measured_depth"
"controller.pitch" = "plant.measured_pitch"
"controller.speed" = "plant.speed"
"plant.stern_plane_order" = "controller.stern_plane_order"
"plant.bow_plane_order" = "controller.stern_plane_order"
"""


@pytest.mark.parametrize("fan_out", [False, True])
def test_every_connected_input_holds_its_sources_value_at_every_step(native_plant_fmu, native_fmu, tmp_path,
                                                                     fan_out):
    """Gauss-Seidel: the controller's inputs are the plant's outputs at t_n, the plant's the controller's new
    outputs, read back by name. The default map sets the inputs straight from the output buffers; one output
    feeding two inputs (fan_out) makes the master copy them instead: both paths checked."""
    from orchestrator.connections import default_map, load_map, resolve
    from orchestrator.master import Stepper
    if fan_out:
        (tmp_path / "map.toml").write_text(FAN_OUT)
        cmap = load_map(tmp_path / "map.toml")
    else:
        cmap = default_map()
    scenario = _short("thesis-depth-60ft", 130.0)
    with FmuInstance(native_plant_fmu, "plant") as p, FmuInstance(native_fmu, "controller") as c:
        stepper = Stepper(scenario, p, c, cmap)
        connections = resolve(cmap, stepper.variables)
        assert bool(stepper.sides["plant"]._copies) == fan_out   # which path the plant's inputs take
        for n in range(int(round(scenario.duration / scenario.sample_period))):
            stepper.deliver(stepper.schedule.get(n))
            plant_at_t = {frm.name: p.get(frm.name) for frm, to in connections if frm.role == "plant"}
            stepper.step()
            for frm, to in connections:
                expected = plant_at_t[frm.name] if frm.role == "plant" else c.get(frm.name)
                assert stepper.fmus[to.role].get(to.name) == expected, (n, str(frm), str(to))
        assert p.get("bow_plane_order") != 0.0
