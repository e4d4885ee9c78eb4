"""The summary's seaway measures (orchestrator/report/) against closed forms and hand-made signals:
RMS errors over the measuring window, RMS plane rate, reversals with hysteresis, time at a plane limit,
broaching of the sail top through the wave surface."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fmu_common.units import DEG, FT
from orchestrator.connections import default_map
from orchestrator.master import Ordering, Result
from orchestrator.report import (LIMIT_MARGIN, REVERSAL_HYSTERESIS, csv_cell, csv_text, reversals, rms,
                                 rms_rate, summarize, time_above)
from orchestrator.scenario import parse_toml
from plant_fmu.vehicle import load_vehicle

H = 0.5  # s, the bundled sample period


def test_rms_rate_of_a_sampled_sine_is_the_closed_form():
    """x = A sin(w t) sampled at h: the differences are A (2/h) sin(w h/2) cos(...), RMS that / sqrt 2."""
    a, f = 2.0 * DEG, 0.05
    w = 2 * math.pi * f
    t = np.arange(0.0, 600.0 + H / 2, H)        # 30 whole periods
    expected = a * (2 / H) * math.sin(w * H / 2) / math.sqrt(2)
    assert rms_rate(t, a * np.sin(w * t)) == pytest.approx(expected, rel=1e-12)
    assert rms_rate(t[:1], t[:1]) is None and rms(np.array([])) is None


def test_a_sine_reverses_twice_per_period():
    t = np.arange(0.0, 600.0 + H / 2, H)
    plane = 2.0 * DEG * np.sin(2 * math.pi * 0.05 * t)       # 30 periods
    assert reversals(plane) == 60                             # 6 per minute
    # below the hysteresis (peak to peak less than it) a sine is no motion
    tiny = 0.45 * REVERSAL_HYSTERESIS * np.sin(2 * math.pi * 0.05 * t)
    assert reversals(tiny) == 0


def test_jitter_smaller_than_the_hysteresis_on_a_ramp_is_not_a_reversal():
    t = np.arange(0.0, 100.0, H)
    jitter = np.where(np.arange(len(t)) % 2, 0.04, -0.04) * DEG     # 0.08 deg peak to peak, every sample
    assert reversals(0.1 * DEG * t + jitter) == 0                    # climbs 0.05 deg per sample
    assert reversals(np.array([0.0, 1.0, 0.0, 1.0, 0.0]) * DEG) == 3
    assert reversals(np.array([])) == 0


def test_time_above_a_level_interpolates_between_samples():
    t = np.arange(0.0, 10.0 + H / 2, H)
    assert time_above(t, t, 2.5) == pytest.approx(7.5)             # a ramp: exact
    assert time_above(t, t, 2.3) == pytest.approx(7.7)             # the crossing inside a sample interval
    triangle = np.minimum(t, 10.0 - t)                             # peak 5 at t = 5
    assert time_above(t, triangle, 4.0) == pytest.approx(2.0)
    assert time_above(t, -t, 0.0) == 0.0


def _scenario(extra: str = ""):
    return parse_toml(f"""
[scenario]
name = "hand-made"
duration_s = 200.0
sample_period_s = 0.5
settling_allowance_s = 20.0
{extra}
[initial]
depth_ft = 50.0
[[change]]
time_s = 80.0
ordered_pitch_deg = 1.0
""", "hand-made.toml")


def _result(scenario, signals: dict[str, np.ndarray]) -> Result:
    t = np.arange(0.0, scenario.duration + H / 2, H)
    columns = {f"plant.{name}": values for name, values in signals.items()}
    roles = {name: f"plant.{name}" for name in signals}
    return Result(t, columns, {c: "" for c in columns}, scenario, Ordering.GAUSS_SEIDEL, roles, default_map())


def test_the_summary_measures_a_hand_made_run():
    """Depth 1 ft sine about the order, pitch 1 deg above its order, the bow plane parked at its stop for
    30 s, the sail top out of a wave trough: every figure from its closed form."""
    sc = _scenario()
    t = np.arange(0.0, sc.duration + H / 2, H)
    period = 10.0                                    # s: 20 samples, whole periods in the window
    depth = 50.0 * FT + 1.0 * FT * np.sin(2 * math.pi * t / period)
    pitch = np.where(t >= 80.0, 2.0, 0.0) * DEG      # order 1 deg from 80 s: error 1 deg there on
    limit = load_vehicle().plane_limit
    bow = np.where((t >= 120.0) & (t <= 150.0), limit - 0.5 * DEG, 0.0)
    stern = 3.0 * DEG * np.sin(2 * math.pi * t / period)
    # the sail top (38.45 ft above the CG) sits about 50 - 38.45 = 11.55 ft down, plus the 1 ft sine; the
    # surface falls 20 ft (a trough) from 160 s to 170 s, then stays: broached from about 165.8 s on
    wave = -np.clip(t - 160.0, 0.0, 10.0) * 2.0 * FT
    r = _result(sc, {"depth": depth, "pitch": pitch, "stern_plane": stern, "bow_plane": bow,
                     "wave_elevation": wave})
    s = summarize(r)
    assert s.window_start_s == 100.0                 # the pitch order at 80 s + 20 s
    # 201 samples from 100 s to 200 s: 10 whole periods (sum of sin^2 = 100) and one more zero
    assert s.depth_rms_error_ft == pytest.approx(math.sqrt(100 / 201), rel=1e-9)
    assert s.pitch_rms_error_deg == pytest.approx(1.0, rel=1e-12)
    w = 2 * math.pi / period
    assert s.stern_rate_rms_degps == pytest.approx(3.0 * (2 / H) * math.sin(w * H / 2) / math.sqrt(2), rel=1e-9)
    assert s.stern_reversals_per_min == pytest.approx(20 / 100.0 * 60.0)   # 10 periods in the 100 s window
    assert s.bow_reversals_per_min == pytest.approx(1 / 100.0 * 60.0)      # up at 120 s, back down at 150 s
    assert limit - 0.5 * DEG >= limit - LIMIT_MARGIN   # parked inside the margin
    # 120 to 150 s, and in each one-sample ramp the share beyond limit - 1 deg: 0.5 deg of the way
    ramp = H * 0.5 * DEG / (limit - 0.5 * DEG)
    assert s.bow_at_limit_s == pytest.approx(30.0 + 2 * ramp, rel=1e-12)
    assert s.stern_at_limit_s == 0.0
    top = depth / FT - 38.45 * np.cos(pitch)
    submergence = top + wave / FT
    assert s.least_submergence_ft == pytest.approx(float(np.min(submergence)), rel=1e-12)
    assert s.least_submergence_ft < -8.0
    assert s.broach_s == pytest.approx(time_above(t, -submergence, 0.0))
    assert 33.0 < s.broach_s < 35.0                  # from about 165.8 s to the end at 200 s
    assert s.first_broach_s == float(t[np.nonzero(submergence < 0)[0][0]]) and 165.0 <= s.first_broach_s <= 166.5
    text = "\n".join(s.lines())
    assert "RMS depth / pitch error 0.705 ft / 1.000 deg" in text and "nan" not in text.lower()
    # plain Python numbers, not numpy scalars (numpy 2's repr is np.float64(6.0)): what a sweep journals and
    # writes must be the same in every process
    kinds = {f.name: type(getattr(s, f.name)) for f in dataclasses.fields(s)}
    assert {name: k for name, k in kinds.items() if k not in (float, int, bool, type(None))} == {}


def test_the_csv_cell_writes_plain_numbers_and_refuses_other_types():
    assert [csv_cell(v) for v in (np.float64(56.4), 56.4, 3, True, False, None, "x", math.inf, math.nan)] == \
        ["56.4", "56.4", "3", "1", "0", "", "x", "inf", "nan"]
    assert float(csv_cell(0.1 + 0.2)) == 0.1 + 0.2   # reads back bit for bit
    for bad in (np.float32(1.5), np.int64(3), np.array([1.0]), [1.0], b"1"):
        with pytest.raises(TypeError, match="a CSV cell takes a number, a string or None"):
            csv_cell(bad)


def test_a_run_csv_holds_plain_numbers_or_empty_cells():
    """The run CSV (report.write_csv_to, also the trainer's download) of the hand-made run: every cell
    below the two header rows reads as a float, or is empty for a role the run does not have."""
    import csv
    import io
    sc = _scenario()
    t = np.arange(0.0, sc.duration + H / 2, H)
    r = _result(sc, {"depth": np.full(len(t), 50.0 * FT), "pitch": np.zeros(len(t), dtype=np.float32)})
    rows = list(csv.reader(io.StringIO(csv_text(r))))
    assert len(rows) == len(t) + 2
    cells = {cell for row in rows[2:] for cell in row}
    assert "" in cells   # no plane roles in this run
    for cell in cells - {""}:
        float(cell)


def test_each_run_csv_cell_is_csv_cell_of_its_value():
    """The run CSV formats whole columns at once (a column of few distinct values once per value, a column
    equal bit for bit to an earlier one not again): every cell must still be csv_cell(float(value)), with -0.0
    apart from 0.0 (in a column and between two columns that compare equal), nan, inf, a float32 and an
    integer column, and CSV quoting of a header that needs it."""
    import csv
    import io
    sc = _scenario()
    t = np.arange(0.0, sc.duration + H / 2, H)
    rng = np.random.default_rng(5)
    specials = np.array([0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, 5e-324, 0.1 + 0.2])
    few = specials[np.arange(len(t)) % len(specials)]             # 8 distinct bit patterns: formatted once each
    signals = {"depth": rng.normal(50.0, 3.0, len(t)) * FT, "pitch": few,
               "cycles": np.arange(len(t), dtype=np.int64) % 3 * 11_111, "stern_plane": rng.random(len(t),
               dtype=np.float32), "wave,elevation": np.where(t > 100.0, -0.0, 0.0)}
    signals["depth_again"] = signals["depth"].copy()                       # the same bits: its texts shared
    signals["zero"], signals["minus_zero"] = np.zeros(len(t)), np.full(len(t), -0.0)   # equal, not the same bits
    r = _result(sc, signals)
    rows = list(csv.reader(io.StringIO(csv_text(r, thesis_units=False))))
    assert rows[0] == ["time", *(f"plant.{name}" for name in signals)]
    assert len(rows) == len(t) + 2
    for i, row in enumerate(rows[2:]):
        assert row == [csv_cell(float(t[i])), *(csv_cell(float(v[i])) for v in signals.values())]
    assert {row[2] for row in rows[2:]} == {"0.0", "-0.0", "nan", "inf", "-inf", "1e-300", "5e-324",
                                             "0.30000000000000004"}
    assert {row[-2] for row in rows[2:]} == {"0.0"} and {row[-1] for row in rows[2:]} == {"-0.0"}


def test_a_window_after_the_run_gives_n_a_not_nan():
    sc = dataclasses.replace(_scenario(), settling_allowance=500.0)   # window from 580 s, run 200 s
    s = summarize(_result(sc, {"depth": np.full(401, 50.0 * FT)}))
    assert s.depth_rms_error_ft is None and s.stern_rate_rms_degps is None and s.broach_s is not None
    text = "\n".join(s.lines())
    assert "after the end of the run" in text and "RMS depth / pitch error n/a / n/a" in text
    assert "nan" not in text.lower()


def test_without_a_delivered_order_there_is_no_depth_error_and_without_a_sail_no_broaching():
    sc = _scenario()
    r = _result(sc, {"depth": np.full(401, 50.0 * FT), "pitch": np.zeros(401)})
    cmap = default_map()
    r.cmap = dataclasses.replace(cmap, commands={**cmap.commands, "ordered_depth": None},
                                 options={**cmap.options, "initial_depth": None})   # not our plant
    s = summarize(r)
    assert s.depth_rms_error_ft is None and s.pitch_rms_error_deg == pytest.approx(1.0)
    assert s.broach_s is None and s.least_submergence_ft is None
    assert "broaching               n/a" in "\n".join(s.lines())
