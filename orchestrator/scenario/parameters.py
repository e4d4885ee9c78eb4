"""A scenario's [plant] / [controller] parameters against the FMU's declared variables."""

from __future__ import annotations

import math

from orchestrator.scenario.checks import ScenarioError
from orchestrator.scenario.model import Scenario

_FMU_TYPES = {"Real": "a number", "Integer": "an integer", "Enumeration": "an integer",
              "Boolean": "true or false (a TOML boolean, no quotes)", "String": "a string"}


def check_parameters(scenario: Scenario, role: str, variables: dict) -> None:
    """The scenario's [plant] or [controller] table against that FMU's variables ({name: fmpy
    ScalarVariable}): each key a parameter of the FMU, each value of its type; else ScenarioError."""
    table = scenario.plant_parameters if role == "plant" else scenario.controller_parameters
    parameters = sorted(n for n, v in variables.items() if v.causality == "parameter")
    for key, value in table.items():
        where = f"{scenario.source or scenario.name}: [{role}] {key}"
        v = variables.get(key)
        if v is None or v.causality != "parameter":
            what = f"has no parameter {key!r}" if v is None else f"has {key!r} as an {v.causality}"
            raise ScenarioError(f"{where}: the {role} FMU {what} (its parameters: {', '.join(parameters)})")
        ok = {"Real": isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value),
              "Integer": isinstance(value, int) and not isinstance(value, bool),
              "Enumeration": isinstance(value, int) and not isinstance(value, bool),
              "Boolean": isinstance(value, bool), "String": isinstance(value, str)}.get(v.type, False)
        if not ok:
            raise ScenarioError(f"{where} = {value!r}: must be {_FMU_TYPES.get(v.type, v.type)}: "
                                f"a {v.type} parameter of the {role} FMU")
        check_range(where, role, v, value)


def check_range(where: str, role: str, variable, value) -> None:
    """A number against the minimum and maximum the FMU declares for `variable` (an fmpy ScalarVariable);
    ScenarioError naming `where` outside them. The FMU would refuse it too, but only once it runs."""
    if variable.type not in ("Real", "Integer") or isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    unit = f" {variable.unit}" if variable.unit not in (None, "", "1") else ""
    for bound, beyond, side in ((variable.min, lambda b: value < b, "below"),
                                (variable.max, lambda b: value > b, "above")):
        if bound is not None and beyond(float(bound)):
            raise ScenarioError(f"{where} = {value!r}{unit}: {side} the {role} FMU's "
                                f"{'minimum' if side == 'below' else 'maximum'}, {float(bound):g}{unit}")
