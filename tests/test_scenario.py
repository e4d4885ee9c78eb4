"""Scenario files and thesis card decks: good ones read with units converted once, bad ones refused with
file, line, column and field."""

import pytest

from fmu_common.units import DEG, FT
from orchestrator.scenario import (ScenarioError, bundled_scenarios, format_card, load_scenario,
                                   parse_cards, parse_toml)


def test_bundled_scenarios_are_the_thesis_runs():
    names = set(bundled_scenarios())
    assert {"thesis-speed-change", "thesis-turn", "thesis-depth-60ft",
            "thesis-depth-60ft-unconstrained"} <= names


def test_depth_change_scenario_in_si():
    sc = load_scenario("thesis-depth-60ft")
    assert sc.initial_depth == pytest.approx(100 * FT)
    assert sc.commands_at(99.9)["ordered_depth"] == pytest.approx(100 * FT)
    assert sc.commands_at(100.0)["ordered_depth"] == pytest.approx(160 * FT)
    assert sc.error_limiter and sc.plane_limits
    free = load_scenario("thesis-depth-60ft-unconstrained")
    assert not free.error_limiter and not free.plane_limits


def test_the_card_deck_gives_the_same_command_as_the_toml():
    from_cards = load_scenario("thesis-depth-60ft-cards")
    from_toml = load_scenario("thesis-depth-60ft")
    for t in (0.0, 99.0, 100.0, 400.0):
        a, b = from_cards.commands_at(t), from_toml.commands_at(t)
        assert a.keys() == b.keys()
        for k in a:
            assert a[k] == pytest.approx(b[k]), (t, k)


def test_card_fields_follow_fortran_rules():
    card = "      50.0    152100     160.0       1.5      20.0      10.0       9.0    2    5"
    (change,) = parse_cards(card, "deck", 400.0)
    assert change.time == 50.0
    assert change.values["command_speed"] == pytest.approx(15.21 * FT)  # no point: 4 implied decimals
    assert change.values["ordered_depth"] == pytest.approx(160 * FT)
    assert change.values["ordered_pitch"] == pytest.approx(1.5 * DEG)
    assert change.values["rudder"] == pytest.approx(20 * DEG)
    assert (change.values["c2"], change.values["iw1"], change.values["iw2"]) == (9.0, 2, 5)


def test_card_outside_the_run_means_no_change_and_format_round_trips():
    values = load_scenario("thesis-depth-60ft").commands_at(200.0)
    deck = format_card(-1.0, values) + "\n" + format_card(120.0, values) + "\n" + format_card(999.0, values)
    changes = parse_cards(deck, "deck", 400.0)
    assert [c.time for c in changes] == [120.0]
    assert changes[0].values["ordered_depth"] == pytest.approx(values["ordered_depth"], rel=1e-6)


@pytest.mark.parametrize("card, match", [
    ("     100.0      25.3     abcde", r"deck:1:21-30: field ZORD: 'abcde' is not a number"),
    ("     100.0" + " " * 60 + "  2.5    3", r"deck:1:71-75: field IW1: '2.5' is not an integer"),
    ("     100.0" + " " * 60 + "    7    3", r"deck:1:71-75: field IW1: weight selector 7 outside 1..5"),
    ("     100.0" + " " * 60 + "    3    3" + "x", r"deck:1:81: card longer than 80 columns"),
    ("\tnope", r"deck:1: a tab"),
])
def test_malformed_cards_name_line_column_and_field(card, match):
    with pytest.raises(ScenarioError, match=match):
        parse_cards(card, "deck", 400.0)


def test_error_on_second_card_names_line_2():
    good = format_card(10.0, load_scenario("thesis-turn").commands_at(0))
    with pytest.raises(ScenarioError, match=r"deck:2:11-20: field UC"):
        parse_cards(good + "\n" + good[:10] + "   x.y.z  " + good[20:], "deck", 400.0)


BASE = """
[scenario]
name = "t"
duration_s = 100.0
sample_period_s = 0.5
"""


@pytest.mark.parametrize("extra, match", [
    ("\n[initial]\nordered_depth_m = 3.0\n", r"\[initial\] ordered_depth_m: unknown key"),
    ("\n[[change]]\ntime_s = 500.0\nrudder_deg = 5.0\n", r"\[\[change\]\] #1: time_s = 500.0 s outside"),
    ("\n[[change]]\ntime_s = 5.0\nrudder_deg = 'x'\n", r"\[\[change\]\] #1: rudder_deg: must be a finite number"),
    ("\n[[change]]\ntime_s = 5.0\niw1 = 9\n", r"iw1: weight selector 9 outside 1..5"),
    ("\n[weather]\nx = 1\n", r"unknown section 'weather'"),
])
def test_malformed_scenario_files_are_refused(extra, match):
    with pytest.raises(ScenarioError, match=match):
        parse_toml(BASE + extra, "s.toml")


def test_missing_duration_and_unknown_scenario():
    with pytest.raises(ScenarioError, match=r"\[scenario\] duration_s: missing"):
        parse_toml("[scenario]\nsample_period_s = 0.5\n", "s.toml")
    with pytest.raises(ScenarioError, match="no bundled scenario.*bundled: "):
        load_scenario("no-such-run")


def test_heading_and_trim_keys_in_si_and_switches_as_commands():
    from fmu_common.units import LBF
    sc = parse_toml(BASE + "heading_autopilot = true\ntrim_control = true\n\n[initial]\nheading_deg = 30.0\n"
                    "excess_weight_lb = 100000.0\nexcess_moment_ftlb = 3000000.0\n"
                    "\n[[change]]\ntime_s = 5.0\nordered_heading_deg = 120.0\n", "s.toml")
    assert sc.initial["heading_autopilot"] is True and sc.initial["trim_control"] is True
    assert sc.switches() == {"heading_autopilot", "trim_control"}
    assert sc.initial_heading == pytest.approx(30 * DEG)
    assert sc.commands_at(0.0)["ordered_heading"] == pytest.approx(30 * DEG)   # defaults to the start heading
    assert sc.commands_at(5.0)["ordered_heading"] == pytest.approx(120 * DEG)
    assert sc.initial_excess_weight == pytest.approx(100000 * LBF)
    assert sc.initial_excess_moment == pytest.approx(3e6 * LBF * FT)
    assert sc.options()["initial_heading"] == pytest.approx(30 * DEG)
    assert sc.uses("ordered_heading") and sc.uses("heading_autopilot")
    plain = parse_toml(BASE, "s.toml")      # absent: today's run, nothing switched on, nothing new delivered
    assert plain.switches() == frozenset() and not plain.uses("ordered_heading")
    assert not {"initial_heading", "initial_excess_weight", "initial_excess_moment"} & set(plain.options())


@pytest.mark.parametrize("extra, match", [
    ("heading_autopilot = 1\n", r"\[scenario\].*heading_autopilot"),
    ("trim_control = 'yes'\n", r"\[scenario\].*trim_control"),
    ("\n[initial]\nheading_deg = 400.0\n", r"\[initial\] heading_deg = 400: outside -360..360 deg"),
    ("\n[initial]\nexcess_weight_lb = 'x'\n", r"\[initial\].*excess_weight_lb"),
    ("\n[[change]]\ntime_s = 5.0\nordered_heading_deg = 'north'\n", r"ordered_heading_deg: must be a finite"),
    ("heading_autopilot = true\n\n[[change]]\ntime_s = 5.0\nrudder_deg = 5.0\n",
     r"heading_autopilot = true the autopilot steers the rudder"),
])
def test_bad_heading_and_trim_keys_are_refused_naming_them(extra, match):
    with pytest.raises(ScenarioError, match=match):
        parse_toml(BASE + extra, "s.toml")
