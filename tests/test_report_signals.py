"""report.signals.command_series: a scenario's command at every sample at once is Scenario.commands_at's value
at each sample, bit for bit, for every bundled scenario and command, at and beside the change times."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.report.signals import command_series
from orchestrator.scenario import bundled_scenarios, load_scenario, parse_toml


def _times(sc) -> np.ndarray:
    """The run's grid, and each change time itself and just on either side of commands_at's 1e-9 s margin."""
    grid = np.arange(int(round(sc.duration / sc.sample_period)) + 1) * sc.sample_period
    edges = [c.time + d for c in sc.changes for d in (-2e-9, -1e-9, 0.0, 1e-9)]
    return np.concatenate((grid, np.array(edges, dtype=np.float64)))


@pytest.mark.parametrize("name", sorted(bundled_scenarios()))
def test_every_command_of_every_bundled_scenario_is_commands_at_s(name):
    sc = load_scenario(name)
    t = _times(sc)
    keys = set(sc.initial) | {k for c in sc.changes for k in c.values}
    for key in sorted(keys):
        expected = np.array([float(sc.commands_at(x)[key]) for x in t])
        assert command_series(sc, key, t).tobytes() == expected.tobytes(), key


def test_a_later_change_in_the_list_wins_and_a_default_fills_an_absent_key():
    sc = parse_toml("""
[scenario]
name = "out-of-order"
duration_s = 20.0
sample_period_s = 0.5
[[change]]
time_s = 10.0
ordered_depth_ft = 200.0
[[change]]
time_s = 5.0
ordered_depth_ft = 150.0
""", "out-of-order.toml")
    t = _times(sc)
    depth = command_series(sc, "ordered_depth", t)
    assert depth.tobytes() == np.array([sc.commands_at(x)["ordered_depth"] for x in t]).tobytes()
    assert command_series(sc, "no_such_command", t, 0.25).tolist() == [0.25] * len(t)
    with pytest.raises(KeyError):
        command_series(sc, "no_such_command", t)
