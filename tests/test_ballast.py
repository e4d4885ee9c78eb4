"""Variable weight and plane jams through the real SubmarinePlant FMUs (pythonfmu and native): trim tanks,
the auxiliary tank, flooding, the main ballast blow, the initial out-of-trim condition (docs/plant.md,
"Variable weight"), checked from outside against hand calculations from the vehicle file, and the two
builds bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fmu_common.thesis import TRIM_SPEED as U0
from fmu_common.units import DEG, FT, FT_LBF, LBF
from orchestrator.fmu_instance import FmuCallError, FmuInstance
from plant_fmu.ballast import STORE_NAMES
from plant_fmu.variables import PLANT_VARIABLES
from plant_fmu.vehicle import load_vehicle

BOAT = load_vehicle("hypothetical-sub")
TANKS = BOAT.ballast.tanks            # forward trim, after trim, auxiliary, flooding, main ballast
OUTPUTS = [v.name for v in PLANT_VARIABLES if v.causality.value == "output"]


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def fmu(request, plant_fmu):
    return plant_fmu if request.param == "pythonfmu" else request.getfixturevalue("native_plant_fmu")


def run(fmu, stop, step=0.5, parameters=None, schedule=(), record=OUTPUTS, state_at=None):
    """Step to `stop` s; `schedule` is [(t, {input: value})] applied from t on. Returns {name: array},
    and with `state_at` also replays from the FMU state saved at that time: (arrays, replayed arrays)."""
    out = {name: [] for name in ("time", *record)}
    replay = None
    with FmuInstance(fmu) as plant:
        plant.initialize(parameters=parameters or {})
        n = int(round(stop / step))
        saved = None
        for k in range(n):
            t = k * step
            for at, values in schedule:
                if abs(at - t) < 1e-9:
                    for name, value in values.items():
                        plant.set(name, value)
            if state_at is not None and abs(t - state_at) < 1e-9:
                saved = plant.get_state()
            plant.do_step(t, step)
            out["time"].append(t + step)
            for name in record:
                out[name].append(plant.get(name))
        if saved is not None:
            plant.set_state(saved)
            plant.free_state(saved)
            replay = []
            for k in range(int(round(state_at / step)), n):
                t = k * step
                for at, values in schedule:
                    if abs(at - t) < 1e-9:
                        for name, value in values.items():
                            plant.set(name, value)
                plant.do_step(t, step)
                replay.append([plant.get(name) for name in record])
    arrays = {k: np.array(v, dtype=float) for k, v in out.items()}
    return arrays if replay is None else (arrays, np.array(replay, dtype=float))


# every new input, one after another, with an initial out-of-trim condition
EVERYTHING = [
    (0.0, {"trim_pump_order": 1.0, "ballast_pump_order": 0.6, "stern_plane_order": 3 * DEG,
           "bow_plane_order": -2 * DEG, "rudder_order": 10 * DEG}),
    (20.0, {"stern_plane_jammed": True, "stern_plane_order": -10 * DEG, "trim_pump_order": -0.8,
            "ballast_pump_order": -1.0}),
    (40.0, {"flooding_rate": 800.0, "bow_plane_jammed": True, "rudder_jammed": True}),
    (60.0, {"main_ballast_blow": True, "stern_plane_jammed": False, "flooding_rate": 0.0}),
    (75.0, {"main_ballast_blow": False, "bow_plane_jammed": False, "rudder_jammed": False,
            "trim_pump_order": 0.3}),
]
EVERYTHING_PARAMETERS = {"initial_excess_weight": 2.0e5, "initial_excess_moment": -3.0e6}


def test_both_builds_are_bit_identical_over_every_new_input(plant_fmu, native_plant_fmu):
    runs = [run(f, 100.0, parameters=EVERYTHING_PARAMETERS, schedule=EVERYTHING, state_at=50.0)
            for f in (plant_fmu, native_plant_fmu)]
    (python, python_replay), (native, native_replay) = runs
    for name in OUTPUTS:
        assert np.array_equal(python[name], native[name]), name
    assert np.array_equal(python_replay, native_replay)
    # the FMU state carries the stores: a replay from t = 50 s gives the same bits as the run
    recorded = np.column_stack([python[name] for name in OUTPUTS])[100:]
    assert np.array_equal(python_replay, recorded)
    # and every mechanism did move something
    assert python["flooded_water"][-1] == pytest.approx(20.0 * 800.0)
    assert python["main_ballast_water"][-1] < TANKS[4].trimmed
    assert python["blow_air_remaining"][-1] < python["blow_air_remaining"][0]


def test_defaults_leave_the_tanks_trimmed_and_weigh_nothing(fmu):
    r = run(fmu, 10.0, record=(*STORE_NAMES, "excess_weight", "excess_moment"))
    for name, tank in zip(STORE_NAMES, TANKS):
        assert np.all(r[name] == tank.trimmed), name
    # the banks charged: p V / (R T) of dry air
    assert r["blow_air_remaining"][0] == pytest.approx(BOAT.ballast.air_bank_pressure * BOAT.ballast.air_bank_volume
                                                       / (287.05 * BOAT.ballast.air_temperature), rel=1e-12)
    assert np.all(r["excess_weight"] == 0.0) and np.all(r["excess_moment"] == 0.0)


def test_a_heavy_bow_heavy_boat_at_rest_sinks_bow_down_as_computed_by_hand(fmu):
    """At rest only the excess weight acts at first: depth = a t^2 / 2 with a from A^-1 (numpy's solve,
    not the plant's Gauss-Jordan) times the weight at the CB and the couple."""
    w0, m0 = 1.0e5 * LBF, 3.0e6 * FT_LBF   # 100,000 lb, 3,000,000 ft lb
    r = run(fmu, 1.0, step=0.1, parameters={"initial_speed": 0.0, "initial_excess_weight": w0,
                                            "initial_excess_moment": m0},
            schedule=[(0.0, {"command_speed": 0.0})], record=("depth", "pitch", "excess_weight", "excess_moment"))
    zb = BOAT.r_b[2]
    force = np.array([0.0, 0.0, w0, 0.0, -m0, 0.0])     # level: Z = W0; M = -(W0 x_B + M0) - 0 * z_B W0
    assert BOAT.r_b[0] == 0.0 and zb != 0.0
    acc = np.linalg.solve(BOAT.mass_matrix(), force)
    assert r["depth"][-1] - 100 * FT == pytest.approx(0.5 * acc[2] * 1.0 ** 2, rel=2e-3)
    assert r["pitch"][-1] == pytest.approx(0.5 * acc[4] * 1.0 ** 2, rel=2e-3)
    assert r["depth"][-1] > 100 * FT and r["pitch"][-1] < 0.0           # heavy sinks, bow heavy pitches down
    assert r["excess_weight"][-1] == pytest.approx(w0, rel=1e-12)
    assert r["excess_moment"][-1] == pytest.approx(m0, rel=1e-12)


def test_moving_water_forward_gives_m_g_d_and_the_tanks_keep_their_rates_and_limits(fmu):
    rated_trim, rated_aux = BOAT.ballast.trim_pump_rate, BOAT.ballast.auxiliary_pump_rate
    fwd, aft, aux = TANKS[0], TANKS[1], TANKS[2]
    r = run(fmu, 2000.0, step=10.0, schedule=[(0.0, {"trim_pump_order": 1.0, "ballast_pump_order": -1.0})],
            record=("forward_trim_tank", "after_trim_tank", "auxiliary_tank", "excess_weight", "excess_moment",
                    "pitch"))
    # 100 s: 2000 kg moved forward by d = x_fwd - x_aft, 5000 kg pumped out of the auxiliary tank (at x = 0)
    moved = 100.0 * rated_trim
    assert r["forward_trim_tank"][9] == pytest.approx(fwd.trimmed + moved, rel=1e-12)
    assert r["after_trim_tank"][9] == pytest.approx(aft.trimmed - moved, rel=1e-12)
    assert r["auxiliary_tank"][9] == pytest.approx(aux.trimmed - 100.0 * rated_aux, rel=1e-12)
    d = fwd.x - aft.x
    assert d == pytest.approx(240 * FT)
    pumped_out = 100.0 * rated_aux * BOAT.g * (aux.x - BOAT.r_b[0])
    assert r["excess_moment"][9] == pytest.approx(moved * BOAT.g * d + pumped_out, rel=1e-9)
    assert r["excess_weight"][9] == pytest.approx(-100.0 * rated_aux * BOAT.g, rel=1e-9)
    assert r["pitch"][-1] < -0.5 * DEG                                    # bow heavy: bow down
    # the limits: the forward tank fills (1750 s), the after one is not emptied below 0, the auxiliary empties
    assert r["forward_trim_tank"].max() <= fwd.capacity * (1 + 1e-12)
    assert r["forward_trim_tank"][-1] == pytest.approx(fwd.capacity, rel=1e-12)
    assert r["after_trim_tank"].min() >= -1e-9 and r["after_trim_tank"][-1] == pytest.approx(0.0, abs=1e-6)
    assert r["auxiliary_tank"].min() >= -1e-9 and r["auxiliary_tank"][-1] == pytest.approx(0.0, abs=1e-6)
    assert r["excess_moment"][-1] == pytest.approx(fwd.capacity / 2 * BOAT.g * d, rel=1e-9)


def test_an_out_of_trim_boat_is_held_level_by_the_plane_angles_computed_from_the_coefficients(fmu):
    """Level flight at u = u_c, w = q = theta = 0: the planes must carry the excess weight and moment,
        rho/2 L^2 u^2 (Z'ds ds + Z'db db) = -W0,   rho/2 L^3 u^2 (M'ds ds + M'db db) = +M0
    (the CB is above the CG, x_B = 0, so W0 there has no moment when level). With those angles (dead zone
    0, so the planes reach them) the boat stays level; with the planes at zero it does not."""
    w0, m0 = 1.0e5 * LBF, 3.0e6 * FT_LBF
    assert BOAT.prime("Zstar") == 0.0 and BOAT.prime("Mstar") == 0.0   # no force at zero planes and incidence
    q2 = 0.5 * BOAT.rho * BOAT.length ** 2 * U0 ** 2
    a = np.array([[q2 * BOAT.prime("Zds"), q2 * BOAT.prime("Zdb")],
                  [q2 * BOAT.length * BOAT.prime("Mds"), q2 * BOAT.length * BOAT.prime("Mdb")]])
    ds, db = np.linalg.solve(a, [-w0, m0])
    params = {"initial_excess_weight": w0, "initial_excess_moment": m0, "dead_zone": 0.0}
    record = ("depth", "pitch", "heave_velocity", "stern_plane", "bow_plane")
    held = run(fmu, 120.0, step=1.0, parameters=params,
               schedule=[(0.0, {"stern_plane_order": float(ds), "bow_plane_order": float(db)})], record=record)
    free = run(fmu, 120.0, step=1.0, parameters=params, record=record)
    assert held["stern_plane"][-1] == pytest.approx(ds, rel=1e-12)
    assert held["bow_plane"][-1] == pytest.approx(db, rel=1e-12)
    # the planes reach their angles within 0.3 s; what is left is the transient of those 0.3 s
    assert abs(held["pitch"][-1]) < 0.02 * DEG and abs(held["heave_velocity"][-1]) < 1e-3
    assert abs(free["pitch"][-1]) > 20 * abs(held["pitch"][-1])
    # (left alone this boat first sinks, then the Munk moment of its heave velocity pitches it bow up and it
    # climbs: M'w > 0, the SDV's derivatives)
    assert abs(free["depth"][-1] - free["depth"][0]) > 100 * (abs(held["depth"][-1] - held["depth"][60]) + 1e-3)


def test_the_blow_empties_the_main_ballast_tanks_and_the_boat_rises(fmu):
    data = BOAT.ballast
    r = run(fmu, 120.0, schedule=[(0.0, {"main_ballast_blow": True, "command_speed": 0.0})],
            parameters={"initial_speed": 0.0, "initial_depth": 160 * FT},
            record=("main_ballast_water", "blow_air_remaining", "depth", "excess_weight"))
    water, air = r["main_ballast_water"], r["blow_air_remaining"]
    # the first 0.5 s: the ideal-gas law (air that fills the expelled volume at the sea's pressure) and the
    # orifice law rated at the surface with full banks, by hand from the vehicle file (at the start: the banks
    # lose 0.8 % of their air in that 0.5 s, the rate 0.16 %)
    sea = 101325.0 + BOAT.rho * BOAT.g * 160 * FT
    air0 = data.air_bank_pressure * data.air_bank_volume / (287.05 * data.air_temperature)
    rate = data.blow_rate * math.sqrt((data.air_bank_pressure - sea) / (data.air_bank_pressure - 101325.0))
    assert (TANKS[4].trimmed - water[0]) / 0.5 == pytest.approx(rate, rel=3e-3)
    assert (air0 - air[0]) / (TANKS[4].trimmed - water[0]) == pytest.approx(
        sea / (BOAT.rho * 287.05 * data.air_temperature), rel=1e-3)
    assert water[-1] == 0.0 and air[-1] > 0.0                       # emptied, air to spare at 160 ft
    assert np.all(np.diff(water) <= 0.0) and np.all(np.diff(air) <= 0.0)
    assert r["excess_weight"][-1] == pytest.approx(-TANKS[4].trimmed * BOAT.g, rel=1e-12)
    assert r["depth"][-1] < 160 * FT - 20.0                          # it rises


def test_below_the_banks_pressure_depth_the_blow_does_nothing(fmu):
    deep = (BOAT.ballast.air_bank_pressure - 101325.0) / (BOAT.rho * BOAT.g) + 50.0   # m: the sea above the banks
    r = run(fmu, 5.0, schedule=[(0.0, {"main_ballast_blow": True})], parameters={"initial_depth": deep},
            record=("main_ballast_water", "blow_air_remaining"))
    assert np.all(r["main_ballast_water"] == TANKS[4].trimmed) and np.all(np.diff(r["blow_air_remaining"]) == 0.0)


def test_flooding_adds_weight_at_its_rate_until_the_compartment_is_full(fmu):
    rate = 1.0e5
    r = run(fmu, 30.0, schedule=[(0.0, {"flooding_rate": rate, "command_speed": 0.0})],
            parameters={"initial_speed": 0.0}, record=("flooded_water", "excess_weight", "excess_moment", "depth",
                                                       "pitch"))
    full = TANKS[3].capacity
    assert r["flooded_water"][:39] == pytest.approx(rate * r["time"][:39], rel=1e-12)
    assert np.all(r["flooded_water"][40:] == pytest.approx(full, rel=1e-12))
    assert r["excess_weight"][-1] == pytest.approx(full * BOAT.g, rel=1e-12)
    assert r["excess_moment"][-1] == pytest.approx(full * BOAT.g * TANKS[3].x, rel=1e-12)   # aft: stern heavy
    assert r["depth"][-1] > r["depth"][0] + 1.0 and r["pitch"][-1] > 1 * DEG   # at rest: sinks, stern first


def test_a_jammed_plane_stays_where_it_is_and_moves_again_when_freed(fmu):
    schedule = [(0.0, {"stern_plane_order": 20 * DEG, "bow_plane_order": -20 * DEG, "rudder_order": 20 * DEG}),
                (1.0, {"stern_plane_jammed": True, "bow_plane_jammed": True, "rudder_jammed": True,
                       "stern_plane_order": -30 * DEG}),
                (5.0, {"stern_plane_jammed": False, "bow_plane_jammed": False, "rudder_jammed": False})]
    r = run(fmu, 10.0, schedule=schedule, record=("stern_plane", "bow_plane", "rudder"))
    # 1 s at 10 deg/s (planes) and 5 deg/s (rudder), then held for 4 s whatever the order
    for name, angle in (("stern_plane", 10 * DEG), ("bow_plane", -10 * DEG), ("rudder", 5 * DEG)):
        assert r[name][1] == pytest.approx(angle, rel=1e-12), name
        assert np.all(r[name][1:9] == r[name][1]), name
    assert r["stern_plane"][-1] < r["stern_plane"][1] and r["rudder"][-1] > r["rudder"][1]


@pytest.mark.parametrize("name, value", [("initial_excess_weight", 1e12), ("initial_excess_moment", -1e13),
                                         ("initial_excess_weight", math.nan)])
def test_a_bad_out_of_trim_parameter_is_refused_with_its_name(fmu, name, value):
    with FmuInstance(fmu) as plant:
        with pytest.raises(FmuCallError):
            plant.initialize(parameters={name: value})
            plant.do_step(0.0, 0.5)   # where a pythonfmu FMU says so
        assert any(f"parameter '{name}'" in m for m in plant.errors()), plant.errors()


@pytest.mark.parametrize("name, value", [("trim_pump_order", 1.5), ("ballast_pump_order", -2.0),
                                         ("flooding_rate", -1.0)])
def test_a_bad_ballast_input_is_refused_with_its_name(fmu, name, value):
    with FmuInstance(fmu) as plant:
        plant.initialize()
        with pytest.raises(FmuCallError):
            plant.set(name, value)
            plant.do_step(0.0, 0.5)
        assert any(f"input '{name}'" in m for m in plant.errors()), plant.errors()


# --- the scenario keys [initial] excess_weight_lb and excess_moment_ftlb (orchestrator/scenario/) ---------

SCENARIO = """[scenario]
name = "out-of-trim"
duration_s = 5.0
sample_period_s = 0.5
[initial]
{initial}
"""


def test_the_out_of_trim_keys_reach_the_plant_in_si(fmu_dir):
    from orchestrator.master import run as run_pair
    from orchestrator.scenario import parse_toml

    scenario = parse_toml(SCENARIO.format(initial="excess_weight_lb = 100000\nexcess_moment_ftlb = -3e6"),
                          "out-of-trim.toml")
    assert scenario.initial_excess_weight == 1e5 * LBF and scenario.initial_excess_moment == -3e6 * FT_LBF
    r = run_pair(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    assert r["plant.excess_weight"][0] == pytest.approx(1e5 * LBF, rel=1e-12)       # 444,822 N
    assert r["plant.excess_moment"][0] == pytest.approx(-3e6 * FT_LBF, rel=1e-12)   # stern heavy
    # absent keys: the trimmed boat (no option set, so a plant without these parameters still runs)
    trimmed = parse_toml(SCENARIO.format(initial=""), "trimmed.toml")
    assert "initial_excess_weight" not in trimmed.options() and "initial_excess_moment" not in trimmed.options()


@pytest.mark.parametrize("line, words", [
    ('excess_weight_lb = "heavy"', "[initial]: excess_weight_lb: must be a finite number, got 'heavy'"),
    ("excess_moment_ftlb = true", "[initial]: excess_moment_ftlb: must be a finite number, got True"),
    ("excess_weight_lb = 1e9", "[initial]: excess_weight_lb = 1000000000.0: outside +-2.24809e+08 (the "
                               "plant's bound, +-1e+09 N)"),
    ("excess_moment_ftlb = -1e12", "[initial]: excess_moment_ftlb = -1000000000000.0: outside +-7.37562e+10"),
    ("excess_weight_lbs = 1.0", "[initial] excess_weight_lbs: unknown key"),
])
def test_a_bad_out_of_trim_key_is_refused_naming_it(tmp_path, line, words):
    import subprocess
    import sys

    path = tmp_path / "bad.toml"
    path.write_text(SCENARIO.format(initial=line))
    done = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(path), "--no-plots", "--out",
                           str(tmp_path / "out")], capture_output=True, text=True)
    assert done.returncode == 2 and done.stdout == "" and "Traceback" not in done.stderr, done.stderr
    assert words in done.stderr and str(path) in done.stderr, done.stderr


# --- the vehicle file's [ballast] section (plant_fmu/vehicle.py) --------------------------------------------

@pytest.mark.parametrize("old, new, words", [
    ('blow_rate = { value = 50000.0, unit = "kg/s"', 'blow_rate = { value = 50000.0, unit = "m/s"',
     "[ballast] blow_rate: unit 'm/s' is not a unit of kg/s"),
    ("air_bank_volume = { value = 60.0,", "air_bank_volume = { value = -60.0,",
     "[ballast] air_bank_volume: must be positive"),
    ('trimmed = { value = 35.0, unit = "t" } }', 'trimmed = { value = 75.0, unit = "t" } }',
     "[ballast.forward_trim] trimmed: must lie in 0 .. capacity (70000.0 kg), got 75000.0 kg"),
    ('flooding = { x =', 'flodding = { x =', "[ballast] flodding: unknown key"),
    ('capacity = { value = 2000.0, unit = "t" }', 'volume = { value = 2000.0, unit = "t" }',
     "[ballast.flooding] volume: unknown key"),
])
def test_a_bad_ballast_section_is_refused_naming_the_file_and_key(tmp_path, old, new, words):
    from plant_fmu.vehicle import VEHICLE_DIR, VehicleError

    text = (VEHICLE_DIR / "hypothetical-sub.toml").read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(VehicleError) as info:
        load_vehicle(bad)
    assert words in str(info.value) and str(bad) in str(info.value), info.value
