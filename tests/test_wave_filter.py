"""The wave filter's design (controller_fmu/design/wave_filter.py) against independent computations, and the
reference law's LF-value input. The closed-loop study is benchmarks/plane_chatter.py --float64 (minutes)."""

import numpy as np
import pytest

from controller_fmu import channels as ch
from controller_fmu.build import roms
from controller_fmu.channels import AdcWords
from controller_fmu.design import reference_law as rl
from controller_fmu.design import wave_filter as wf

DESIGNS = (wf.SS4_DEPTH, wf.SS4_PITCH)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_discretisation_matches_quadrature(design):
    """Van Loan's Ad, Qd against e^(A h) by its series and int_0^h e^(As) Qc e^(A's) ds by Simpson's rule."""
    a, qc = design.continuous()
    ad, qd = design.discrete()
    h = wf.DESIGN_PERIOD

    def expm_series(m):
        term, total = np.eye(4), np.eye(4)
        for n in range(1, 40):
            term = term @ m / n
            total = total + term
        return total

    assert np.allclose(ad, expm_series(a * h), rtol=1e-12, atol=1e-12)
    s = np.linspace(0.0, h, 401)
    values = [expm_series(a * x) @ qc @ expm_series(a * x).T for x in s]
    weights = np.ones(len(s))
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    quad = sum(w * v for w, v in zip(weights, values)) * (s[1] - s[0]) / 3.0
    assert np.allclose(qd, quad, rtol=1e-9, atol=1e-12 * np.abs(qd).max())


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_gain_is_the_converged_riccati_recursion(design):
    """The DARE's gain equals the Kalman filter's covariance recursion run until it stops changing."""
    ad, qd = design.discrete()
    _, k_dare = design.gain()
    p = np.eye(4) * 1e3
    for _ in range(5000):
        s = (wf.H @ p @ wf.H.T)[0, 0] + wf.R_COUNTS
        k = (p @ wf.H.T)[:, 0] / s
        p = ad @ (p - np.outer(k, wf.H @ p)) @ ad.T + qd
    assert np.allclose(k, k_dare, rtol=1e-9, atol=1e-12)


def test_wave_model_output_variance():
    """The oscillator's white input is scaled so that its output p has the stated RMS (Lyapunov equation)."""
    import scipy.linalg
    for design in DESIGNS:
        a, qc = design.continuous()
        cov = scipy.linalg.solve_continuous_lyapunov(a[2:, 2:], -qc[2:, 2:])
        assert cov[1, 1] == pytest.approx((design.wave_rms / design.lsb) ** 2, rel=1e-12)


def test_filter_keeps_the_ramp_and_damps_the_wave_frequency():
    """A ramp plus a sine at omega0: the LF rate settles on the slope and keeps less of the sine than
    passes at low frequency (the SS4 pitch design's notch is partial: a deeper one makes the loop
    limit-cycle, docs/controller.md)."""
    design = wf.SS4_PITCH
    t = np.arange(2000) * wf.DESIGN_PERIOD
    late = t > 500.0
    slope, amp = 2.0, 10.0   # counts/s, counts
    f = wf.WaveFilter(design)
    out = np.array([f.update(v) for v in slope * t + amp * np.sin(design.omega0 * t)])
    assert out[late, 1].mean() == pytest.approx(slope, rel=0.02)
    wave_in_value = np.sqrt(2.0) * (out[late, 0] - slope * t[late]).std()
    f = wf.WaveFilter(design)
    slow = np.array([f.update(v) for v in amp * np.sin(0.2 * t)])
    assert np.sqrt(2.0) * slow[late, 0].std() == pytest.approx(amp, rel=0.02)
    assert wave_in_value < 0.7 * amp


def test_law_values_replace_the_sampled_errors():
    """control_law's `values` are the depth and pitch in counts of the errors: the sampled ones give the
    law as before, and one count more of depth moves the orders by the depth-error gains."""
    table = roms.table_for(ch.GainVariant.THESIS)
    z, th = ch.ZERO_WORD + 6000, ch.ZERO_WORD + 40
    words = AdcWords(z, th, ch.ZERO_WORD + 15500, ch.ZERO_WORD + 6010, ch.ZERO_WORD, ch.ZERO_WORD + 10240,
                     ch.ZERO_WORD + 10240, ch.ZERO_WORD + 3, ch.ZERO_WORD + 3)
    hist_z, hist_t = [z] * ch.HISTORY, [th] * ch.HISTORY
    plain = rl.control_law(words, hist_z, hist_t, 0.5, table)
    same = rl.control_law(words, hist_z, hist_t, 0.5, table, values=(6000.0, 40.0))
    assert (same.stern, same.bow) == (plain.stern, plain.bow)
    moved = rl.control_law(words, hist_z, hist_t, 0.5, table, values=(6001.0, 40.0))
    assert moved.y[0] - plain.y[0] == pytest.approx(ch.DEPTH_LSB / 0.3048)


def test_wave_filter_calms_the_stern_in_sea_state_4(fmu_dir):
    """The study's closed loop, short: thesis-depth-60ft to 500 s in sea state 4 (head sea, seed 1), 250-500 s,
    on plane_chatter's float64 stand-in controller. The wave filter's stern RMS rate is at least 1.4x lower
    than the float64 "kalman" filter's (measured 1.69x: 2.41 against 1.43 deg/s) at no larger depth error
    (0.080 against 0.095 ft); the full runs and the chatter goal's ratios: docs/controller.md."""
    import dataclasses
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from plane_chatter import HEAD_SEA_DIRECTION, measure
    from orchestrator.scenario import load_scenario
    scenario = dataclasses.replace(load_scenario("thesis-depth-60ft"), duration=500.0)
    sea = {"sea_state": 4, "wave_seed": 1, "wave_direction": HEAD_SEA_DIRECTION}
    rows = {e: measure(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu", 250.0, e, sea,
                       float64=True) for e in ("kalman", "kalman-wave")}
    print(f"\nSS4 seed 1, 250-500 s, float64: {rows}")
    ratio = rows["kalman"]["stern_plane_rate_rms_degps"] / rows["kalman-wave"]["stern_plane_rate_rms_degps"]
    assert ratio >= 1.4
    assert rows["kalman-wave"]["depth_rms_ft"] <= rows["kalman"]["depth_rms_ft"]
