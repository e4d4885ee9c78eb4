"""The trim loop with the plant's tanks (issue 20.1 + 20.3): needs the plant branch's trim_pump_order,
ballast_pump_order inputs and initial_excess_weight / initial_excess_moment parameters. Without them every
test here FAILS (it does not skip): a merge that loses them must not pass silently."""

from __future__ import annotations

import numpy as np

from fmu_common.units import FT, LB
from orchestrator.master import run
from orchestrator.report.measures import PLANE_MEAN_WINDOW_S, PLANE_TRIM_BAND, time_within_for_good, trailing_mean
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


def test_out_of_trim_at_15_knots_the_trim_loop_takes_the_load_off_the_planes(native_plant_fmu, native_fmu):
    held = _run(native_plant_fmu, native_fmu, trim=False)
    trimmed = _run(native_plant_fmu, native_fmu, trim=True)

    def steady(r, plane):   # the plane's mean over the trailing minute (the planes dither about it)
        return trailing_mean(r.time, r[f"plant.{plane}"], PLANE_MEAN_WINDOW_S)

    last = trimmed.time >= trimmed.time[-1] - 60.0
    # with the loop both planes' steady angles come within +-1 deg within the 20 min and stay there
    for plane in ("stern_plane", "bow_plane"):
        inside = np.abs(steady(trimmed, plane)) <= PLANE_TRIM_BAND
        assert time_within_for_good(trimmed.time, inside) is not None, plane
    assert np.max(np.abs(trimmed["plant.depth"][last] - 160.0 * FT)) <= 1.0 * FT
    assert np.any(trimmed["controller.ballast_pump_order"] != 0.0) and np.any(trimmed["controller.trim_pump_order"] != 0.0)
    # the water pumped is the load: 100,000 lb out of the auxiliary tank (within the dead band's 10,000 lb)
    pumped_out = trimmed["plant.auxiliary_tank"][0] - trimmed["plant.auxiliary_tank"][-1]
    assert abs(pumped_out - 100000.0 * LB) <= 10000.0 * LB
    assert np.all(held["controller.ballast_pump_order"] == 0.0)
    # without the loop the bow planes carry the load for ever, steadily beyond the band
    assert np.min(np.abs(steady(held, "bow_plane")[last])) > 2.0 * PLANE_TRIM_BAND
