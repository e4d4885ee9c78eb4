"""The trim system's measures and tank figure (orchestrator/report/, issue 20) on hand-made runs: trailing
means, "within for good", water pumped, steady plane angles, final depth error, the _tanks.png's place."""

from __future__ import annotations

import numpy as np
import pytest

from fmu_common.units import DEG, FT, LB
from orchestrator.connections import default_map
from orchestrator.master import Ordering, Result
from orchestrator.report import summarize
from orchestrator.report.measures import PLANE_MEAN_WINDOW_S, time_within_for_good, trailing_mean
from orchestrator.report.plots import write_plots
from orchestrator.scenario import parse_toml

H = 0.5  # s


def test_a_trailing_mean_averages_the_last_window_and_less_at_the_start():
    t = np.arange(0.0, 10.0 + H / 2, H)
    x = t.copy()
    m = trailing_mean(t, x, 2.0)              # samples in (t - 2 s, t]: four of them once there are four
    assert m[0] == 0.0 and m[1] == 0.25 and m[3] == pytest.approx(0.75)
    assert m[-1] == pytest.approx(np.mean([8.5, 9.0, 9.5, 10.0]))


def test_within_for_good_is_the_time_after_the_last_sample_outside():
    t = np.arange(0.0, 5.0, 1.0)
    assert time_within_for_good(t, np.array([False, True, False, True, True])) == 3.0
    assert time_within_for_good(t, np.ones(5, bool)) == 0.0
    assert time_within_for_good(t, np.array([True, True, True, True, False])) is None


def _run(trim: bool, excess: bool) -> Result:
    sc = parse_toml(f"""
[scenario]
name = "hand-trim"
duration_s = 600.0
sample_period_s = 0.5
trim_control = {str(trim).lower()}
[initial]
depth_ft = 160.0
excess_weight_lb = {100000.0 if excess else 0.0}
""", "hand-trim.toml")
    t = np.arange(0.0, sc.duration + H / 2, H)
    # the bow plane holds 3 deg until 300 s, then 0.5 deg; it dithers +-4 deg sample by sample about that
    dither = np.where(np.arange(len(t)) % 2 == 0, 4.0, -4.0) * DEG
    bow = np.where(t < 300.0, 3.0, 0.5) * DEG + dither
    stern = np.full_like(t, -0.2 * DEG)
    aux = 70000.0 - 50.0 * np.minimum(t, 400.0) + 10.0 * np.clip(t - 500.0, 0.0, None)   # out 20 t, back 1 t
    fwd = 35000.0 - 20.0 * np.minimum(t, 100.0)                                           # 2 t moved aft
    signals = {"plant.depth": 160.0 * FT + np.where(t < 590.0, 0.5, -0.25) * FT, "plant.stern_plane": stern,
               "plant.bow_plane": bow, "plant.auxiliary_tank": aux, "plant.forward_trim_tank": fwd,
               "plant.after_trim_tank": 70000.0 - fwd}
    roles = {"depth": "plant.depth", "stern_plane": "plant.stern_plane", "bow_plane": "plant.bow_plane"}
    return Result(t, signals, {c: "" for c in signals}, sc, Ordering.GAUSS_SEIDEL, roles, default_map())


def test_the_summary_measures_the_trim_of_a_hand_made_run():
    s = summarize(_run(trim=True, excess=True))
    # the bow's minute mean (120 samples, the dither cancels) is 0.5 + 2.5 f deg, f the share of its samples
    # from before 300 s: within 1 deg for f <= 0.2, 24 samples, once its first sample t - 59.5 s >= 288 s
    assert PLANE_MEAN_WINDOW_S == 60.0
    assert s.planes_trimmed_time_s == pytest.approx(288.0 + 59.5)
    assert s.steady_bow_deg == pytest.approx(0.5, abs=1e-9) and s.steady_stern_deg == pytest.approx(-0.2)
    assert s.auxiliary_pumped_kg == pytest.approx(20000.0 + 1000.0)
    assert s.trim_pumped_kg == pytest.approx(2000.0)
    assert s.final_depth_error_ft == pytest.approx(-0.25)
    text = "\n".join(s.lines())
    assert f"auxiliary 21,000 kg ({21000.0 / LB:,.0f} lb)" in text and "planes trimmed          347.5 s" in text


def test_a_run_neither_out_of_trim_nor_trimming_has_no_trim_measures_and_no_tank_figure(tmp_path):
    s = summarize(_run(trim=False, excess=False))
    assert s.planes_trimmed_time_s is s.steady_bow_deg is s.trim_pumped_kg is None
    assert "water pumped" not in "\n".join(s.lines())
    paths = write_plots(_run(trim=False, excess=False), tmp_path, share=(0, 1))
    assert not any(p.name.endswith("_tanks.png") for p in paths)


def test_an_out_of_trim_run_draws_the_tank_figure(tmp_path):
    paths = write_plots(_run(trim=False, excess=True), tmp_path, share=(0, 1))
    tanks = tmp_path / "hand-trim_tanks.png"
    assert tanks in paths and tanks.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summarize(_run(trim=False, excess=True)).planes_trimmed_time_s is not None
