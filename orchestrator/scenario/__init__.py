"""Scenarios: what a run commands and when, read from TOML or from the thesis's own card deck (Figure 6).

Scenario files and cards keep the thesis's units (ft, ft/s, deg, s); conversion to SI happens here, once.

TOML (see orchestrator/scenarios/*.toml):

    [scenario]  name, description, duration_s, sample_period_s, error_limiter, plane_limits, thesis_figure
                (the thesis's figure group of the run: 10 for Figs. 10.1-10.5); the sea, the sensors and the
                rate estimator: sea_state (0, 2-8), wave_seed, sea_heading, sensor_noise, rate_estimator (see
                SEA_HEADINGS, DEFAULT_SENSOR_NOISE); settling_allowance_s (the summary's measuring window);
                extends = "base" (a bundled name or a .toml file beside this one: its keys, this file's win)
    [initial]   depth_ft, speed_ftps, and the command values at t = 0: command_speed_ftps, ordered_depth_ft,
                ordered_pitch_deg, rudder_deg, c1, c2, iw1, iw2; the out-of-trim condition: excess_weight_lb
                (positive heavy), excess_moment_ftlb (positive bow heavy) (OUT_OF_TRIM_KEYS)
    [[change]]  time_s and any of the command keys: the new value from that time on
    cards = '''...'''  or  cards_file = "deck.cards"   (instead of [[change]]: Figure-6 cards)
    [plant] / [controller]  extra FMU parameters by name (SI values), e.g. vehicle = "healey-lienard-sdv"

Cards (Figure 6 of the thesis), one per command change, fixed columns:
TT 1-10, UC 11-20, ZORD 21-30, PORD 31-40, DRORD 41-50, C1 51-60, C2 61-70 (F10.4), IW1 71-75, IW2 76-80
(I5); units s, ft/s, ft, deg, deg. Fortran rules: a blank field reads as 0, an F10.4 field without a
decimal point has 4 implied decimals. A card sets every command; a card whose TT lies outside
[0, duration] means no change. Our extensions: blank lines and lines starting with '#' are skipped.

The modules, by concern: checks (ScenarioError, durations, names), model (Scenario, Change, the commands,
the options), cards (Figure-6 decks), sea (the sea, sensor and estimator keys), files (bundled scenarios,
TOML with extends, load_scenario), parameters (FMU parameters against the FMU). The names below are the
package's interface.
"""

from orchestrator.scenario.cards import CARD_FACTORS, CARD_FIELDS, format_card, parse_cards
from orchestrator.scenario.checks import MAX_DURATION, MAX_STEPS, ScenarioError, check_duration, check_name
from orchestrator.scenario.files import (MAX_EXTENDS, SCENARIO_DIR, bundled_scenarios, load_scenario,
                                         parse_toml)
from orchestrator.scenario.model import (COMMANDS, DEFAULT_INITIAL, DEFAULT_SENSOR_NOISE,
                                         DEFAULT_SETTLING_ALLOWANCE, DEFAULT_WAVE_SEED, OPTION_KEYS,
                                         OUT_OF_TRIM_KEYS, SEA_HEADINGS, Change, Scenario, SensorNoise,
                                         trim_scenario)
from orchestrator.scenario.parameters import check_parameters, check_range
from orchestrator.scenario.sea import SEA_AND_SENSOR_KEYS, with_sea_and_sensors

__all__ = ["CARD_FACTORS", "CARD_FIELDS", "COMMANDS", "DEFAULT_INITIAL", "DEFAULT_SENSOR_NOISE",
           "DEFAULT_SETTLING_ALLOWANCE", "DEFAULT_WAVE_SEED", "MAX_DURATION", "MAX_EXTENDS", "MAX_STEPS",
           "OPTION_KEYS", "OUT_OF_TRIM_KEYS", "SCENARIO_DIR", "SEA_AND_SENSOR_KEYS", "SEA_HEADINGS", "Change",
           "Scenario", "ScenarioError", "SensorNoise", "bundled_scenarios", "check_duration", "check_name",
           "check_parameters",
           "check_range", "format_card", "load_scenario", "parse_cards", "parse_toml", "trim_scenario",
           "with_sea_and_sensors"]
