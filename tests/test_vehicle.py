"""Vehicle files: the bundled ones load and make sense; bad files are refused with file, key and problem."""

import math

import numpy as np
import pytest

from plant_fmu.vehicle import VehicleError, bundled_vehicles, load_vehicle

from fmu_common.units import FT


def test_bundled_vehicles_are_listed():
    assert bundled_vehicles() == ["healey-lienard-sdv", "hypothetical-sub"]


@pytest.mark.parametrize("name", ["healey-lienard-sdv", "hypothetical-sub"])
def test_bundled_vehicle_is_neutral_trimmed_and_stable_in_roll_and_pitch(name):
    v = load_vehicle(name)
    assert v.weight == pytest.approx(v.buoyancy, rel=1e-12)
    assert v.r_b[2] < 0  # CB above CG: positive metacentric restoring moment
    assert v.a1 + v.a2 + v.a3 + v.prime("Xuu") == pytest.approx(0.0, abs=1e-15)
    # the SDV's nondimensional mass and pitch inertia about the CG (HL93 as tabulated from MSS's npsauv.m)
    assert v.m_prime == pytest.approx(0.07134, rel=1e-3)
    assert v.iy_prime == pytest.approx(0.00633, rel=2e-3)
    assert np.all(np.linalg.eigvalsh(v.mass_matrix()) > 0)


def test_hypothetical_sub_is_the_sdv_enlarged_to_300_ft():
    sdv, sub = load_vehicle("healey-lienard-sdv"), load_vehicle("hypothetical-sub")
    s = sub.length / sdv.length
    assert sub.length == pytest.approx(300 * FT)
    assert sub.mass == pytest.approx(sdv.mass * s ** 3, rel=1e-5)
    assert sub.inertia[1, 1] == pytest.approx(sdv.inertia[1, 1] * s ** 5, rel=1e-5)
    assert sub.r_b[2] == pytest.approx(sdv.r_b[2] * s, rel=1e-5)
    assert sub.coef == sdv.coef
    assert math.degrees(sub.plane_limit) == pytest.approx(36.0)
    assert math.degrees(sub.dead_zone) == pytest.approx(0.5)


def test_plane_signs_follow_the_conventions():
    v = load_vehicle()
    assert v.prime("Mds") < 0 < v.prime("Mdb")  # stern plane: bow down; bow plane: bow up
    assert v.prime("Zds") < 0 and v.prime("Zdb") < 0


def test_missing_vehicle_names_the_bundled_ones(tmp_path):
    with pytest.raises(VehicleError, match="no-such-boat.*bundled vehicles: healey-lienard-sdv, hypothetical-sub"):
        load_vehicle("no-such-boat")


def _write(tmp_path, text_edit):
    src = load_vehicle().path.read_text()
    path = tmp_path / "boat.toml"
    path.write_text(text_edit(src))
    return path


def test_malformed_toml_is_refused_with_the_file(tmp_path):
    path = _write(tmp_path, lambda s: s + "\nthis is not toml = = \n")
    with pytest.raises(VehicleError, match=r"boat\.toml: not valid TOML"):
        load_vehicle(path)


def test_misspelt_coefficient_is_refused_with_a_suggestion(tmp_path):
    path = _write(tmp_path, lambda s: s.replace("\nZw = {", "\nZww = {", 1))
    with pytest.raises(VehicleError, match=r"\[hydrodynamics\] Zww: unknown coefficient \(did you mean"):
        load_vehicle(path)


def test_missing_required_key_is_named(tmp_path):
    path = _write(tmp_path, lambda s: "\n".join(l for l in s.splitlines() if not l.startswith("Iy =")))
    with pytest.raises(VehicleError, match=r"boat\.toml: \[body\] Iy: missing"):
        load_vehicle(path)


def test_wrong_unit_is_named(tmp_path):
    path = _write(tmp_path, lambda s: s.replace('length = { value = 300.0, unit = "ft"',
                                                'length = { value = 300.0, unit = "kg"'))
    with pytest.raises(VehicleError, match=r"\[body\] length: unit 'kg' is not a unit of m"):
        load_vehicle(path)


def test_untuned_propulsion_is_refused(tmp_path):
    path = _write(tmp_path, lambda s: s.replace("a3 = { value = 0.00385", "a3 = { value = 0.004"))
    with pytest.raises(VehicleError, match=r"\[propulsion\].*must be 0 so that n' = 1 holds u = u_c"):
        load_vehicle(path)


def test_the_sail_height_is_optional_and_positive(tmp_path):
    """[body] sail_height: the sail's top above the CG, for the report's broaching (the plant ignores it)."""
    assert load_vehicle().sail_height == pytest.approx(38.45 * FT)
    without = _write(tmp_path, lambda s: "\n".join(l for l in s.splitlines() if not l.startswith("sail_height")))
    assert load_vehicle(without).sail_height is None
    negative = _write(tmp_path, lambda s: s.replace("sail_height = { value = 38.45", "sail_height = { value = -1.0"))
    with pytest.raises(VehicleError, match=r"boat\.toml: \[body\] sail_height: must be positive"):
        load_vehicle(negative)


def test_the_depth_limits_are_read_in_metres_and_checked(tmp_path):
    """[limits] test_depth, collapse_depth (ft in the file): the trainer's alarms; optional as a section."""
    assert load_vehicle().test_depth == pytest.approx(1300 * FT)
    assert load_vehicle().collapse_depth == pytest.approx(1950 * FT)
    assert load_vehicle("healey-lienard-sdv").collapse_depth == pytest.approx(195 * FT)
    without = _write(tmp_path, lambda s: s.replace("[limits]", "[limits_gone]").replace("\ntest_depth", "\n#")
                     .replace("\ncollapse_depth", "\n#"))
    assert load_vehicle(without).test_depth is None and load_vehicle(without).collapse_depth is None
    missing = _write(tmp_path, lambda s: "\n".join(l for l in s.splitlines() if not l.startswith("collapse_depth")))
    with pytest.raises(VehicleError, match=r"boat\.toml: \[limits\] collapse_depth: missing"):
        load_vehicle(missing)
    swapped = _write(tmp_path, lambda s: s.replace("collapse_depth = { value = 1950.0", "collapse_depth = { value = 900.0"))
    with pytest.raises(VehicleError, match=r"boat\.toml: \[limits\]: needs 0 < test_depth < collapse_depth"):
        load_vehicle(swapped)
    metres = _write(tmp_path, lambda s: s.replace('test_depth = { value = 1300.0, unit = "ft"',
                                                  'test_depth = { value = 300.0, unit = "m"'))
    assert load_vehicle(metres).test_depth == 300.0
