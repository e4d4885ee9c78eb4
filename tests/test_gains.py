"""Program GAIN: linear model vs the plant, Riccati integration vs ARE vs python-control, the table, the CLI."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controller_fmu.design import gains
from controller_fmu.design import riccati
from controller_fmu.design.linear_model import lateral_model, linear_model
from controller_fmu.design.riccati import riccati_history, settle_time, steady_gains, steady_riccati
from controller_fmu.design.tabulate import gain_table
from controller_fmu.gain_table import (FORMAT, THESIS_SCHEDULE, GainsError, GainTable, Variant, gain_set,
                                       weight_indices)
from fmu_common.errors import InputError, ProjectError
from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.vehicle import load_vehicle

from fmu_common.units import FT
VEHICLES = ("hypothetical-sub", "healey-lienard-sdv")


@pytest.fixture(scope="module")
def sub():
    return load_vehicle("hypothetical-sub")


@pytest.fixture(scope="module")
def tables(sub):
    return {v: gain_table(sub, v) for v in Variant}


def plant_linearisation(vehicle, u_ftps):
    """Central differences of the plant's derivatives at straight level flight, u = u_c = u_a, in thesis units.

    Returns (G, B) over x = [depth, w, pitch, q] and u = [stern plane, bow plane]."""
    model = PlantModel.from_vehicle(vehicle)
    u = u_ftps * FT
    x0 = np.zeros(12)
    x0[0] = u
    x0[8] = 100.0   # m: deep (at depth 0 the hull would be half out of the water: the free surface)
    inp0 = np.array([0.0, 0.0, 0.0, u])
    idx = [8, 2, 10, 4]  # depth, w, pitch, q in the plant's state
    g = np.zeros((4, 4))
    b = np.zeros((4, 2))

    def f(x, inp):
        return np.array(derivatives(0.0, x, inp, model))[idx]

    for j, k in enumerate(idx):
        h = 1e-6 * max(1.0, u)
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        g[:, j] = (f(xp, inp0) - f(xm, inp0)) / (2 * h)
    for j in range(2):
        h = 1e-6
        ip, im = inp0.copy(), inp0.copy()
        ip[j] += h
        im[j] -= h
        b[:, j] = (f(x0, ip) - f(x0, im)) / (2 * h)
    t = np.diag([1 / FT, 1 / FT, 1.0, 1.0])  # m -> ft on depth and w
    return t @ g @ np.linalg.inv(t), t @ b


# ------------------------------------------------------------------------------------------ linear model

@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("u", [1.689, 5.07, 25.35, 30.402])
def test_full_variant_matches_plant_linearisation(name, u):
    vehicle = load_vehicle(name)
    g, b = linear_model(vehicle, u, Variant.FULL)
    gn, bn = plant_linearisation(vehicle, u)
    # 1e-4: the 2-DOF model leaves out the products of inertia (second-order effect, ~1e-5 here)
    np.testing.assert_allclose(g, gn, rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(b, bn, rtol=1e-4, atol=1e-12)
    assert g[0, 2] == pytest.approx(-u)
    assert g[3, 2] < 0  # BG restores: bow-up pitch gives a bow-down acceleration


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("u", [3.378, 25.35])
def test_thesis_variant_drops_only_the_documented_terms(name, u):
    vehicle = load_vehicle(name)
    g, b = linear_model(vehicle, u, Variant.THESIS)
    gn, bn = plant_linearisation(vehicle, u)
    assert np.all(g[:, 2] == 0.0)  # no -u_a theta in zdot, no BG moment
    assert abs(gn[0, 2]) > 1.0 and abs(gn[3, 2]) > 0  # the plant does have them
    keep = [0, 1, 3]
    np.testing.assert_allclose(g[:, keep], gn[:, keep], rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(b, bn, rtol=1e-4, atol=1e-12)


def test_speed_scaling_of_the_thesis_model(sub):
    """Rates scale with u_a and plane effectiveness with u_a^2 (eq. 1), the kinematic rows not at all."""
    g1, b1 = linear_model(sub, 5.0, Variant.THESIS)
    g2, b2 = linear_model(sub, 20.0, Variant.THESIS)
    rows = [1, 3]
    np.testing.assert_allclose(g2[rows], 4.0 * g1[rows], rtol=1e-12)
    np.testing.assert_allclose(b2, 16.0 * b1, rtol=1e-12)
    assert g1[0, 1] == g2[0, 1] == 1.0 and g1[2, 3] == g2[2, 3] == 1.0


def test_plane_signs_follow_the_vehicle_file(sub):
    _, b = linear_model(sub, 25.35)
    assert b[3, 0] < 0 < b[3, 1]  # stern plane bow-down, bow plane bow-up (vehicle file header)


# ------------------------------------------------------------------------------------------------ Riccati

def _ivp_riccati(g, b, q, s, t_final, t_eval):
    """Independent reference: scipy solve_ivp on the 10 independent entries of K (upper triangle)."""
    iu = np.triu_indices(4)
    r = b @ np.linalg.solve(s, b.T)

    def rhs(_t, y):
        k = np.zeros((4, 4))
        k[iu] = y
        k = k + np.triu(k, 1).T
        dk = k @ g + g.T @ k - k @ r @ k + q  # eq. (12) times -1, tau = t_f - t
        return dk[iu]

    sol = solve_ivp(rhs, (0.0, t_final), np.zeros(10), method="LSODA", rtol=1e-11, atol=1e-12,
                    t_eval=t_eval)
    assert sol.success
    ks = np.zeros((len(t_eval), 4, 4))
    for n, y in enumerate(sol.y.T):
        ks[n][iu] = y
        ks[n] = ks[n] + np.triu(ks[n], 1).T
    return ks


@pytest.mark.parametrize("variant", list(Variant))
@pytest.mark.parametrize("u", [5.07, 25.35])
def test_integration_are_and_control_lqr_agree(sub, variant, u):
    w1, w2, c1, c2 = 1.0, 3000.0, 10.0, 10.0
    g, b = linear_model(sub, u, variant)
    q, s = np.diag([w1, 0, w2, 0]), np.diag([c1, c2])

    hist = riccati_history(g, b, w1, w2, c1, c2)
    ref = _ivp_riccati(g, b, q, s, 200.0, hist.tau[::25])
    f_ref = -(ref @ b)
    scale = np.abs(f_ref[-1]).max()
    assert np.abs(hist.f[::25] - f_ref).max() < 1e-6 * scale  # RK4 follows the whole transient

    k_are = steady_riccati(g, b, w1, w2, c1, c2)
    f_are = steady_gains(g, b, w1, w2, c1, c2)
    np.testing.assert_allclose(hist.f[-1], f_are, rtol=1e-6)       # end of the 200 s run = steady state
    np.testing.assert_allclose(hist.k[-1], k_are, rtol=1e-6, atol=1e-9 * np.abs(k_are).max())

    # python-control: u = -K_lqr x with K_lqr = S^-1 B^T P, so our S^-1 F^T = -K_lqr
    k_lqr, p_lqr, _ = control.lqr(g, b, q, s)
    np.testing.assert_allclose(p_lqr, k_are, rtol=1e-8, atol=1e-10 * np.abs(k_are).max())
    np.testing.assert_allclose(np.linalg.solve(s, f_are.T), -k_lqr, rtol=1e-8, atol=1e-12)


def test_control_law_sign_drives_the_errors_to_zero(sub):
    """delta = S^-1 F^T y, applied to the linear model, removes a 10 ft depth error and a pitch error."""
    g, b = linear_model(sub, 25.35, Variant.FULL)
    f = steady_gains(g, b, 1.0, 3000.0, 10.0, 10.0)
    a = g + b @ np.diag([0.1, 0.1]) @ f.T
    y0 = np.array([10.0, 0.0, 0.02, 0.0])
    from scipy.linalg import expm
    y = expm(a * 120.0) @ y0
    assert np.abs(y).max() < 0.01 * np.abs(y0).max()
    flipped = g - b @ np.diag([0.1, 0.1]) @ f.T  # the opposite sign would be unstable
    assert np.max(np.linalg.eigvals(flipped).real) > 0


def test_riccati_solution_is_symmetric_psd_and_loop_stable_for_every_entry(tables):
    for variant, table in tables.items():
        k = table.k
        assert np.array_equal(k, np.swapaxes(k, -1, -2))
        eig = np.linalg.eigvalsh(k)
        assert np.all(eig >= -1e-9 * np.abs(k).max(axis=(-2, -1))[..., None]), variant
        np.testing.assert_allclose(-(k @ table.b[:, None, None]), table.ff, rtol=1e-12)
        acl = riccati.closed_loop(table.g[:, None, None], table.b[:, None, None], table.ff, table.c1, table.c2)
        assert np.linalg.eigvals(acl).real.max() < 0, variant


def test_batched_table_are_equals_scipy(tables):
    """The table's batched Hamiltonian/Newton ARE against scipy.linalg.solve_continuous_are, entry by entry
    (all weights at 1 and 18 kn, the nominal weights at every speed)."""
    for table in tables.values():
        s = table.schedule
        cases = {(iu, i1, i2) for iu in (0, 17) for i1 in range(5) for i2 in range(5)}
        cases |= {(iu, 2, 2) for iu in range(18)}
        for iu, i1, i2 in sorted(cases):
            k = steady_riccati(table.g[iu], table.b[iu], s.w1[i1], s.w2[i2])  # scipy
            np.testing.assert_allclose(table.k[iu, i1, i2], k, rtol=1e-9, atol=1e-12 * np.abs(k).max())


def test_batched_are_falls_back_to_scipy(sub, monkeypatch):
    small = dataclasses.replace(THESIS_SCHEDULE, speeds_ftps=(5.067, 25.335), w1=(1.0,), w2=(3000.0,))
    ref = gain_table(sub, schedule=small, integrate=False)
    calls = []
    real = riccati._solve_are
    monkeypatch.setattr(riccati, "_are_residual", lambda *a: np.full(2, np.inf))  # every entry "fails"
    monkeypatch.setattr(riccati, "_solve_are", lambda *a: calls.append(a[-1]) or real(*a))
    again = gain_table(sub, schedule=small, integrate=False)
    assert len(calls) == 2 and "u_a = 25.335 ft/s, w1 = 1.0, w2 = 3000.0" in calls[1]
    np.testing.assert_allclose(again.ff, ref.ff, rtol=1e-10)


def test_history_is_symmetric_and_starts_at_zero(sub):
    g, b = linear_model(sub, 10.134)
    hist = riccati_history(g, b, 0.8, 2400.0)
    assert np.all(hist.k[0] == 0) and np.all(hist.f[0] == 0)
    assert np.array_equal(hist.k, np.swapaxes(hist.k, 1, 2))
    assert hist.tau[0] == 0 and hist.tau[-1] == pytest.approx(200.0)


# --------------------------------------------------------------------------------------------- the table

def test_schedule_values():
    s = THESIS_SCHEDULE
    assert len(s.speeds_ftps) == 18
    assert s.speeds_ftps[0] == pytest.approx(1.689) and s.speeds_ftps[-1] == pytest.approx(30.402)
    np.testing.assert_allclose(np.diff(s.speeds_ftps), 1.689, rtol=1e-9)
    assert s.w1 == (0.8, 0.9, 1.0, 1.1, 1.2)
    assert s.w2 == (2400.0, 2700.0, 3000.0, 3300.0, 3600.0)
    assert weight_indices(1.0, 3000.0) == (3, 3)
    assert weight_indices(0.8, 3600.0) == (1, 5)


def test_table_shape_and_metadata(tables):
    table = tables[Variant.THESIS]
    assert table.ff.shape == (18, 5, 5, 4, 2)
    assert np.all(np.isfinite(table.ff))
    d = table.to_dict()
    assert d["format"] == FORMAT
    assert d["vehicle"] == {"name": "hypothetical-sub", "file": "hypothetical-sub.toml",
                            "sha256": table.vehicle_sha256}
    assert len(table.vehicle_sha256) == 64
    assert d["variant"] == "thesis"
    assert d["c1_nominal"] == d["c2_nominal"] == 10.0
    assert "no longer the optimum" in d["c_caveat"]
    assert d["f_row_units"] == ["rad/ft", "rad/(ft/s)", "rad/rad", "rad/(rad/s)"]
    assert d["index_order"] == ["IU", "IW1", "IW2", "I", "J"]
    assert d["speeds_kn"] == [float(k) for k in range(1, 19)]
    assert np.array(d["riccati_integration"]["settle_times_s"], dtype=float).shape == (18, 5, 5)
    # gain_set uses the thesis's 1-based indices
    f = gain_set(table, 15, 3, 3)
    g, b = linear_model(load_vehicle("hypothetical-sub"), 15 * 1.689, Variant.THESIS)
    np.testing.assert_allclose(f, steady_gains(g, b, 1.0, 3000.0), rtol=1e-12)


def test_json_round_trip(tables, tmp_path):
    for table in tables.values():
        path = table.write_json(tmp_path / "sub" / "gains.json")
        back = GainTable.from_json(path)
        assert np.array_equal(back.ff, table.ff)
        assert np.array_equal(back.g, table.g) and np.array_equal(back.b, table.b)
        assert np.array_equal(back.settle_times, table.settle_times, equal_nan=True)
        assert back.variant is table.variant and back.schedule == table.schedule
        assert back.to_json() == table.to_json()
        assert [p.name for p in path.parent.iterdir()] == ["gains.json"]  # no temporary left behind


def test_reading_a_table_needs_neither_scipy_nor_the_plant(tmp_path, tables):
    """gain_table.py is all a reader needs: a fresh interpreter reads a table without importing either."""
    path = tables[Variant.FULL].write_json(tmp_path / "gains.json")
    code = ("import sys; from controller_fmu.gain_table import GainTable; "
            f"t = GainTable.from_json({str(path)!r}); t.measured_gains(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('scipy', 'plant_fmu', 'matplotlib')))")
    root = Path(__file__).resolve().parent.parent
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=root)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_float_lqr_fmu_carries_no_plant_package(float_lqr_fmu):
    import zipfile
    names = zipfile.ZipFile(float_lqr_fmu).namelist()
    assert "resources/controller_fmu/gain_table.py" in names and "resources/gains.json" in names
    assert not [n for n in names if "plant_fmu" in n]


def test_unwritable_table_path_is_a_project_error_naming_it(tables, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ProjectError, match="cannot write the gain table") as info:
        tables[Variant.THESIS].write_json(blocker / "gains.json")
    assert not isinstance(info.value, InputError) and str(blocker) in str(info.value)


def test_settle_times(tables):
    """Measured: settle time falls with speed (about 1/u_a in the thesis model); ~58 s at 3 kn."""
    thesis = tables[Variant.THESIS].settle_times[:, 2, 2]
    full = tables[Variant.FULL].settle_times[:, 2, 2]
    assert np.all(np.isfinite(thesis))
    assert np.all(np.diff(thesis) < 0)
    np.testing.assert_allclose(thesis * np.arange(1, 19), thesis[0], rtol=0.01)
    assert 50.0 < thesis[2] < 70.0 and thesis[-1] < 15.0  # the thesis: about 70 s at low speed, less above
    settled = full[np.isfinite(full)]
    assert np.all(np.diff(settled) < 0) and len(settled) >= 17
    assert not np.isfinite(full[0]) or full[0] > 150.0


def test_batched_settle_time_matches_a_single_history(sub, tables):
    table = tables[Variant.FULL]
    g, b = table.g[2], table.b[2]
    hist = riccati_history(g, b, 1.0, 3000.0)
    assert settle_time(hist.tau, hist.f, table.ff[2, 2, 2]) == pytest.approx(table.settle_times[2, 2, 2],
                                                                             abs=1e-9)


def test_end_of_integration_equals_are_where_settled(tables):
    """The table is the ARE; the 200 s run ends within 1e-6 of it from 4 kn on (not at 1-2 kn, measured)."""
    for table in tables.values():
        assert np.all(table.end_rel_diff[3:] < 1e-6)
        assert np.all(table.end_rel_diff[0] > 1e-6)  # at 1 kn the 200 s run is not yet steady


def test_nominal_c_is_recorded_and_other_c_changes_the_table(sub):
    small = dataclasses.replace(THESIS_SCHEDULE, speeds_ftps=(25.335,), w1=(1.0,), w2=(3000.0,))
    t10 = gain_table(sub, Variant.THESIS, schedule=small, integrate=False)
    t8 = gain_table(sub, Variant.THESIS, schedule=small, c1=8.0, c2=12.0, integrate=False)
    assert (t8.c1, t8.c2) == (8.0, 12.0) and t8.settle_times is None
    # a different S is a different optimum, not a scaling of the nominal one
    ratio = t8.ff[0, 0, 0] / t10.ff[0, 0, 0]
    assert np.ptp(ratio[:, 0]) > 1e-3 or np.ptp(ratio[:, 1]) > 1e-3


# ----------------------------------------------------------------------------------------------- errors

def test_unknown_variant():
    with pytest.raises(GainsError, match="'sideways'"):
        Variant.parse("sideways")
    assert issubclass(GainsError, InputError)
    assert Variant.parse(" FULL ") is Variant.FULL


@pytest.mark.parametrize("c1, c2, bad", [(0.0, 10.0, "c1 = 0.0"), (10.0, -1.0, "c2 = -1.0"),
                                         (math.nan, 10.0, "c1 = nan")])
def test_control_weights_must_be_positive(sub, c1, c2, bad):
    g, b = linear_model(sub, 10.0)
    with pytest.raises(GainsError, match=bad):
        steady_gains(g, b, 1.0, 3000.0, c1, c2)
    with pytest.raises(GainsError, match=bad):
        gain_table(sub, c1=c1, c2=c2)


def test_weights_outside_the_schedule(sub):
    with pytest.raises(GainsError, match=r"w1 = 0\.85 is not in the schedule"):
        weight_indices(0.85, 3000.0)
    with pytest.raises(GainsError, match="w2 = 5000"):
        weight_indices(1.0, 5000)
    g, b = linear_model(sub, 10.0)
    with pytest.raises(GainsError, match="w2 = -3000"):
        steady_gains(g, b, 1.0, -3000)
    with pytest.raises(GainsError, match="w1"):
        dataclasses.replace(THESIS_SCHEDULE, w1=(0.8, 0.0))


def test_gain_set_indices(tables):
    table = tables[Variant.THESIS]
    for args, name in [((0, 1, 1), "IU = 0"), ((19, 1, 1), "IU = 19"), ((1, 6, 1), "IW1 = 6"),
                       ((1, 1, 2.0), "IW2 = 2.0")]:
        with pytest.raises(GainsError, match=name):
            gain_set(table, *args)


def test_bad_speed(sub):
    with pytest.raises(GainsError, match="u_a = 0"):
        linear_model(sub, 0.0)


def test_uncontrollable_vehicle(sub):
    coef = {k: v for k, v in sub.coef.items() if k not in ("Zds", "Zdb", "Mds", "Mdb")}
    dead = dataclasses.replace(sub, coef=coef)
    g, b = linear_model(dead, 10.0)
    with pytest.raises(GainsError, match="not controllable"):
        steady_gains(g, b, 1.0, 3000.0)
    with pytest.raises(GainsError, match="u_a = 1.689 ft/s"):
        gain_table(dead)
    # one plane alone that only pitches (no heave force) still controls depth through w and q
    pitch_only = dataclasses.replace(sub, coef={**coef, "Mds": -0.041})
    g, b = linear_model(pitch_only, 10.0, Variant.FULL)
    assert np.all(np.isfinite(steady_gains(g, b, 1.0, 3000.0)))


def test_degenerate_mass_matrix(sub):
    bad = dataclasses.replace(sub, coef={**sub.coef, "Zwdot": sub.m_prime, "Zqdot": 0.0, "Mwdot": 0.0})
    with pytest.raises(GainsError, match="heave/pitch mass matrix is singular.*Zwdot"):
        linear_model(bad, 10.0)
    no_sway_mass = dataclasses.replace(sub, coef={**sub.coef, "Yvdot": sub.m_prime, "Yrdot": 0.0, "Nvdot": 0.0})
    with pytest.raises(GainsError, match="sway/yaw mass matrix is singular.*Yvdot"):
        lateral_model(no_sway_mass, 10.0)


def test_bad_gains_file(tmp_path):
    p = tmp_path / "g.json"
    p.write_text(json.dumps({"format": "other/9"}))
    with pytest.raises(GainsError, match="other/9"):
        GainTable.from_json(p)
    p.write_text("{not json")
    with pytest.raises(GainsError, match="not valid JSON"):
        GainTable.from_json(p)
    p.write_text(json.dumps({"format": FORMAT, "speeds_ftps": [1.0]}))
    with pytest.raises(GainsError, match="malformed"):
        GainTable.from_json(p)


# -------------------------------------------------------------------------------------------------- CLI

def test_cli_help():
    out = subprocess.run([sys.executable, "-m", "controller_fmu.design.gains", "--help"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0
    for flag in ("--vehicle", "--out", "--variant", "--c1", "--c2", "--plot"):
        assert flag in out.stdout


def test_cli_run(tmp_path):
    out_file = tmp_path / "gains.json"
    out = subprocess.run([sys.executable, "-m", "controller_fmu.design.gains", "--vehicle", "hypothetical-sub",
                          "--variant", "full", "--out", str(out_file), "--plot", str(tmp_path / "plots")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    table = GainTable.from_json(out_file)
    assert table.variant is Variant.FULL and table.ff.shape == (18, 5, 5, 4, 2)
    pngs = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert pngs == ["gains_hypothetical-sub_full_u25.35.png", "gains_hypothetical-sub_full_u5.07.png"]
    assert all((tmp_path / "plots" / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in pngs)
    assert "settle time" in out.stdout


@pytest.mark.parametrize("argv, text", [
    (["--variant", "sideways"], "'sideways'"),
    (["--c2", "-1"], "c2 = -1.0"),
    (["--c1", "abc"], "invalid float value"),
    (["--vehicle", "no-such-boat"], "no-such-boat"),
])
def test_cli_bad_input(argv, text, tmp_path, capsys):
    try:
        rc = gains.main(argv + ["--out", str(tmp_path / "g.json")])
    except SystemExit as exc:  # argparse's own checks, routed through the same one-line error
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1
    assert not (tmp_path / "g.json").exists()
