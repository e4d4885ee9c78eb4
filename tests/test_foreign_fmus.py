"""FMUs that are not ours in the loop: a plant and a controller with no variable name in common
with ours, run through map files in both directions, and what a user gets wrong in a map: a misspelled
name, a unit mismatch, an input left unconnected. Plus what the report says: signals found through the
map, "n/a" for what a partner cannot provide, "not settled within the run", and plots a user can read."""

import csv
import math
import re

import numpy as np
import pytest
from fmpy import read_model_description

from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.units import DEG, FT
from orchestrator.__main__ import main
from orchestrator.connections import DEFAULT_COMMANDS, MapError, check_inputs, default_map, load_map, resolve
from orchestrator.master import run
from orchestrator.report import compare_lines, summarize, thesis_figures
from orchestrator.scenario import load_scenario
from plant_fmu.variables import PLANT_VARIABLES

OUR_NAMES = {v.name for v in PLANT_VARIABLES + CONTROLLER_VARIABLES}
SHORT = "150"   # s of the thesis depth change (order at 100 s): enough to see the dive start


@pytest.fixture(scope="module")
def controller_8080(fmu_dir):
    return fmu_dir / "Controller8080.fmu"


@pytest.fixture(scope="module")
def ours_60ft(plant_fmu, controller_8080):
    return run(load_scenario("thesis-depth-60ft"), plant_fmu, controller_8080)


@pytest.fixture(scope="module")
def ours_unconstrained(plant_fmu, controller_8080):
    return run(load_scenario("thesis-depth-60ft-unconstrained"), plant_fmu, controller_8080)


def _variables(plant, controller):
    return {"plant": {v.name: v for v in read_model_description(str(plant)).modelVariables},
            "controller": {v.name: v for v in read_model_description(str(controller)).modelVariables}}


def _edited(src, tmp_path, old, new, name="map.toml"):
    """A copy of map `src` with one piece of text replaced (asserted present, so the test cannot pass by
    editing nothing)."""
    text = src.read_text()
    assert old in text, old
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def _csv(path):
    with path.open() as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1], rows[2:]


# ---------------------------------------------------------------- the partner FMUs themselves
@pytest.mark.parametrize("which", ["foreign_plant_fmu", "foreign_controller_fmu"])
def test_the_partner_fmus_share_no_variable_name_with_ours(which, request):
    names = {v.name for v in read_model_description(str(request.getfixturevalue(which))).modelVariables}
    assert names and not names & OUR_NAMES


def test_the_partner_plant_declares_no_units(foreign_plant_fmu):
    reals = [v for v in read_model_description(str(foreign_plant_fmu)).modelVariables if v.type == "Real"]
    assert reals and all(not v.unit for v in reals)


# ---------------------------------------------------------------- item 1 and 4: both directions run
def test_partner_plant_with_our_8080_runs_a_thesis_scenario_to_the_end(
        foreign_plant_fmu, foreign_plant_map, controller_8080, tmp_path, capsys):
    code = main(["run", "thesis-depth-60ft", "--plant", str(foreign_plant_fmu), "--controller",
                 str(controller_8080), "--map", str(foreign_plant_map), "--out", str(tmp_path),
                 "--duration", SHORT])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert err == ""                               # the map states every unit: nothing to warn about
    assert "nan" not in out and "depth step              60.00 ft" in out
    header, units, rows = _csv(tmp_path / "thesis-depth-60ft.csv")
    z, z_ft, depth_ft = header.index("plant.z"), header.index("plant.z[ft]"), header.index("depth[ft]")
    assert units[z] == "m" and units[z_ft] == "ft" == units[depth_ft]   # units from the map's [units]
    assert float(rows[-1][depth_ft]) == pytest.approx(float(rows[-1][z]) / FT)
    bow = header.index("bow_plane[deg]")
    assert float(rows[-1][bow]) == pytest.approx(float(rows[-1][header.index("plant.fin_bow_angle")]) / DEG)
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == sorted(f"thesis-depth-60ft_{n}.png" for n in
                          ("1_stern_plane", "2_bow_plane", "3_depth", "4_pitch", "5_speed", "overview"))


def test_the_partner_plant_is_our_model_so_the_report_is_ours(
        foreign_plant_fmu, foreign_plant_map, plant_fmu, controller_8080):
    """Same physics, same 8080: if the map's roles pick the right signals, every figure of merit agrees."""
    scenario = load_scenario("thesis-depth-60ft", float(SHORT))
    theirs = run(scenario, foreign_plant_fmu, controller_8080, load_map(foreign_plant_map))
    ours = run(scenario, plant_fmu, controller_8080)
    assert np.array_equal(theirs["plant.z"], ours["plant.depth"])
    assert theirs.roles["bow_plane"] == "plant.fin_bow_angle" and theirs.roles["depth"] == "plant.z"
    assert summarize(theirs) == summarize(ours)


def test_our_plant_with_a_partner_controller_runs_and_says_n_a_for_what_it_cannot_provide(
        plant_fmu, foreign_controller_fmu, foreign_controller_map, tmp_path, capsys):
    code = main(["run", "thesis-depth-60ft", "--plant", str(plant_fmu), "--controller",
                 str(foreign_controller_fmu), "--map", str(foreign_controller_map), "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "nan" not in out.lower()
    for label in ("controller busy", "overruns", "longest control pass"):
        line = next(line for line in out.splitlines() if line.strip().startswith(label))
        assert "n/a" in line and not re.search(r"\d", line), line
    header, units, rows = _csv(tmp_path / "thesis-depth-60ft.csv")
    for column in ("compute_time[ms]", "overrun[1]", "cycles[T-states]"):
        i = header.index(column)
        assert {row[i] for row in rows} == {""}, column   # no value: an empty cell
    assert not any("nan" in cell.lower() for row in rows for cell in row)
    assert len(list(tmp_path.glob("*.png"))) == 6


def test_with_a_partner_controller_the_signal_roles_come_from_the_connections(
        plant_fmu, foreign_controller_fmu, foreign_controller_map):
    r = run(load_scenario("thesis-depth-60ft"), plant_fmu, foreign_controller_fmu, load_map(foreign_controller_map))
    assert r.roles["stern_plane_order"] == "controller.fin_s"     # feeds our plant's stern_plane_order
    assert r.roles["depth"] == "plant.depth"                      # our plant's own name
    assert not {"compute_time", "overrun", "cycles"} & set(r.roles)
    s = summarize(r)
    assert s.busy_fraction is None and s.overruns is None and s.max_cycles is None
    assert s.settling_time_s is not None and s.overshoot_ft < 3.0   # the float64 LQR does the dive


def test_compare_table_with_a_partner_controller_says_n_a(plant_fmu, foreign_controller_fmu,
                                                          foreign_controller_map, tmp_path, capsys):
    code = main(["compare", "thesis-depth-60ft", "thesis-depth-60ft-slow-planes", "--plant", str(plant_fmu),
                 "--controller", str(foreign_controller_fmu), "--map", str(foreign_controller_map),
                 "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "nan" not in out.lower()
    for label in ("controller busy, mean", "overruns", "longest pass (T-states)"):
        cells = next(line for line in out.splitlines() if line.startswith(label))[28:].split()
        assert cells == ["n/a", "n/a"], label


def test_a_scenario_parameter_the_partner_fmu_lacks_is_bad_input(plant_fmu, foreign_controller_fmu,
                                                                 foreign_controller_map, tmp_path, capsys):
    """full-depth-60ft sets our controller's `gains`: with another controller that is exit 2, named."""
    code = main(["run", "full-depth-60ft", "--plant", str(plant_fmu), "--controller", str(foreign_controller_fmu),
                 "--map", str(foreign_controller_map), "--out", str(tmp_path), "--duration", "10"])
    assert code == 2
    assert re.search(r"full-depth-60ft\.toml: \[controller\] gains: the controller FMU "
                     r"has no parameter 'gains'", capsys.readouterr().err)


def test_a_plant_without_actual_plane_angles_is_reported_with_the_orders(
        foreign_plant_fmu, foreign_plant_map, controller_8080, tmp_path):
    cmap = load_map(_edited(foreign_plant_map, tmp_path, 'bow_plane = "plant.fin_bow_angle"', 'bow_plane = ""'))
    r = run(load_scenario("thesis-depth-60ft", float(SHORT)), foreign_plant_fmu, controller_8080, cmap)
    assert "bow_plane" not in r.roles
    s = summarize(r)
    assert s.bow_is_order and not s.stern_is_order
    assert s.max_abs_bow_deg == pytest.approx(float(np.max(np.abs(r["controller.bow_plane_order"]))) / DEG)
    assert "(order)" in next(line for line in s.lines() if "bow plane" in line)
    ax = thesis_figures(r)[1][1].axes[0]
    assert "order" in ax.lines[0].get_label() and "order" in ax.get_ylabel()


def test_a_map_that_leaves_no_depth_signal_is_refused(foreign_plant_fmu, foreign_plant_map, controller_8080,
                                                      tmp_path):
    cmap = load_map(_edited(foreign_plant_map, tmp_path, "[signals]\n", '[signals]\ndepth = ""\n'))
    with pytest.raises(MapError, match=r"no output is known to be the depth.*\[signals\] depth"):
        run(load_scenario("thesis-depth-60ft", 10.0), foreign_plant_fmu, controller_8080, cmap)


def test_a_misspelled_signal_role_is_refused_with_a_suggestion(foreign_plant_map, tmp_path):
    path = _edited(foreign_plant_map, tmp_path, "bow_plane = ", "bow_plan = ")
    with pytest.raises(MapError, match=r"\[signals\] bow_plan: unknown name; did you mean 'bow_plane'"):
        load_map(path)


# ---------------------------------------------------------------- item 2: no input left silently
@pytest.mark.parametrize("line, named", [
    ('"plant.bow_plane_order" = "controller.bow_plane_order"\n', "plant.bow_plane_order"),
    ('"controller.depth" = "plant.depth"\n', "controller.depth"),
])
def test_an_unconnected_input_of_our_pair_is_refused(line, named, plant_fmu, controller_8080, tmp_path):
    full = ('[connections]\n"controller.depth" = "plant.depth"\n"controller.pitch" = "plant.pitch"\n'
            '"controller.speed" = "plant.speed"\n"plant.stern_plane_order" = "controller.stern_plane_order"\n'
            '"plant.bow_plane_order" = "controller.bow_plane_order"\n')
    assert line in full
    path = tmp_path / "map.toml"
    path.write_text(full.replace(line, ""))
    with pytest.raises(MapError, match=rf"{path}: input connected to nothing.*: {re.escape(named)} \(") as info:
        run(load_scenario("thesis-depth-60ft", 10.0), plant_fmu, controller_8080, load_map(path))
    assert "[hold]" in str(info.value)
    path.write_text(full)   # the complete map runs
    assert run(load_scenario("thesis-depth-60ft", 10.0), plant_fmu, controller_8080, load_map(path))


def test_our_default_pair_leaves_no_input_uncovered_and_each_command_is_needed(plant_fmu, controller_8080):
    variables = _variables(plant_fmu, controller_8080)
    cmap = default_map()
    check_inputs(cmap, variables, resolve(cmap, variables), set())   # no map: every input covered
    for key, target in DEFAULT_COMMANDS.items():
        cmap = default_map()
        cmap.commands[key] = None
        with pytest.raises(MapError, match=rf"input connected to nothing.*{re.escape(target)}"):
            check_inputs(cmap, variables, resolve(cmap, variables), set())


def test_a_held_input_gets_its_value(foreign_plant_fmu, foreign_plant_map, controller_8080, tmp_path):
    path = _edited(foreign_plant_map, tmp_path, 'rudder = "plant.rudder_cmd"',
                   'rudder = ""\n[hold]\n"plant.rudder_cmd" = 0.05')
    r = run(load_scenario("thesis-depth-60ft", 20.0), foreign_plant_fmu, controller_8080, load_map(path))
    # rad, held from t = 0; the actuator stops short of an order by less than its 0.5 deg dead zone
    assert 0.05 - math.radians(0.5) - 1e-12 <= r["plant.rudder_angle"][-1] <= 0.05
    bare = _edited(foreign_plant_map, tmp_path, 'rudder = "plant.rudder_cmd"', 'rudder = ""', "bare.toml")
    with pytest.raises(MapError, match=r"input connected to nothing.*plant\.rudder_cmd"):
        run(load_scenario("thesis-depth-60ft", 20.0), foreign_plant_fmu, controller_8080, load_map(bare))


@pytest.mark.parametrize("hold, problem", [
    ('"plant.fin_bow_cmd" = 0.0', r"\[hold\] plant\.fin_bow_cmd: is connected \(from controller\.bow_plane_order\)"),
    ('"plant.prop_speed_cmd" = 7.0', r"\[hold\] plant\.prop_speed_cmd: a scenario command sets it"),
    ('"plant.z_start" = 30.0', r"\[hold\] plant\.z_start: is a parameter, not an input"),
    ('"plant.rudder_cmd" = true', r"\[hold\] plant\.rudder_cmd = True: plant\.rudder_cmd is a Real"),
])
def test_a_hold_that_contradicts_the_map_is_refused(hold, problem, foreign_plant_fmu, foreign_plant_map,
                                                   controller_8080, tmp_path):
    path = _edited(foreign_plant_map, tmp_path, 'rudder = "plant.rudder_cmd"', f'rudder = ""\n[hold]\n{hold}')
    with pytest.raises(MapError, match=problem):
        run(load_scenario("thesis-depth-60ft", 10.0), foreign_plant_fmu, controller_8080, load_map(path))


# ---------------------------------------------------------------- item 3: units
def test_a_unit_the_map_states_is_checked_against_the_other_side(foreign_plant_fmu, foreign_plant_map,
                                                                 controller_8080, tmp_path):
    path = _edited(foreign_plant_map, tmp_path, '"plant.z" = "m"', '"plant.z" = "ft"')
    with pytest.raises(MapError, match=r"plant\.z -> controller\.depth: unit mismatch, plant\.z is in 'ft' but "
                                       r"controller\.depth is in 'm'"):
        run(load_scenario("thesis-depth-60ft", 10.0), foreign_plant_fmu, controller_8080, load_map(path))


def test_a_stated_unit_that_contradicts_the_fmu_is_refused(plant_fmu, controller_8080, tmp_path):
    path = tmp_path / "map.toml"
    path.write_text('[units]\n"plant.depth" = "ft"\n')
    with pytest.raises(MapError, match=r"\[units\] plant\.depth = 'ft', but the plant FMU declares plant\.depth "
                                       r"in 'm'"):
        run(load_scenario("thesis-depth-60ft", 10.0), plant_fmu, controller_8080, load_map(path))


def test_a_unit_on_one_side_only_is_warned_about_one_line_per_variable(
        foreign_plant_fmu, foreign_plant_map, controller_8080, tmp_path, capsys):
    text = foreign_plant_map.read_text()
    start, end = text.index("[units]"), text.index("[limits]")
    path = tmp_path / "no-units.toml"
    path.write_text(text[:start] + text[end:])
    r = run(load_scenario("thesis-depth-60ft", 10.0), foreign_plant_fmu, controller_8080, load_map(path))
    lines = capsys.readouterr().err.splitlines()
    assert all(line.startswith("orchestrator: warning: ") for line in lines)
    named = {re.search(r": (plant\.\w+) declares no unit", line).group(1) for line in lines}
    assert len(lines) == len(named) == 7
    assert named == {"plant.z", "plant.theta", "plant.u_fwd", "plant.fin_stern_cmd", "plant.fin_bow_cmd",
                     "plant.fin_stern_angle", "plant.fin_bow_angle"}
    assert r.units["plant.z"] == "m" and r.units["plant.fin_bow_angle"] == "rad"   # roles are SI
    assert r.units["plant.psi"] == ""                                               # nothing known


def test_our_own_pair_runs_without_warnings(plant_fmu, controller_8080, capsys):
    run(load_scenario("thesis-depth-60ft", 10.0), plant_fmu, controller_8080)
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------- item 4: wrong maps on the command line
@pytest.mark.parametrize("old, new, named", [
    ('"controller.depth" = "plant.z"', '"controller.depth" = "plant.zz"', r"plant FMU has no variable 'zz'; did "
                                                                          r"you mean 'z'"),
    ('"plant.theta" = "rad"', '"plant.theta" = "deg"', r"plant\.theta is in 'deg' but controller\.pitch is in "
                                                      r"'rad'"),
    ('"controller.speed" = "plant.u_fwd"\n', "", r"input connected to nothing.*: controller\.speed \(m/s\)"),
])
def test_cli_refuses_a_wrong_map_with_exit_2_naming_the_variable(
        old, new, named, foreign_plant_fmu, foreign_plant_map, controller_8080, tmp_path, capsys):
    path = _edited(foreign_plant_map, tmp_path, old, new)
    code = main(["run", "thesis-depth-60ft", "--plant", str(foreign_plant_fmu), "--controller", str(controller_8080),
                 "--map", str(path), "--out", str(tmp_path / "out"), "--duration", "10"])
    err = capsys.readouterr().err
    assert code == 2
    assert re.search(named, err), err
    assert str(path) in err
    assert not (tmp_path / "out").exists()   # refused before anything ran


# ---------------------------------------------------------------- item 5: what the plots and summary say
def test_each_plot_carries_its_own_thesis_figure_number(ours_60ft):
    figures = thesis_figures(ours_60ft)
    assert [stem.split("_", 2)[-1] for stem, _ in figures] == ["stern_plane", "bow_plane", "depth", "pitch", "speed"]
    for n, (_, fig) in enumerate(figures, start=1):
        title = fig.axes[0].get_title()
        assert title.startswith(f"Fig. 10.{n} ") and "10.1-10.5" not in title


def test_the_depth_plot_shows_the_ordered_depth(ours_60ft):
    ax = thesis_figures(ours_60ft)[2][1].axes[0]
    ordered = next(line for line in ax.lines if line.get_label() == "ordered depth")
    t, z = ordered.get_xdata(), ordered.get_ydata()
    assert np.all(z[t < 100.0] == pytest.approx(100.0)) and np.all(z[t >= 100.0] == pytest.approx(160.0))  # ft


def _limit_lines(fig):
    """The y values (deg) of the horizontal plane-limit lines of a figure."""
    return sorted(round(float(line.get_ydata()[0]), 6) for line in fig.axes[0].lines
                  if line.get_gid() == "plane limit")


def test_the_plane_plots_show_the_limits_only_when_they_are_on(ours_60ft, ours_unconstrained):
    for _, fig in thesis_figures(ours_60ft)[:2]:
        assert _limit_lines(fig) == [-36.0, 36.0]            # deg, hypothetical-sub's PLGEN limit
    for _, fig in thesis_figures(ours_unconstrained)[:2]:
        assert _limit_lines(fig) == []


def test_a_partner_plant_shows_the_limit_its_map_gives(foreign_plant_fmu, foreign_plant_map, controller_8080):
    r = run(load_scenario("thesis-depth-60ft", float(SHORT)), foreign_plant_fmu, controller_8080,
            load_map(foreign_plant_map))
    assert _limit_lines(thesis_figures(r)[1][1]) == [-36.0, 36.0]


def test_plots_call_the_bow_plane_one_thing_and_say_what_the_speed_is(ours_60ft):
    texts = []
    for stem, fig in thesis_figures(ours_60ft):
        ax = fig.axes[0]
        texts += [stem, ax.get_title(), ax.get_ylabel()] + [line.get_label() for line in ax.lines]
    joined = " ".join(texts).lower()
    assert "fairwater" not in joined and "bow plane" in joined and "bow_plane" in joined
    assert "actual surge speed u_a" in thesis_figures(ours_60ft)[4][1].axes[0].get_ylabel()


def test_a_run_that_never_settles_says_so(ours_unconstrained, ours_60ft):
    s = summarize(ours_unconstrained)
    assert s.settling_time_s is None
    text = "\n".join(s.lines())
    assert "not settled within the run" in text and "nan" not in text.lower()
    table = compare_lines(["unconstrained", "constrained"], [s, summarize(ours_60ft)])
    row = next(line for line in table if line.startswith("settling time"))
    assert "not settled" in row and re.search(r"\d+\.\d$", row)
    assert "nan" not in "\n".join(table).lower()
