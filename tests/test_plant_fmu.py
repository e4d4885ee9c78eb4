"""The real SubmarinePlant.fmu (built by pythonfmu, patched, loaded by fmpy): contents, validity, physics
seen through the FMI interface, bad input, and state roll-back."""

import math
import subprocess
import sys
import zipfile
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from orchestrator.fmu_instance import FmuCallError, FmuInstance

from fmu_common.thesis import TRIM_SPEED as U0
from fmu_common.units import DEG, FT


def run(fmu, stop, step=1.0, parameters=None, inputs=None, at=None, record=("depth", "pitch", "speed")):
    """Step the plant to `stop` s; `inputs` applied from t = `at` (default 0). Returns {name: array}."""
    out = {name: [] for name in ("time", *record)}
    with FmuInstance(fmu) as plant:
        plant.initialize(parameters=parameters or {})
        n = int(round(stop / step))
        for k in range(n):
            t = k * step
            if inputs and t >= (at or 0.0):
                for name, value in inputs.items():
                    plant.set(name, value)
            plant.do_step(t, step)
            out["time"].append(t + step)
            for name in record:
                out[name].append(plant.get(name))
    return {k: np.array(v) for k, v in out.items()}


def test_archive_carries_code_vehicles_and_requirements(plant_fmu):
    names = zipfile.ZipFile(plant_fmu).namelist()
    for needed in ("resources/submarine_plant_fmu.py", "resources/plant_fmu/dynamics.py",
                   "resources/plant_fmu/terms.py",
                   "resources/plant_fmu/vehicles/hypothetical-sub.toml",
                   "resources/plant_fmu/vehicles/healey-lienard-sdv.toml",
                   "resources/fmu_common/variables.py", "resources/requirements.txt",
                   "binaries/linux64/SubmarinePlant.so", "modelDescription.xml"):
        assert needed in names
    assert not any("__pycache__" in n for n in names)
    assert b"numpy" in zipfile.ZipFile(plant_fmu).read("resources/requirements.txt")


def test_fmpy_validate_finds_no_problem_and_units_are_declared(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []
    root = ET.fromstring(zipfile.ZipFile(plant_fmu).read("modelDescription.xml"))
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    assert {"m", "rad", "m/s", "rad/s", "s"} <= units
    reals = {sv.get("name"): sv.find("Real") for sv in root.iter("ScalarVariable") if sv.find("Real") is not None}
    assert all(r.get("unit") for r in reals.values())
    assert reals["depth"].get("displayUnit") == "ft"
    assert reals["pitch"].get("displayUnit") == "deg"
    assert root.find("ModelStructure/InitialUnknowns") is not None


def test_guid_is_fixed_per_version(tmp_path):
    import build
    from fmu_common.build.fmu_build import build_fmu
    from plant_fmu.build.fmu_spec import PLANT_SPEC
    guids = []
    for sub in ("a", "b"):
        path = build_fmu(PLANT_SPEC, tmp_path / sub, version="9.9.9")
        guids.append(ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml")).get("guid"))
    assert guids[0] == guids[1]
    assert build.specs()[0].model_name == "SubmarinePlant"


def test_fmpy_simulate_with_no_options_is_a_steady_trimmed_run(plant_fmu):
    result = simulate_fmu(str(plant_fmu))
    assert result["time"][-1] == pytest.approx(300.0)
    assert np.max(np.abs(result["depth"] - 100 * FT)) < 1e-3
    assert np.max(np.abs(result["pitch"])) < 1e-6
    assert np.max(np.abs(result["speed"] - U0)) < 1e-6


def test_trim_holds_depth_pitch_and_speed_for_300_s(plant_fmu):
    r = run(plant_fmu, 300.0, step=0.5)
    assert np.max(np.abs(r["depth"] - 100 * FT)) < 1e-3      # 1 mm
    assert np.max(np.abs(r["pitch"])) < 1e-6                # rad
    assert np.max(np.abs(r["speed"] - U0)) < 1e-6           # m/s


def test_stern_plane_step_pitches_bow_down_and_dives(plant_fmu):
    r = run(plant_fmu, 30.0, inputs={"stern_plane_order": 5 * DEG})
    assert r["pitch"][-1] < -1 * DEG
    assert r["depth"][-1] > 100 * FT + 3.0
    assert np.all(np.diff(r["pitch"][5:]) < 0)


def test_bow_plane_step_pitches_bow_up_and_rises(plant_fmu):
    r = run(plant_fmu, 30.0, inputs={"bow_plane_order": 5 * DEG})
    assert r["pitch"][-1] > 0.05 * DEG
    assert r["depth"][-1] < 100 * FT - 1.0


def test_speed_order_25_34_to_15_21_ft_s_settles_on_the_new_speed(plant_fmu):
    r = run(plant_fmu, 1500.0, step=5.0, parameters={"integration_step": 0.25},
            inputs={"command_speed": 15.21 * FT})
    speed_ft = r["speed"] / FT
    assert np.all(np.diff(speed_ft) <= 1e-9)           # monotone slow-down, no overshoot
    assert speed_ft[-1] == pytest.approx(15.21, abs=0.1)
    assert abs(speed_ft[-1] - speed_ft[-13]) < 0.05     # settled: < 0.05 ft/s change over the last 60 s


def test_20_degree_rudder_gives_a_steady_turn_with_speed_loss(plant_fmu):
    r = run(plant_fmu, 400.0, step=2.0, inputs={"rudder_order": 20 * DEG},
            record=("speed", "r", "heading", "rudder", "roll"))
    assert r["rudder"][-1] == pytest.approx(19.5 * DEG, abs=1e-9)  # stops a dead zone short of 20 deg
    rate_late, rate_earlier = r["r"][-1], r["r"][-26]
    assert rate_late < 0                                           # positive rudder: bow to port
    assert rate_late == pytest.approx(rate_earlier, rel=0.02)      # steady turn
    loss = 1 - r["speed"][-1] / U0
    assert 0.15 < loss < 0.5                                       # submarines lose 20-50 % in hard turns
    assert abs(r["heading"][-1]) > 2 * math.pi                    # more than a full circle in 400 s


def test_plane_limit_switch_removes_the_36_degree_stop(plant_fmu):
    common = dict(parameters={"plane_rate": 50 * DEG}, inputs={"stern_plane_order": 60 * DEG},
                  record=("stern_plane",))
    limited = run(plant_fmu, 3.0, **common)
    common["parameters"] = {"plane_rate": 50 * DEG, "plane_limits": False}
    free = run(plant_fmu, 3.0, **common)
    assert limited["stern_plane"][-1] == pytest.approx(35.5 * DEG)
    assert free["stern_plane"][-1] == pytest.approx(59.5 * DEG)


def test_surfaces_ignore_orders_inside_the_dead_zone(plant_fmu):
    r = run(plant_fmu, 5.0, inputs={"bow_plane_order": 0.4 * DEG}, record=("bow_plane",))
    assert np.all(r["bow_plane"] == 0.0)


def test_nan_input_is_refused_naming_the_variable_and_the_state_survives(plant_fmu):
    with FmuInstance(plant_fmu) as plant:
        plant.initialize()
        plant.do_step(0.0, 1.0)
        depth = plant.get("depth")
        plant.set("stern_plane_order", float("nan"))
        plant.set("command_speed", float("inf"))
        assert any("stern_plane_order' must be finite" in m for m in plant.errors())
        assert plant.get("stern_plane_order") == 0.0            # the bad value never got in
        with pytest.raises(FmuCallError, match="doStep.*refused.*command_speed' must be finite"):
            plant.do_step(1.0, 1.0)                              # fmi2Discard while a value is refused
        assert plant.get("depth") == depth                       # state untouched
        plant.set("stern_plane_order", 0.0)
        plant.set("command_speed", U0)
        plant.do_step(1.0, 1.0)                                  # good values again: it steps on
        assert plant.get("depth") == pytest.approx(depth, abs=1e-6)


def test_missing_vehicle_file_is_refused_at_initialisation(plant_fmu, tmp_path):
    with FmuInstance(plant_fmu) as plant:
        plant.initialize(parameters={"vehicle": str(tmp_path / "nowhere.toml")})
        assert any("nowhere.toml" in m and "bundled vehicles" in m for m in plant.errors())
        with pytest.raises(FmuCallError, match="doStep.*refused: initialisation failed.*nowhere.toml"):
            plant.do_step(0.0, 1.0)


def test_the_sdv_loads_by_name_and_trims(plant_fmu):
    r = run(plant_fmu, 60.0, parameters={"vehicle": "healey-lienard-sdv", "initial_speed": 1.9},
            inputs={"command_speed": 1.9})
    assert np.max(np.abs(r["speed"] - 1.9)) < 1e-9
    assert np.max(np.abs(r["depth"] - 100 * FT)) < 1e-6


def test_state_roll_back_replays_a_step_bit_for_bit(plant_fmu):
    with FmuInstance(plant_fmu) as plant:
        plant.initialize()
        plant.set("stern_plane_order", 4 * DEG)
        plant.do_step(0.0, 5.0)
        saved = plant.get_state()
        plant.do_step(5.0, 5.0)
        first = [plant.get(n) for n in ("depth", "pitch", "stern_plane", "u", "w", "q")]
        plant.set_state(saved)
        plant.do_step(5.0, 5.0)
        again = [plant.get(n) for n in ("depth", "pitch", "stern_plane", "u", "w", "q")]
        plant.free_state(saved)
    assert first == again


def test_cli_fmpy_simulate_runs_the_fmu(plant_fmu, tmp_path):
    out = tmp_path / "plant.csv"
    subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(plant_fmu),
                    "--stop-time", "20", "--output-file", str(out)], check=True, capture_output=True)
    header = out.read_text().splitlines()[0]
    assert "depth" in header and "pitch" in header


# --- the sea (plant_fmu/seaway.py, docs/plant.md "The sea") ------------------------------------------------

def test_sea_state_4_moves_the_boat_and_reports_the_elevation(plant_fmu):
    record = ("depth", "pitch", "wave_elevation")
    calm = run(plant_fmu, 200, record=record)
    sea = run(plant_fmu, 200, parameters={"sea_state": 4, "initial_depth": 60 * FT}, record=record)
    deep = run(plant_fmu, 200, parameters={"sea_state": 4, "initial_depth": 400 * FT}, record=record)
    assert np.all(calm["wave_elevation"] == 0.0)
    # H_1/3 = 1.88 m: 200 s is some 25 waves, so only a loose check of 4 * std (the tight one: test_seaway)
    assert 1.0 < 4 * sea["wave_elevation"].std() < 3.0
    # same realisation at any depth (the boat barely moves horizontally differently): the surface is the sea's
    pitch_sea, pitch_deep = (np.abs(np.diff(r["pitch"])).mean() for r in (sea, deep))
    assert pitch_deep < 0.1 * pitch_sea


def test_same_seed_same_run_other_seed_other_run(plant_fmu):
    a, b, c = (run(plant_fmu, 30, parameters={"sea_state": 5, "wave_seed": s, "initial_depth": 20.0},
                   record=("depth", "wave_elevation"))
               for s in (5, 5, 6))
    assert np.array_equal(a["depth"], b["depth"]) and np.array_equal(a["wave_elevation"], b["wave_elevation"])
    assert not np.array_equal(a["depth"], c["depth"])


@pytest.mark.parametrize("parameters", [{"sea_state": 1}, {"sea_state": 4, "spectrum": "bretschneider"},
                                        {"significant_wave_height": 2.0}])
def test_a_sea_the_table_cannot_make_is_refused_at_initialisation(plant_fmu, parameters):
    with pytest.raises(FmuCallError):
        run(plant_fmu, 1, parameters=parameters)
