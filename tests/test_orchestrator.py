"""The master with real FMUs: our plant with a float64 LQR controller FMU of other variable names (through a
map file), Jacobi and Gauss-Seidel, commands at their times, CSV and plots, and clear failures."""

import csv
import math

import numpy as np
import pytest

from orchestrator.connections import MapError, load_map
from orchestrator.fmu_instance import FmuCallError
from orchestrator.master import Ordering, run
from orchestrator.report import summarize, write_csv, write_plots
from fmu_common.units import FT
from orchestrator.scenario import load_scenario, parse_toml

SHORT = """
[scenario]
name = "short-depth"
description = "20 ft down at 10 s"
duration_s = 60.0
sample_period_s = 0.5
[initial]
depth_ft = 100.0
speed_ftps = 25.34
[[change]]
time_s = 10.0
ordered_depth_ft = 120.0
[[change]]
time_s = 12.25
rudder_deg = 5.0
"""


@pytest.fixture(scope="module")
def depth_change(plant_fmu, float_lqr_fmu, float_lqr_map):
    return run(load_scenario("thesis-depth-60ft"), plant_fmu, float_lqr_fmu, load_map(float_lqr_map))


def test_swapped_controller_reaches_the_new_depth_within_the_plane_limits(depth_change):
    r = depth_change
    depth_ft = r["plant.depth"] / FT
    assert np.all(np.abs(depth_ft[r.time < 100.0] - 100.0) < 1e-3)     # held before the order
    assert abs(depth_ft[-1] - 160.0) < 1.0                              # there at 400 s
    assert np.max(np.abs(r["plant.stern_plane"])) <= math.radians(36.0) + 1e-12
    assert np.max(np.abs(r["plant.bow_plane"])) <= math.radians(36.0) + 1e-12
    s = summarize(r)
    assert s.depth_step_ft == pytest.approx(60.0)
    assert s.overshoot_ft < 3.0
    assert 0 < s.settling_time_s < 250.0


def test_communication_points_are_n_times_h(depth_change):
    t = depth_change.time
    assert t[0] == 0.0 and t[-1] == 400.0
    assert np.array_equal(t, np.arange(801) * 0.5)


def test_commands_arrive_at_the_first_point_at_or_after_their_time(plant_fmu, float_lqr_fmu, float_lqr_map):
    r = run(parse_toml(SHORT, "short.toml"), plant_fmu, float_lqr_fmu, load_map(float_lqr_map))
    rudder = r["plant.rudder"]
    # ordered at 12.25 s -> delivered at 12.5 s; the 5 deg/s rudder has moved by 13 s
    assert np.all(rudder[r.time <= 12.5] == 0.0)
    assert rudder[r.time == 13.0][0] > 0.0
    # the depth order (10 s) changes the controller's output during the step from 10 s
    ds = r["controller.delta_s"]
    assert np.all(ds[r.time <= 10.0] == 0.0) and ds[r.time == 10.5][0] != 0.0


def test_jacobi_delays_the_orders_by_one_sample(plant_fmu, float_lqr_fmu, float_lqr_map):
    sc = parse_toml(SHORT, "short.toml")
    cmap = load_map(float_lqr_map)
    gs = run(sc, plant_fmu, float_lqr_fmu, cmap, Ordering.GAUSS_SEIDEL)
    ja = run(sc, plant_fmu, float_lqr_fmu, cmap, Ordering.JACOBI)
    # Gauss-Seidel: the plane starts moving in the step the order is computed; Jacobi one step later
    first_gs = np.argmax(np.abs(gs["plant.stern_plane"]) > 0)
    first_ja = np.argmax(np.abs(ja["plant.stern_plane"]) > 0)
    assert first_ja == first_gs + 1
    assert not np.allclose(gs["plant.depth"], ja["plant.depth"])
    assert abs(gs["plant.depth"][-1] - ja["plant.depth"][-1]) < 0.5  # but both do the same manoeuvre


def test_csv_has_units_row_and_thesis_columns_and_plots_are_written(depth_change, tmp_path):
    path = write_csv(depth_change, tmp_path / "run.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    header, units = rows[0], rows[1]
    assert header[0] == "time" and units[0] == "s"
    i = header.index("plant.depth")
    j = header.index("plant.depth[ft]")
    assert units[i] == "m" and units[j] == "ft"
    assert float(rows[-1][j]) == pytest.approx(float(rows[-1][i]) / FT)
    assert len(rows) == 2 + 801
    assert not list(tmp_path.glob(".run.csv.*"))   # no temporary file left
    pngs = write_plots(depth_change, tmp_path)
    assert len(pngs) == 6 and all(p.stat().st_size > 10_000 for p in pngs)


def test_default_map_against_a_controller_of_other_names_says_what_to_do(plant_fmu, float_lqr_fmu):
    with pytest.raises(MapError, match="no output of one FMU has the name of an input"):
        run(parse_toml(SHORT, "short.toml"), plant_fmu, float_lqr_fmu)


def test_map_naming_a_missing_variable_is_refused(plant_fmu, float_lqr_fmu, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[connections]\n"controller.z_measured" = "plant.depht"\n')
    with pytest.raises(MapError, match=r"plant FMU has no variable 'depht'"):
        run(parse_toml(SHORT, "short.toml"), plant_fmu, float_lqr_fmu, load_map(bad))


def test_an_fmu_failure_names_the_fmu_the_call_and_the_time(plant_fmu, float_lqr_fmu, float_lqr_map):
    sc = parse_toml(SHORT.replace('depth_ft = 100.0', 'depth_ft = 100.0') +
                    '\n[plant]\nvehicle = "no-such-boat"\n', "short.toml")
    with pytest.raises(FmuCallError, match=r"plant: doStep at t = 0 s failed.*no-such-boat"):
        run(sc, plant_fmu, float_lqr_fmu, load_map(float_lqr_map))


def test_cli_list_and_help(capsys):
    from orchestrator.__main__ import main
    assert main(["list"]) == 0
    assert "thesis-depth-60ft" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "--help"])
    assert exit_info.value.code == 0
    assert "--controller" in capsys.readouterr().out


def test_cli_run_writes_csv_and_plots(plant_fmu, float_lqr_fmu, float_lqr_map, tmp_path, capsys):
    from orchestrator.__main__ import main
    code = main(["run", "thesis-turn", "--plant", str(plant_fmu), "--controller", str(float_lqr_fmu),
                 "--map", str(float_lqr_map), "--out", str(tmp_path), "--duration", "100"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert (tmp_path / "thesis-turn.csv").is_file()
    assert "settling time" in out and "largest |pitch|" in out


def test_cli_bad_scenario_exits_2_with_a_message(capsys, tmp_path):
    from orchestrator.__main__ import main
    assert main(["run", "no-such-run", "--out", str(tmp_path)]) == 2
    assert "no bundled scenario" in capsys.readouterr().err
