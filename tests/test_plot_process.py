"""report.PlotProcess: a run's PNGs drawn in two forked processes write the same files as write_plots in
this one; a drawing error reaches the caller; leaving the block early leaves no drawing process and no
file written after it. write_plots' shares, and the overview made from the five thesis plots' pixels."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from PIL import Image

from fmu_common.units import DEG, FT
from orchestrator.connections import default_map
from orchestrator.master import Ordering, Result
from orchestrator.report import THESIS_PLOTS, PlotProcess, write_plots
from orchestrator.report.plots import OVERVIEW_LOAD
from orchestrator.scenario import parse_toml

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="PlotProcess draws here without os.fork")


def _result(duration: float = 400.0) -> Result:
    """A hand-made run with every plotted role: the plotting machinery is under test, not the FMUs."""
    sc = parse_toml(f"""
[scenario]
name = "hand-made"
duration_s = {duration}
sample_period_s = 0.5
[initial]
depth_ft = 100.0
[[change]]
time_s = 100.0
ordered_depth_ft = 160.0
""", "hand-made.toml")
    t = np.arange(0.0, duration + 0.25, 0.5)
    rng = np.random.default_rng(3)
    signals = {"plant.depth": (100.0 + 60.0 / (1.0 + np.exp(-(t - 150.0) / 15.0))) * FT,
               "plant.pitch": 2.0 * DEG * np.exp(-((t - 140.0) / 30.0) ** 2),
               "plant.speed": np.full(len(t), 25.34 * FT),
               "plant.stern_plane": rng.normal(0.0, 5.0, len(t)) * DEG,
               "plant.bow_plane": np.clip(rng.normal(0.0, 15.0, len(t)), -35.5, 35.5) * DEG}
    roles = {name.split(".")[1]: name for name in signals}
    return Result(t, signals, {"plant.depth": "m", "plant.pitch": "rad", "plant.speed": "m/s",
                               "plant.stern_plane": "rad", "plant.bow_plane": "rad"},
                  sc, Ordering.GAUSS_SEIDEL, roles, default_map())


def test_two_drawing_processes_write_the_files_write_plots_writes(tmp_path):
    r = _result()
    here = write_plots(r, tmp_path / "here")
    with PlotProcess() as plots:
        plots.start(r, tmp_path / "beside")
        beside = plots.wait()
    assert [p.name for p in beside] == [p.name for p in here] and len(here) == 6
    for a, b in zip(here, beside):
        assert a.read_bytes() == b.read_bytes(), a.name   # Agg draws the same figure to the same bytes
    assert sorted(p.name for p in (tmp_path / "beside").iterdir()) == sorted(p.name for p in here)


def test_the_shares_draw_each_figure_once_and_leave_the_overview_to_the_caller(tmp_path):
    n = 3
    r = _result(100.0)
    names = []
    for k in range(n):
        paths = write_plots(r, tmp_path / str(k), (k, n))
        names += [p.name for p in (tmp_path / str(k)).iterdir()]
    overview = paths[len(THESIS_PLOTS)]
    assert overview.name == "hand-made_overview.png" and overview.name not in names
    assert sorted(names) == sorted(p.name for p in paths if p != overview)   # every other PNG, none twice
    # by axes, share 0 starting with the overview's load (OVERVIEW_LOAD, under one axes): the one-axes plots
    # 1, 2, 2
    assert 0 < OVERVIEW_LOAD < 1
    assert [len(list((tmp_path / str(k)).iterdir())) for k in range(n)] == [1, 2, 2]


def test_the_overview_is_the_five_thesis_plots_as_drawn_under_the_runs_title(tmp_path):
    paths = write_plots(_result(100.0), tmp_path)
    with Image.open(paths[len(THESIS_PLOTS)]) as png:
        overview = np.asarray(png)
    panels = []
    for path in paths[:len(THESIS_PLOTS)]:
        with Image.open(path) as png:
            rgba = np.asarray(png)
        assert rgba.shape == (360, 630, 4) and rgba[..., 3].min() == 255   # opaque: RGB loses nothing
        panels.append(rgba[..., :3])
    title = overview.shape[0] - 5 * 360
    assert overview.shape[1:] == (630, 3) and title > 0
    assert np.array_equal(overview[title:], np.vstack(panels))   # pixel for pixel, in the thesis's order
    assert overview[:title].min() < 100   # the strip above holds dark text (the run's name and description)


def test_a_drawing_error_is_raised_in_the_caller_as_itself(tmp_path):
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    with PlotProcess() as plots:
        plots.start(_result(100.0), blocked / "out")
        with pytest.raises(OSError) as caught:
            plots.wait()
    assert any("in the plotting process" in note for note in caught.value.__notes__)


def test_leaving_the_block_before_wait_kills_the_drawing_and_nothing_is_written_after(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        with PlotProcess() as plots:
            pid = plots._pid
            plots.start(_result(), out)
            time.sleep(0.3)   # the processes are importing matplotlib or drawing
            raise KeyboardInterrupt
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)     # no process left in the drawing processes' group
    written = sorted(out.iterdir()) if out.exists() else []
    time.sleep(0.5)
    assert (sorted(out.iterdir()) if out.exists() else []) == written


def test_a_process_never_given_a_result_ends_with_the_block():
    with PlotProcess() as plots:
        pid = plots._pid
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)


def test_a_result_that_cannot_travel_is_refused_at_start_not_waited_for(tmp_path):
    r = _result(100.0)
    r.units = {**r.units, "plant.depth": lambda: "m"}   # a lambda does not pickle
    with PlotProcess() as plots:
        with pytest.raises(Exception, match="pickle"):
            plots.start(r, tmp_path)


def test_without_fork_the_pngs_are_drawn_in_this_process(tmp_path, monkeypatch):
    monkeypatch.delattr(os, "fork")
    r = _result(100.0)
    with PlotProcess() as plots:
        assert plots._pid is None
        plots.start(r, tmp_path)
        assert not list(tmp_path.iterdir())   # drawn at wait(), here
        paths = plots.wait()
    assert len(paths) == 6 and all(p.is_file() for p in paths)


def test_close_inside_the_block_ends_the_drawing_and_leaving_after_it_is_harmless(tmp_path):
    with PlotProcess() as plots:
        pid = plots._pid
        plots.start(_result(), tmp_path / "out")
        plots.close()
        with pytest.raises(ProcessLookupError):
            os.killpg(pid, 0)   # ended and reaped before the block is left
        plots.close()           # a second close, then the block's exit: nothing left to end
