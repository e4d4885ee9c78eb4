"""The Kalman rate estimator: its design against the closed form, its ROMs against the 5-point ones,
and the 8080 filter and law against the float64 reference of the same filter and law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.build.roms import build_roms, table_for
from controller_fmu.cpu import Timing
from controller_fmu.design import kalman
from controller_fmu.design.reference_law import KalmanState, control_law, kalman_update, rate
from controller_fmu.firmware_runner import ControllerMachine
from fmu_common.thesis import SAMPLE_PERIOD as H, TRIM_SPEED_FTPS

from test_controller_firmware import THESIS_BOUND, random_operating_points, set_history, words

KAL = ch.RateEstimator.KALMAN


@pytest.fixture(scope="module")
def roms(tmp_path_factory):
    out = tmp_path_factory.mktemp("rom")
    return build_roms(out, ch.RateEstimator.LSQ5), build_roms(out, KAL)


def gains_in_rom(code, channel: str) -> tuple[float, float]:
    image = code.image
    start = code.symbols[channel]
    return fp24.to_float(image[start:start + 3]), fp24.to_float(image[start + 3:start + 6])


# ------------------------------------------------------------------------------------------------ design
@pytest.mark.parametrize("sigma_a", [1e-4, 0.003, 0.02, 0.3, 5.0])
def test_dare_gains_are_kalatas_closed_form(sigma_a):
    """The DARE's steady-state gain of the white-acceleration model is the alpha-beta filter of the tracking
    index lambda = sigma_a h^2 / sqrt(R) (Kalata 1984)."""
    design = kalman.ChannelDesign("depth", ch.DEPTH_LSB, sigma_a=sigma_a * ch.DEPTH_LSB, sigma_w=0.5 * ch.DEPTH_LSB)
    lam = sigma_a * H * H / math.sqrt(design.r_counts())
    assert design.gains(H) == pytest.approx(kalman.kalata_gains(lam), rel=1e-9)


@pytest.mark.parametrize("design", kalman.CHANNELS, ids=lambda d: d.name)
def test_shipped_gains_are_the_limit_of_the_kalman_covariance_recursion(design):
    """An independent check of the DARE: the shipped channel's gain is where the plain Kalman filter's
    covariance recursion (update, then predict), started from a large P, converges."""
    h = H
    f = np.array([[1.0, h], [0.0, 1.0]])
    g = np.array([[h * h / 2.0], [h]])
    q = (design.sigma_a / design.lsb) ** 2 * (g @ g.T)
    r = design.r_counts()
    p = np.eye(2) * 1e6
    for _ in range(20_000):
        k = p[:, :1] / (p[0, 0] + r)
        p = f @ (p - k @ p[:1, :]) @ f.T + q
    k = p[:, 0] / (p[0, 0] + r)
    assert design.gains(h) == pytest.approx((k[0], k[1] * h), rel=1e-9)


def test_measurement_noise_is_the_quantisation_plus_the_sensor():
    assert kalman.DEPTH.r_counts() == pytest.approx(1.0 / 12.0)
    noisy = kalman.ChannelDesign("depth", ch.DEPTH_LSB, 0.01, sigma_w=2.0 * ch.DEPTH_LSB)
    assert noisy.r_counts() == pytest.approx(1.0 / 12.0 + 4.0)


def test_the_filter_follows_a_ramp_without_bias_and_is_stable():
    """Constant velocity is the model: the steady state tracks it exactly; the closed loop is stable."""
    for design in kalman.CHANNELS:
        alpha, beta = design.gains(H)
        eig = np.linalg.eigvals(np.array([[1 - alpha, 1 - alpha], [-beta, 1 - beta]]))
        assert np.all(np.abs(eig) < 1.0)
        state, slope = KalmanState(), 3.7   # counts per sample
        for _ in range(400):
            state = kalman_update(state, slope, alpha - 1.0, beta)
        assert state.p == pytest.approx(slope, rel=1e-9)
        assert state.r == pytest.approx(0.0, abs=1e-9)      # and the value without lag


# ------------------------------------------------------------------------------------------------ ROMs
def test_kalman_rom_is_the_5_point_code_with_rate_jumping_to_the_filter(roms):
    (lsq, lsq_images), (kal, kal_images) = roms
    rate = lsq.symbols["RATE"]
    assert kal.symbols["RATE"] == rate and kal.symbols["PASS"] == lsq.symbols["PASS"]
    assert kal.image[rate:rate + 3] == bytes([0xC3]) + kal.symbols["KRATE"].to_bytes(2, "little")
    # up to the end of trim.asm only RATE's entry and the operands that address the labels kalman.asm's code
    # pushed up (DEFK, GAINS, the heading and trim constants: after kalman.asm in the Kalman ROM) may differ
    moved = {lsq.symbols[t].to_bytes(2, "little"): kal.symbols[t].to_bytes(2, "little")
             for t in lsq.symbols if t in kal.symbols and lsq.symbols[t] != kal.symbols[t]}
    assert {"DEFK", "GAINS", "HGAINS", "TCL"} <= {t for t in lsq.symbols if lsq.symbols[t] != kal.symbols.get(t)}
    end = lsq.symbols["DWTS"]
    i, operands = 0, 0
    while i < end:
        if rate <= i < rate + 3 or kal.image[i] == lsq.image[i]:
            i += 1
            continue
        j = i if lsq.image[i:i + 2] in moved else i - 1       # the low or the high byte moved
        assert moved.get(lsq.image[j:j + 2]) == kal.image[j:j + 2], hex(i)
        i, operands = j + 2, operands + 1
    assert operands >= 2
    for variant in ch.GainVariant:          # the same gain table after the filter's code and constants
        assert kal_images[variant][kal.symbols["GAINS"]:] == lsq_images[variant][lsq.symbols["GAINS"]:]


def test_rom_holds_the_designed_gains(roms):
    kal = roms[1][0]
    for label, design in (("KGZ", kalman.DEPTH), ("KGT", kalman.PITCH)):
        alpha, beta = design.gains(H)
        assert gains_in_rom(kal, label) == (fp24.to_float(fp24.from_float(alpha - 1.0)),
                                            fp24.to_float(fp24.from_float(beta)))
        assert 0.0 < alpha < 1.0 and 0.0 < beta < 2.0


# ------------------------------------------------------------------------------------------------ 8080
def machine(roms, variant=ch.GainVariant.THESIS, timing=Timing.EMULATOR) -> ControllerMachine:
    return ControllerMachine(roms[1][1][variant], H, timing)


def state_of(cm: ControllerMachine, block: int) -> KalmanState:
    raw = cm.machine.read(block, 6)
    return KalmanState(fp24.to_float(raw[:3]), fp24.to_float(raw[3:]))


def blocks(code) -> tuple[int, int]:
    offset = code.symbols["KBLK"] - code.symbols["HISTZ"]
    return code.symbols["HISTZ"] + offset, code.symbols["HISTT"] + offset


def test_first_sample_gives_a_zero_rate_and_state(roms):
    kal = roms[1][0]
    cm = machine(roms)
    table = table_for(ch.GainVariant.THESIS)
    for w, _, _ in random_operating_points(np.random.default_rng(3), 1):
        got = cm.sample(*w.sample())
        ref = control_law(w, [w.depth] * 5, [w.pitch] * 5, H, table, rates=(0.0, 0.0))
        assert max(abs(got.stern - ref.stern), abs(got.bow - ref.bow)) <= THESIS_BOUND
        assert [state_of(cm, b) for b in blocks(kal)] == [KalmanState(), KalmanState()]
        # and the same as the 5-point ROM's first pass, whose filled history also gives rate 0
        lsq = ControllerMachine(roms[0][1][ch.GainVariant.THESIS], H).sample(*w.sample())
        assert (got.stern_word, got.bow_word) == (lsq.stern_word, lsq.bow_word)


@pytest.mark.parametrize("variant", list(ch.GainVariant))
def test_one_pass_matches_the_float64_filter_and_law_within_the_thesis_bound(roms, variant, record_property):
    """Random operating points with random filter states near tracking (as fp24 in RAM): the 8080's plane
    orders against the float64 filter update and law started from the same state."""
    kal = roms[1][0]
    table = table_for(variant)
    cm = machine(roms, variant)
    rng = np.random.default_rng(777 + len(variant.value))
    gz, gt = gains_in_rom(kal, "KGZ"), gains_in_rom(kal, "KGT")
    n, worst = 4000, 0.0
    for w, dw, pw in random_operating_points(rng, n):
        set_history(cm, kal.symbols, dw[:4], pw[:4])
        states, tolerances = [], []
        for block, hist, gains in ((blocks(kal)[0], dw, gz), (blocks(kal)[1], pw, gt)):
            # a filter that tracks: its rate near the history's (5-point) rate, its value within counts
            tracked = rate(hist, H) * rng.normal(1.0, 0.2) + rng.normal(0.0, 2.0)   # counts/s
            r = fp24.from_float(rng.normal(0.0, 2.0))                                # counts
            s = fp24.from_float(H * tracked)
            cm.machine.write(block, r + s)
            before = KalmanState(fp24.to_float(r), fp24.to_float(s))
            d = hist[4] - hist[3]
            states.append(kalman_update(before, d, *gains))
            # the roundings scale with the operands: of e (from d - P and R), then times beta, and of P
            size_e = abs(d - before.p) + abs(before.r)
            tolerances.append((size_e * 2.0 ** -15, (abs(before.p) + abs(d) + size_e) * 2.0 ** -15))
        got = cm.sample(*w.sample())
        ref = control_law(w, dw, pw, H, table, rates=tuple(st.rate(H) for st in states))
        worst = max(worst, abs(got.stern - ref.stern), abs(got.bow - ref.bow))
        for block, st, (tol_r, tol_s) in zip(blocks(kal), states, tolerances):   # the state the 8080 keeps
            new = state_of(cm, block)
            assert new.r == pytest.approx(st.r, abs=tol_r)
            assert new.p == pytest.approx(st.p, abs=tol_s)
    record_property("max_abs_De_rad", worst)
    print(f"\nkalman {variant.value}: {n} points, max |De| = {worst:.6f} rad (thesis bound {THESIS_BOUND} rad)")
    assert worst <= THESIS_BOUND


def test_a_long_run_stays_within_the_bound_of_the_float64_filter(roms):
    """3000 passes of a manoeuvring boat: the 8080 keeps its own fp24 state, the reference its float64 one;
    the rounding does not accumulate (the filter forgets it) and every output stays within the bound."""
    table = table_for(ch.GainVariant.THESIS)
    kal = roms[1][0]
    gz, gt = gains_in_rom(kal, "KGZ"), gains_in_rom(kal, "KGT")
    cm = machine(roms)
    rng = np.random.default_rng(12)
    sz, st = KalmanState(), KalmanState()
    hist_z = hist_t = None
    worst = worst_rate = 0.0
    for k in range(3000):
        t = k * H
        depth = 1200.0 + 30.0 * math.sin(t / 60.0) + 0.2 * rng.normal()     # ft: large counts on purpose
        pitch = 0.4 + 0.1 * math.sin(t / 45.0) + 1e-4 * rng.normal()       # rad
        # ordered near the boat (errors inside the limiter): the law is unsaturated, the rates matter
        w = words(depth, pitch, TRIM_SPEED_FTPS, depth - 2.0 * math.sin(t / 20.0), pitch - 0.02)
        hist_z = (hist_z or [w.depth] * 5)[1:] + [w.depth]
        hist_t = (hist_t or [w.pitch] * 5)[1:] + [w.pitch]
        sz = kalman_update(sz, hist_z[4] - hist_z[3], *gz)
        st = kalman_update(st, hist_t[4] - hist_t[3], *gt)
        got = cm.sample(*w.sample())
        ref = control_law(w, hist_z, hist_t, H, table, rates=(sz.rate(H), st.rate(H)))
        worst = max(worst, abs(got.stern - ref.stern), abs(got.bow - ref.bow))
        worst_rate = max(worst_rate, abs(state_of(cm, blocks(kal)[0]).rate(H) - sz.rate(H)))
    print(f"\nkalman long run: max |De| = {worst:.6f} rad, depth rate {worst_rate:.2e} counts/s")
    assert worst > 0.0        # the outputs are not just saturated alike
    assert worst <= THESIS_BOUND
    assert worst_rate < 1e-3


def test_kalman_pass_timing_fits_the_sample_period_with_todays_margin(roms):
    """Data-sheet T-states per pass: the filter costs more than the 5-point sums but stays under the same
    48,000 T-state ceiling the 5-point pass is held to (24 ms at 2 MHz, 5 % of h = 0.5 s)."""
    cm = machine(roms, timing=Timing.DATASHEET)
    lsq = ControllerMachine(roms[0][1][ch.GainVariant.THESIS], H, Timing.DATASHEET)
    costs, lsq_costs = [], []
    for w, dw, pw in random_operating_points(np.random.default_rng(5), 300):
        set_history(lsq, roms[0][0].symbols, dw[:4], pw[:4])
        lsq_costs.append(lsq.sample(*w.sample()).t_states)
        costs.append(cm.sample(*w.sample()).t_states)
    costs = np.array(costs)
    print(f"\nKalman T-states per pass (data sheet): min {costs.min()}, mean {costs.mean():.0f}, max {costs.max()}"
          f" (5-point: mean {np.mean(lsq_costs):.0f}, max {max(lsq_costs)})")
    assert costs.max() < 48_000
    assert costs.mean() > np.mean(lsq_costs)   # the measurement measures the filter


# ------------------------------------------------------------------------------------------------ closed loop
CALM_FACTOR = 3.0   # the chatter goal's factor (docs/controller.md); measured 4.2x and more on this run (docs/controller.md)


def test_kalman_rates_calm_the_planes_after_the_60_ft_depth_change(fmu_dir):
    """The chatter goal's calm-water plane activity on the thesis's 60 ft depth change, 250-400 s (the boat at its
    ordered depth; benchmarks/plane_chatter.py measures longer runs and sea state 4): RMS plane rate and
    reversals per minute, per plane, at least CALM_FACTOR lower with the Kalman filter than with the
    5-point derivative. The depth error is not asserted equal: on this short window it is 1.2x lsq5's
    (0.041 against 0.034 ft, both below the 1-inch LSB; over 250-4000 s they are equal: docs/controller.md)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from plane_chatter import PLANES, measure, ratios
    from orchestrator.scenario import load_scenario
    scenario = load_scenario("thesis-depth-60ft")
    rows = {e: measure(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu", 250.0, e)
            for e in ("lsq5", "kalman")}
    r = ratios(rows["lsq5"], rows["kalman"])
    print(f"\ncalm 250-400 s, lsq5 / kalman: {r}")
    for plane in PLANES:
        assert r[f"{plane}_rate_rms_degps"] >= CALM_FACTOR, plane
        assert r[f"{plane}_reversals_per_min"] >= CALM_FACTOR, plane
    assert rows["kalman"]["depth_rms_ft"] < 1.0 / 12.0     # below one A/D count: the boat holds its depth
