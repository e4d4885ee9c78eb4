"""The scenario keys of the sea, the sensors and the rate estimator (sea_state, wave_seed, sea_heading, sensor_noise, rate_estimator,
settling_allowance_s), their routing through the map's [options], `extends`, and the bundled seaway runs
through the real FMUs."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from fmpy import read_model_description

from fmu_common.units import DEG, FT
from orchestrator.__main__ import main
from orchestrator.connections import Endpoint, default_map, load_map, resolve
from orchestrator.master import option_parameters, run
from orchestrator.report import summarize
from orchestrator.scenario import (DEFAULT_SENSOR_NOISE, ScenarioError, bundled_scenarios, load_scenario,
                                   parse_toml)

HEAD = """
[scenario]
name = "sea"
duration_s = 60.0
sample_period_s = 0.5
"""
SEAWAY = [n for n in bundled_scenarios() if n.startswith(("periscope-depth", "depth-60ft-ss"))]


def _parse(extra: str, where: str = "sea.toml"):
    return parse_toml(HEAD + extra, where)


@pytest.fixture(scope="module")
def variables(fmu_dir):
    return {role: {v.name: v for v in read_model_description(str(fmu_dir / f"{fmu}.fmu")).modelVariables}
            for role, fmu in (("plant", "SubmarinePlant"), ("controller", "Controller8080"))}


# ---------------------------------------------------------------- parsing
def test_the_keys_reach_the_options_in_si():
    sc = _parse('sea_state = 4\nwave_seed = 7\nsea_heading = "beam"\nrate_estimator = "kalman"\n'
                'sensor_noise = { depth_ft = 0.2, pitch_deg = 0.1, depth_bias_ft = 1.0, pitch_bias_deg = -0.5, '
                'seed = 3 }\nsettling_allowance_s = 30.0\n[plant]\ninitial_heading = 1.0\n')
    o = sc.options()
    assert (o["sea_state"], o["wave_seed"], o["rate_estimator"], o["noise_seed"]) == (4, 7, "kalman", 3)
    assert o["wave_direction"] == pytest.approx(1.0 + math.pi / 2)     # beam: 90 deg off the initial bow
    assert o["depth_noise"] == pytest.approx(0.2 * FT) and o["pitch_noise"] == pytest.approx(0.1 * DEG)
    assert o["depth_bias"] == pytest.approx(1.0 * FT) and o["pitch_bias"] == pytest.approx(-0.5 * DEG)
    assert sc.measuring_window_start() == 30.0
    assert _parse("sensor_noise = true\n").sensor_noise == DEFAULT_SENSOR_NOISE
    assert _parse("sea_state = 3\nsea_heading = 30\n").options()["wave_direction"] == pytest.approx(30 * DEG)
    assert _parse('sea_state = 3\nsea_heading = "following"\n').options()["wave_direction"] == pytest.approx(math.pi)


def test_calm_water_exact_sensors_and_lsq5_add_no_option():
    """So a run without them needs no FMU to have those parameters, and the recorded runs stay as they were."""
    plain = _parse("")
    said = _parse('sea_state = 0\nsensor_noise = false\nrate_estimator = "lsq5"\n')
    assert plain.options() == said.options() == {"error_limiter": True, "plane_limits": True,
                                                 "initial_depth": plain.initial_depth,
                                                 "initial_speed": plain.initial_speed, "sample_period": 0.5}


@pytest.mark.parametrize("line, message", [
    ("sea_state = 1", r"\[scenario\] sea_state = 1: use 0 \(calm\) or 2-8"),
    ("sea_state = 9", r"sea_state = 9: use 0"),
    ('sea_state = "4"', r"sea_state: must be an integer, got '4'"),
    ("sea_state = 4\nwave_seed = -1", r"wave_seed = -1: must be in 0\.\.2147483647"),
    ("wave_seed = 3", r"wave_seed: means nothing in calm water; give sea_state"),
    ('sea_heading = "beam"', r"sea_heading: means nothing in calm water"),
    ('sea_state = 4\nsea_heading = "port"', r"sea_heading = 'port': give one of 'head', 'bow', 'beam'"),
    ("sea_state = 4\nsea_heading = 400", r"sea_heading = 400"),
    ('sensor_noise = "yes"', r"sensor_noise = 'yes': give true, false or a table"),
    ("sensor_noise = { depth_ft = -0.1 }", r"sensor_noise\.depth_ft = -0\.1: a standard deviation"),
    ("sensor_noise = { depth = 0.1 }", r"sensor_noise: unknown key 'depth' \(known: depth_ft"),
    ("sensor_noise = { seed = 2 }", r"sensor_noise: every level is 0"),
    ("sensor_noise = { depth_ft = 0.1, seed = 1.5 }", r"sensor_noise\.seed = 1\.5: must be an integer"),
    ('rate_estimator = "kalmann"', r"rate_estimator = 'kalmann': use one of 'lsq5', 'kalman'"),
    ("settling_allowance_s = -1", r"settling_allowance_s = -1\.0: must not be negative"),
])
def test_a_bad_value_names_the_file_and_key(line, message):
    with pytest.raises(ScenarioError, match=r"^sea\.toml: \[scenario\]"):
        _parse(line + "\n")
    with pytest.raises(ScenarioError, match=message):
        _parse(line + "\n")


# ---------------------------------------------------------------- extends
def _write(tmp_path, name: str, text: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def test_extends_takes_the_base_and_this_file_wins(tmp_path):
    _write(tmp_path, "base", HEAD.replace('"sea"', '"base"') + 'thesis_figure = 10\ndescription = "base run"\n'
           "[initial]\ndepth_ft = 50.0\n[[change]]\ntime_s = 10.0\nordered_depth_ft = 60.0\n"
           "[controller]\ngains = \"full\"\n")
    child = load_scenario(_write(tmp_path, "child", '[scenario]\nextends = "base.toml"\nsea_state = 3\n'
                                 "[controller]\nc1 = 2.0\n"))
    assert child.name == "child" and child.thesis_figure is None          # its own identity
    assert child.description == "base run" and child.duration == 60.0 and child.sea_state == 3
    assert child.initial_depth == pytest.approx(50 * FT)
    assert child.changes[0].values == {"ordered_depth": pytest.approx(60 * FT)}
    assert child.controller_parameters == {"gains": "full", "c1": 2.0}      # tables merged key by key
    grandchild = load_scenario(_write(tmp_path, "grandchild", '[scenario]\nextends = "child.toml"\n'
                                      "[[change]]\ntime_s = 20.0\nordered_depth_ft = 70.0\n"))
    assert [c.time for c in grandchild.changes] == [20.0] and grandchild.sea_state == 3  # own changes replace


def test_a_bundled_base_and_its_card_deck(tmp_path):
    sc = load_scenario(_write(tmp_path, "cards-in-a-sea", '[scenario]\nextends = "thesis-depth-60ft-cards"\n'
                              'sea_state = 4\n'))
    assert sc.commands_at(100.0) == load_scenario("thesis-depth-60ft").commands_at(100.0)


def test_extends_refuses_an_unknown_base_and_a_cycle(tmp_path):
    with pytest.raises(ScenarioError, match=r"child\.toml: \[scenario\] extends = 'nowhere': no bundled "
                                            r"scenario of that name .* bundled: .*periscope-depth"):
        load_scenario(_write(tmp_path, "child", '[scenario]\nextends = "nowhere"\n'))
    _write(tmp_path, "a", '[scenario]\nextends = "b.toml"\n')
    _write(tmp_path, "b", '[scenario]\nextends = "a.toml"\n')
    with pytest.raises(ScenarioError, match=r"a cycle: a\.toml -> b\.toml -> a\.toml"):
        load_scenario(tmp_path / "a.toml")
    with pytest.raises(ScenarioError, match=r"a cycle: self\.toml -> self\.toml"):
        load_scenario(_write(tmp_path, "self", '[scenario]\nextends = "self.toml"\n'))
    with pytest.raises(ScenarioError, match=r"extends = 3: must be a bundled scenario name"):
        load_scenario(_write(tmp_path, "number", "[scenario]\nextends = 3\n"))


def test_a_mistake_in_the_base_is_reported_against_the_base(tmp_path):
    _write(tmp_path, "base", HEAD + "sea_stat = 4\n")
    with pytest.raises(ScenarioError, match=r"base\.toml: \[scenario\] sea_stat: unknown key"):
        load_scenario(_write(tmp_path, "child", '[scenario]\nextends = "base.toml"\n'))


# ---------------------------------------------------------------- routing
def test_the_default_map_routes_each_option(variables):
    sc = _parse('sea_state = 5\nwave_seed = 9\nsea_heading = "beam"\nrate_estimator = "kalman"\n')
    params = option_parameters(sc, default_map(), variables)
    assert params[Endpoint("plant", "sea_state")] == 5 and params[Endpoint("plant", "wave_seed")] == 9
    assert params[Endpoint("plant", "wave_direction")] == pytest.approx(math.pi / 2)
    assert params[Endpoint("controller", "rate_estimator")] == "kalman"


def test_a_map_may_redirect_or_drop_an_option(variables, tmp_path):
    sc = _parse('sea_state = 5\nrate_estimator = "kalman"\n')
    m = tmp_path / "map.toml"
    m.write_text('[options]\nwave_seed = "plant.jonswap_gamma"\n')   # redirected (any parameter will do)
    params = option_parameters(sc, load_map(m), variables)
    assert params[Endpoint("plant", "jonswap_gamma")] == 1 and Endpoint("plant", "wave_seed") not in params
    m.write_text('[options]\nrate_estimator = ""\n')
    with pytest.raises(ScenarioError, match=r"sea\.toml: \[scenario\] rate_estimator: no FMU receives option "
                                            r"'rate_estimator': the map .*map\.toml drops it"):
        option_parameters(sc, load_map(m), variables)
    m.write_text('[options]\nsea_state = "plant.sea_stat"\n')          # a map's own name is checked
    with pytest.raises(Exception, match=r"scenario option 'sea_state' -> plant\.sea_stat: the plant FMU has no "
                                        r"variable 'sea_stat'; did you mean 'sea_state'"):
        resolve(load_map(m), variables)


def test_an_fmu_without_the_parameter_is_fine_until_a_scenario_uses_it(variables):
    """The default map's optional options may point at nothing (a partner plant, a plant without sensor
    noise); a scenario that sets one then fails, naming its key."""
    lacking = {"plant": {k: v for k, v in variables["plant"].items() if k != "sea_state"},
               "controller": variables["controller"]}
    resolve(default_map(), lacking)
    assert option_parameters(_parse(""), default_map(), lacking)
    with pytest.raises(ScenarioError, match=r"\[scenario\] sea_state: no FMU receives option 'sea_state': the "
                                            r"plant FMU has no parameter 'sea_state'"):
        option_parameters(_parse("sea_state = 3\n"), default_map(), lacking)


def test_a_setting_given_twice_is_refused(variables):
    sc = _parse("sea_state = 4\n[plant]\nsea_state = 5\n")
    with pytest.raises(ScenarioError, match=r"\[scenario\] sea_state sets plant\.sea_state, and so does "
                                            r"\[plant\] sea_state; give it once"):
        option_parameters(sc, default_map(), variables)
    # the [controller] table alone still selects the estimator, as before the [scenario] rate_estimator key existed
    alone = option_parameters(_parse('[controller]\nrate_estimator = "kalman"\n'), default_map(), variables)
    assert Endpoint("controller", "rate_estimator") not in alone


def test_the_command_line_refuses_an_unrouted_setting_before_running(fmu_dir, tmp_path, capsys):
    path = _write(tmp_path, "kalman-nowhere", HEAD + 'rate_estimator = "kalman"\n')
    m = tmp_path / "map.toml"
    m.write_text('[options]\nrate_estimator = ""\n')
    code = main(["run", str(path), "--plant", str(fmu_dir / "SubmarinePlant.fmu"), "--controller",
                 str(fmu_dir / "Controller8080.fmu"), "--map", str(m), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "rate_estimator: no FMU receives option" in err[0]
    assert not list((tmp_path / "out").glob("*"))


# ---------------------------------------------------------------- the bundled runs, real FMUs
def test_the_bundled_seaway_runs_load():
    assert len(SEAWAY) == 15          # calm base, 3 sea states x 2 headings x 2 estimators, 60 ft x 2
    for name in SEAWAY:
        sc = load_scenario(name)
        assert sc.name == name and sc.thesis_figure is None
        assert sc.rate_estimator == ("kalman" if name.endswith("-kalman") else "lsq5")
        assert sc.sea_state == (0 if name == "periscope-depth" else int(re.search(r"ss(\d)", name)[1]))
        assert ("beam" in name) == (sc.sea_heading == pytest.approx(math.pi / 2))
    assert load_scenario("periscope-depth").initial_depth == pytest.approx(48.45 * FT)


def test_a_bundled_sea_run_through_the_real_fmus(fmu_dir, tmp_path, capsys):
    code = main(["run", "periscope-depth-ss4-beam-kalman", "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
                 "--controller", str(fmu_dir / "Controller8080.fmu"), "--out", str(tmp_path), "--duration", "20",
                 "--no-plots"])
    out = capsys.readouterr().out
    assert code == 0 and "broaching" in out and "nan" not in out.lower()
    header = (tmp_path / "periscope-depth-ss4-beam-kalman.csv").read_text().splitlines()[0].split(",")
    rows = np.loadtxt(tmp_path / "periscope-depth-ss4-beam-kalman.csv", delimiter=",", skiprows=2,
                      usecols=[header.index("plant.wave_elevation")])
    assert np.std(rows) > 0.05        # m: a sea, not calm water


def test_too_shallow_an_order_broaches_in_a_sea(fmu_dir):
    """Sea state 5 with the CG at 40 ft: the sail top is 1.55 ft under the mean surface, less than the
    waves' amplitude; the summary sees the sail break the surface."""
    sc = parse_toml('[scenario]\nextends = "periscope-depth-ss5-head"\nduration_s = 40.0\n'
                    "settling_allowance_s = 0.0\n[initial]\ndepth_ft = 40.0\n", "shallow.toml")
    r = run(sc, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    s = summarize(r)
    assert s.broach_s > 0.0 and s.least_submergence_ft < 0.0
    deep = summarize(run(load_scenario("periscope-depth-ss5-head", 40.0), fmu_dir / "SubmarinePlant.fmu",
                         fmu_dir / "Controller8080.fmu"))
    assert deep.broach_s == 0.0 and deep.least_submergence_ft > 0.0   # at periscope depth, for 40 s


def test_sensor_noise_reaches_the_plant_sensors(fmu_dir):
    """sensor_noise through the default map to the plant's depth_noise ... noise_seed: the measured depth the
    controller reads is the true one plus the bias and a noise of the asked-for size; the seed changes it."""
    def noisy(table: str):
        sc = parse_toml(HEAD + f"sensor_noise = {table}\n", "noisy.toml")
        return run(sc, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    r = noisy("{ depth_ft = 0.5, pitch_deg = 0.2, depth_bias_ft = 2.0, pitch_bias_deg = -1.0, seed = 4 }")
    depth_error = (r["plant.measured_depth"] - r["plant.depth"]) / FT     # ft
    pitch_error = (r["plant.measured_pitch"] - r["plant.pitch"]) / DEG
    # 121 draws each: the mean within 4 standard errors of the bias, the deviation within 25 %
    assert abs(np.mean(depth_error) - 2.0) < 4 * 0.5 / np.sqrt(121)
    assert abs(np.mean(pitch_error) + 1.0) < 4 * 0.2 / np.sqrt(121)
    assert 0.75 * 0.5 < np.std(depth_error) < 1.25 * 0.5 and 0.75 * 0.2 < np.std(pitch_error) < 1.25 * 0.2
    other = noisy("{ depth_ft = 0.5, pitch_deg = 0.2, depth_bias_ft = 2.0, pitch_bias_deg = -1.0, seed = 5 }")
    assert not np.array_equal(other["plant.measured_depth"], r["plant.measured_depth"])
    default = noisy("true")
    assert np.std(default["plant.measured_depth"] - default["plant.depth"]) / FT == pytest.approx(0.1, rel=0.25)
    assert not np.array_equal(default["controller.adc_depth"], run(
        parse_toml(HEAD, "calm.toml"), fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")["controller.adc_depth"])
