"""The trim loop with the plant's tanks (issue 20.1 + 20.3): needs the plant branch's trim_pump_order,
ballast_pump_order inputs and initial_excess_weight / initial_excess_moment parameters. Without them every
test here FAILS (it does not skip): a merge that loses them must not pass silently."""

from __future__ import annotations

import numpy as np
import pytest

from fmu_common.units import DEG, FT
from orchestrator.master import run
from orchestrator.scenario import parse_toml

OUT_OF_TRIM = """
[scenario]
name = "out-of-trim-15kn"
duration_s = {duration}
sample_period_s = 0.5
trim_control = {trim}

[initial]
depth_ft = 160.0
speed_ftps = 25.335
excess_weight_lb = 100000.0
excess_moment_ftlb = 3000000.0
"""


def _run(native_plant_fmu, native_fmu, trim: bool, duration: float = 1200.0):
    scenario = parse_toml(OUT_OF_TRIM.format(duration=duration, trim=str(trim).lower()), "out-of-trim.toml")
    return run(scenario, native_plant_fmu, native_fmu)


def test_the_plant_has_the_inputs_the_trim_loop_drives(native_plant_fmu):
    from fmpy import read_model_description
    names = {v.name: v.causality for v in read_model_description(str(native_plant_fmu)).modelVariables}
    for name in ("trim_pump_order", "ballast_pump_order"):
        assert names.get(name) == "input", f"the plant FMU has no input {name!r} (branch plant, issue 20.1)"


@pytest.mark.xfail(strict=True, reason="issue 20's target not met yet: the mean planes still swing up to 6.3 deg in "
                   "the last minute of 20 (measured on the merged plant and trim loop); strict: a pass fails "
                   "until this marker is removed")
def test_out_of_trim_at_15_knots_the_trim_loop_takes_the_load_off_the_planes(native_plant_fmu, native_fmu):
    held = _run(native_plant_fmu, native_fmu, trim=False)
    trimmed = _run(native_plant_fmu, native_fmu, trim=True)
    mean_planes = lambda r: 0.5 * (r["plant.stern_plane"] + r["plant.bow_plane"])   # noqa: E731
    last = trimmed.time >= trimmed.time[-1] - 60.0
    # without the loop the planes hold the load for ever; with it they come back within +-1 deg in 20 min
    assert np.max(np.abs(mean_planes(trimmed)[last])) <= 1.0 * DEG
    assert np.max(np.abs(trimmed["plant.depth"][last] - 160.0 * FT)) <= 1.0 * FT
    assert np.any(trimmed["controller.ballast_pump_order"] != 0.0) and np.any(trimmed["controller.trim_pump_order"] != 0.0)
    assert np.all(held["controller.ballast_pump_order"] == 0.0)
    # without the loop the planes still carry the load at the end (an angle the loop does not leave)
    held_planes = np.abs(mean_planes(held)[last])
    assert np.min(held_planes) > np.max(np.abs(mean_planes(trimmed)[last]))
