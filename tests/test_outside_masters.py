"""Other masters run the same loop from our system descriptions and give the same trajectories as ours:
libcosim (libcosimpy) from the OSP system structure and from the SSP file, and a container FMU made by
fmu-manipulation-toolbox run by fmpy. All three step Jacobi-fashion, so they are compared with our Jacobi
mode, with our 8080 controller and with a float64 one of other names, and with the native pair (the FMUs of
the system descriptions in fmus/native/). Tolerance: 1e-9 of each signal's largest magnitude (we measured
bit-identical trajectories)."""

import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from orchestrator.connections import default_map, load_map
from orchestrator.container import make_container
from orchestrator.libcosim_runner import run_libcosim
from orchestrator.master import Ordering, run
from fmu_common.units import FT
from orchestrator.scenario import load_scenario
from orchestrator.system_description import ssp_archive

SIGNALS = ("depth", "pitch", "speed", "stern_plane", "bow_plane")
TOL = 1e-9


@pytest.fixture(scope="module", params=["Controller8080", "FloatLqrController", "native pair"])
def loop(request, plant_fmu, fmu_dir, float_lqr_fmu, float_lqr_map):
    """The depth change (200 s) with our 8080 controller (default map), the float64 one (map file), or the
    native pair (default map)."""
    scenario = load_scenario("thesis-depth-60ft", duration=200.0)
    plant = plant_fmu
    if request.param == "Controller8080":
        controller, cmap = fmu_dir / "Controller8080.fmu", default_map()
    elif request.param == "native pair":
        plant, controller = request.getfixturevalue("native_plant_fmu"), request.getfixturevalue("native_fmu")
        cmap = default_map()
    else:
        controller, cmap = float_lqr_fmu, load_map(float_lqr_map)
    ours = run(scenario, plant, controller, cmap, Ordering.JACOBI)
    return scenario, cmap, ours, controller, plant


def _close(ours, theirs, first=0):
    for name in SIGNALS:
        a, b = ours[f"plant.{name}"][first:], theirs[name][first:]
        scale = max(1e-12, float(np.max(np.abs(a))))
        assert np.max(np.abs(a - b)) <= TOL * scale, name


def test_libcosim_from_the_osp_system_structure_agrees_with_our_jacobi_mode(loop):
    scenario, cmap, ours, controller, plant_fmu = loop
    t, signals, _ = run_libcosim(scenario, plant_fmu, controller, {"plant": list(SIGNALS)}, cmap)
    assert np.array_equal(t, ours.time)
    # libcosim's observer has no values before the first step: compare from t = h on
    _close(ours, {n: signals[f"plant.{n}"] for n in SIGNALS}, first=1)
    assert ours["plant.depth"][-1] / FT - 100.0 > 20.0   # the manoeuvre really happened (131 ft at 200 s)


def test_libcosim_loads_our_ssp_file(loop, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    scenario, cmap, ours, controller, plant_fmu = loop
    ssp = ssp_archive(plant_fmu, controller, scenario.sample_period, tmp_path / "loop.ssp", cmap)
    zipfile.ZipFile(ssp).extractall(tmp_path / "ssp")
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(tmp_path / "ssp"))
    assert ex.num_slaves() == 2
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    ex.step(100)  # 50 s of trimmed flight before the depth order: nothing may move
    plant = ex.slave_index_from_instance_name("plant")
    refs = {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference
            for v in ex.slave_variables(plant)}
    depth = observer.last_real_values(plant, [refs["depth"]])[0]
    assert depth == pytest.approx(ours["plant.depth"][100], abs=1e-12)


def test_container_fmu_run_by_fmpy_agrees_with_our_jacobi_mode(loop, tmp_path):
    scenario, cmap, ours, controller, plant_fmu = loop
    container = make_container(plant_fmu, controller, tmp_path / "Loop.fmu", scenario.sample_period, cmap)
    z0, z1 = scenario.initial["ordered_depth"], scenario.commands_at(scenario.duration)["ordered_depth"]
    name = cmap.commands["ordered_depth"].name
    signal = np.array([(0.0, z0), (100.0, z0), (100.0, z1)], dtype=[("time", float), (name, float)])
    theirs = simulate_fmu(str(container), stop_time=scenario.duration, output_interval=scenario.sample_period,
                          input=signal, output=list(SIGNALS))
    assert len(theirs) == len(ours.time)
    _close(ours, theirs)
