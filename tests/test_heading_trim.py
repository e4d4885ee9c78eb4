"""The heading autopilot and the trim loop (issue 20): the lateral design model against the plant, the stored
heading table, and the 8080 passes (heading.asm, trim.asm) against their float64 references over runs."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.build.roms import build_roms
from controller_fmu.channels import ClampFlag
from controller_fmu.design import trim
from controller_fmu.design.linear_model import lateral_model
from controller_fmu.design.reference_law import heading_law, table_index, trim_update, wrapped_counts
from controller_fmu.design.stored_tables import (TOLERANCE, computed_heading_table, heading_movement,
                                                 stored_heading_table)
from controller_fmu.firmware_runner import ControllerMachine
from fmu_common.units import FT
from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.vehicle import load_vehicle

VEHICLES = ("hypothetical-sub", "healey-lienard-sdv")
H = 0.5
U = 2.0 ** -16          # fp24's unit roundoff: every routine rounds to nearest, relative error <= 2^-16


@pytest.fixture(scope="module")
def roms(tmp_path_factory):
    return build_roms(tmp_path_factory.mktemp("rom"))


def plant_lateral(vehicle, u_ftps):
    """Central differences of the plant's derivatives of v, r, psi in v, r, psi and the rudder (thesis units)."""
    model = PlantModel.from_vehicle(vehicle)
    u = u_ftps * FT
    x0 = np.zeros(12)
    x0[0], x0[8] = u, 100.0
    inp0 = np.array([0.0, 0.0, 0.0, u])
    idx = [1, 5, 11]
    g, b = np.zeros((3, 3)), np.zeros((3, 1))

    def f(x, inp):
        return np.array(derivatives(0.0, x, inp, model))[idx]

    for j, k in enumerate(idx):
        xp, xm = x0.copy(), x0.copy()
        xp[k] += 1e-6
        xm[k] -= 1e-6
        g[:, j] = (f(xp, inp0) - f(xm, inp0)) / 2e-6
    ip, im = inp0.copy(), inp0.copy()
    ip[2] += 1e-6
    im[2] -= 1e-6
    b[:, 0] = (f(x0, ip) - f(x0, im)) / 2e-6
    t = np.diag([1 / FT, 1.0, 1.0])
    return t @ g @ np.linalg.inv(t), t @ b


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("u", [1.689, 25.35])
def test_lateral_model_matches_the_plant_linearisation(name, u):
    g, b = lateral_model(load_vehicle(name), u)
    gn, bn = plant_lateral(load_vehicle(name), u)
    # 1e-2: the 3-state model leaves out roll (Yp, Np, Kv couple it through the 6x6 mass matrix) and the
    # products of inertia; measured up to 7e-3
    np.testing.assert_allclose(g, gn, rtol=1e-2, atol=1e-9)
    np.testing.assert_allclose(b, bn, rtol=1e-2, atol=1e-12)
    assert np.all(g[2] == [0.0, 1.0, 0.0])     # psidot = r


@pytest.mark.parametrize("name", VEHICLES)
def test_stored_heading_table_is_the_design_and_its_applied_law_is_stable(name):
    stored = stored_heading_table(name)
    assert heading_movement(computed_heading_table(name), stored) <= TOLERANCE
    assert np.all(stored.poles.real < 0)
    # positive heading error (bow too far to starboard) orders positive rudder (bow to port)
    assert np.all(stored.ff[:, 2] > 0) and np.all(stored.ff[:, 1] > 0)


def _heading_machine(roms, variant=ch.GainVariant.THESIS):
    return ControllerMachine(roms[1][variant], H)


def _depth_words(speed_ftps):
    return [ch.DEPTH.word(48.77), ch.PITCH.word(0.0), ch.SPEED.word(speed_ftps * FT), ch.DEPTH.word(48.77),
            ch.PITCH.word(0.0), ch.C1.word(10.0), ch.C2.word(10.0), 0x8003, 0x8003]


def heading_bound(table, history, ordered_word, speed_word) -> float:
    """rad: the firmware's rudder order against heading_law's. In rudder D/A counts a = G_psi E (E exact: an
    integer of at most 2731 < 2^16), b = G_r R: a has the roundings of G_psi, the product and the sum (3),
    b those of FLT24(S), K, the product S K, G_r, the product and the sum (6); FINTEG rounds to the count (0.5).
    So |d| <= 0.5 + ((1+u)^3 - 1)|a| + ((1+u)^6 - 1)|b| counts."""
    ref = heading_law(history, ordered_word, speed_word, H, table)
    iu = table_index(speed_word)[0]
    scale = ch.HEADING_LSB / (table.c_r * ch.DAC_LSB)
    a = abs(table.ff[iu - 1, 2] * scale * ref.error_counts)
    b = abs(table.ff[iu - 1, 1] * scale * ref.rate)
    return (0.5 + ((1 + U) ** 3 - 1) * a + ((1 + U) ** 6 - 1) * b) * ch.DAC_LSB


@pytest.mark.parametrize("variant", list(ch.GainVariant))
def test_the_rudder_order_stays_within_its_bound_of_the_float64_law_over_a_run(roms, variant):
    """A boat turning at up to 3 deg/s through the 0/360 deg seam, the order stepping by up to 170 deg, at
    1, 5 and 15 kn; each pass's rudder D/A word against heading_law on the same history."""
    table = stored_heading_table("hypothetical-sub")
    rng = random.Random(7)
    worst, seen = 0.0, set()
    for speed_kn in (1.0, 5.0, 15.0):
        cm = _heading_machine(roms, variant)
        depth = _depth_words(speed_kn * 1.689)
        psi, rate, order = math.radians(170.0), 0.0, math.radians(-150.0)
        history = []
        for k in range(300):
            rate = max(-0.05, min(0.05, rate + rng.uniform(-0.004, 0.004)))
            psi += rate * H
            if k % 60 == 59:
                order = psi + math.radians(rng.uniform(-170, 170))
            hw, ow = ch.HEADING.word(psi), ch.ORDERED_HEADING.word(order)
            history = (history or [hw] * 5)[1:] + [hw] if history else [hw] * 5
            result = cm.sample(depth, True, heading=(hw, ow), switches=ch.SWITCH_HEADING)
            ref = heading_law(history, ow, depth[2], H, table)
            d = abs(ch.RUDDER.value(result.rudder_word) - ref.rudder)
            assert d <= heading_bound(table, history, ow, depth[2]), (speed_kn, k, d)
            assert result.flags & (ClampFlag.HEADING_LIMITED | ClampFlag.RUDDER_SATURATED) == ref.flags
            worst = max(worst, d)
            seen.add(ref.flags)
    assert ClampFlag.HEADING_LIMITED in seen and ClampFlag(0) in seen   # both branches of the limit ran
    assert worst > 0.25 * ch.DAC_LSB                                     # the comparison is not trivial
    print(f"\n{variant.value}: heading law, 900 passes: max |d| = {worst:.3g} rad = {worst / ch.DAC_LSB:.2f} "
          f"D/A counts")


def test_the_heading_error_is_wrapped_to_plus_minus_180_degrees(roms):
    cm = _heading_machine(roms)
    depth = _depth_words(25.335)
    table = stored_heading_table("hypothetical-sub")
    for psi_deg, order_deg, error_deg in ((179.0, -179.0, -2.0), (-179.0, 179.0, 2.0), (361.0, 5.0, -4.0)):
        hw, ow = ch.HEADING.word(math.radians(psi_deg)), ch.ORDERED_HEADING.word(math.radians(order_deg))
        cm = _heading_machine(roms)
        result = cm.sample(depth, True, heading=(hw, ow), switches=ch.SWITCH_HEADING)   # first: rate 0
        counts = wrapped_counts(hw - ow)
        assert counts * ch.HEADING_LSB == pytest.approx(math.radians(error_deg), abs=2 * ch.HEADING_LSB)
        expected = table.ff[14, 2] / table.c_r * counts * ch.HEADING_LSB
        assert ch.RUDDER.value(result.rudder_word) == pytest.approx(expected, abs=2 * ch.DAC_LSB)
        assert not result.flags & ClampFlag.HEADING_LIMITED


def test_switches_leave_the_plane_orders_alone_and_off_means_zero(roms):
    """The heading and trim laws never change the depth law's words; off, the rudder and pumps are 0; the
    heading history restarts when the autopilot is switched on again (its first rate is 0)."""
    rng = random.Random(3)
    machines = {s: _heading_machine(roms) for s in (0, ch.SWITCH_HEADING, ch.SWITCH_TRIM,
                                                     ch.SWITCH_HEADING | ch.SWITCH_TRIM)}
    depth_flags = ClampFlag(0x3FF)
    for k in range(120):
        words = _depth_words(rng.uniform(3.0, 25.0))
        words[0] = ch.DEPTH.word(48.77 + rng.uniform(-3, 3))
        heading = (ch.HEADING.word(rng.uniform(-7, 7)), ch.ORDERED_HEADING.word(rng.uniform(-7, 7)))
        results = {s: m.sample(words, True, heading=heading, switches=s) for s, m in machines.items()}
        base = results[0]
        assert (base.rudder_word, base.trim_pump_word, base.ballast_pump_word) == (0x8000,) * 3
        for s, r in results.items():
            assert (r.stern_word, r.bow_word, r.flags & depth_flags) == (base.stern_word, base.bow_word,
                                                                          base.flags & depth_flags), (k, s)
            if not s & ch.SWITCH_HEADING:
                assert r.rudder_word == 0x8000
            if not s & ch.SWITCH_TRIM:
                assert (r.trim_pump_word, r.ballast_pump_word) == (0x8000, 0x8000)
        assert results[ch.SWITCH_HEADING].t_states > base.t_states
    # on, off, on again: the order after the switch-on is that of a fresh machine (history refilled)
    cm, fresh = _heading_machine(roms), _heading_machine(roms)
    words = _depth_words(25.335)
    for psi in (0.1, 0.3, 0.6):
        cm.sample(words, True, heading=(ch.HEADING.word(psi), 0x8000), switches=ch.SWITCH_HEADING)
    off = cm.sample(words, True, heading=(ch.HEADING.word(0.8), 0x8000), switches=ch.SWITCH_TRIM)
    assert off.rudder_word == 0x8000
    again = cm.sample(words, True, heading=(ch.HEADING.word(1.0), 0x8000), switches=ch.SWITCH_HEADING)
    first = fresh.sample(words, True, heading=(ch.HEADING.word(1.0), 0x8000), switches=ch.SWITCH_HEADING)
    assert again.rudder_word == first.rudder_word


def trim_bound(m, m_new, ds, db, constants, k, dead, order_counts) -> float:
    """Pump D/A counts: the firmware against trim_update from the same filter state. The new state m' has the
    roundings of C_s ds, C_b db, their sum, L - m, a (L - m) and m + a (L - m), each at most u of a number
    below |m| + |C_s ds| + |C_b db| (+ |m'|); |m'| - DB adds one more, K (|m'| - DB) and K two: so
    |d| <= 0.5 + |K| * 6u (|m| + |m'| + |C_s ds| + |C_b db| + DB) + 3u |order| counts (generous)."""
    (cs, cb) = constants
    size = abs(m) + abs(m_new) + abs(cs * ds) + abs(cb * db) + dead
    return 0.5 + abs(k) * 6 * U * size + 3 * U * abs(order_counts)


def test_the_pump_orders_stay_within_their_bound_of_the_float64_loop(roms):
    """Plane orders of a boat held out of trim (a steady part plus the depth loop's motion): every pass's
    pump D/A words against trim_update started from the firmware's own filter state (RAM TML, TMM)."""
    constants = trim.rom_constants(load_vehicle("hypothetical-sub"))
    cm = _heading_machine(roms)
    symbols = roms[0].symbols
    rng = random.Random(11)
    saw_pumping = saw_dead = False
    worst = 0
    for k in range(400):
        words = _depth_words(15 * 1.689)
        words[0] = ch.DEPTH.word(48.77 + 0.6 + 0.3 * math.sin(k / 9.0) + rng.uniform(-0.05, 0.05))
        words[1] = ch.PITCH.word(-0.02 + 0.01 * math.sin(k / 13.0))
        state = cm.machine.read(symbols["TML"], 6)
        m_force, m_moment = fp24.to_float(state[:3]), fp24.to_float(state[3:])
        r = cm.sample(words, True, switches=ch.SWITCH_TRIM)
        ref = trim_update(m_force, m_moment, r.stern_word, r.bow_word, words[2], constants)
        ds, db = r.stern_word - 0x8000, r.bow_word - 0x8000
        for word, ref_word, m, m_new, key in ((r.ballast_pump_word, ref.dac_words[0], m_force, ref.m_force, "TCL"),
                                              (r.trim_pump_word, ref.dac_words[1], m_moment, ref.m_moment, "TCM")):
            bound = trim_bound(m, m_new, ds, db, constants[key], constants["TKIU"][14], constants["TDEAD"][0],
                               ref_word - 0x8000)
            assert abs(word - ref_word) <= bound, (k, key, word, ref_word, bound)
            worst = max(worst, abs(word - ref_word))
            saw_pumping |= word != 0x8000
            saw_dead |= word == 0x8000
    assert saw_pumping and saw_dead
    print(f"\ntrim loop, 400 passes: max |d| = {worst} pump D/A counts")


def test_trim_signs_heavy_pumps_out_and_bow_heavy_moves_water_aft():
    constants = trim.rom_constants(load_vehicle("hypothetical-sub"))
    speed = ch.SPEED.word(15 * 1.689 * FT)
    lift = ch.STERN.counts(math.radians(3.0))                       # both planes 3 deg: lifting
    r = trim_update(2 * lift, 0.0, 0x8000 + lift, 0x8000 + lift, speed, constants)
    assert r.ballast_pump < 0
    bow_up = ch.STERN.counts(math.radians(3.0))                     # stern -3, bow +3: bow-up moment
    r = trim_update(0.0, 2 * bow_up, 0x8000 - bow_up, 0x8000 + bow_up, speed, constants)
    assert r.trim_pump < 0
    r = trim_update(0.0, 0.0, 0x8000 + 10, 0x8000 + 10, speed, constants)  # inside the dead band: no pumping
    assert r.ballast_pump == r.trim_pump == 0.0
    # the same load at 5 kn makes 9 times the plane angle and the same pump order (planes 0.1 deg, filter
    # 0.2 deg: below full flow, which is at the dead band + FULL_FLOW_DEG)
    slow = ch.SPEED.word(5 * 1.689 * FT)
    lift = ch.STERN.counts(math.radians(0.1))
    assert 2 * 0.1 < trim.DEAD_BAND_DEG + trim.FULL_FLOW_DEG
    fast = trim_update(2 * lift, 0.0, 0x8000 + lift, 0x8000 + lift, speed, constants)
    nine = 9 * lift
    low = trim_update(2 * nine, 0.0, 0x8000 + nine, 0x8000 + nine, slow, constants)
    k15, k5 = constants["TKIU"][14], constants["TKIU"][4]
    assert k5 == pytest.approx(k15 / 9.0, rel=1e-15)
    # orders K (|m| - DB): they differ by K_15 DB (1 - 1/9) only, the dead band being in plane degrees
    expected = k15 * constants["TDEAD"][0] * (1.0 - 1.0 / 9.0) * ch.PUMP_LSB
    assert low.ballast_pump - fast.ballast_pump == pytest.approx(expected, rel=1e-9)
