"""The checks every part of a scenario shares: its error, a duration, a name, a boolean, a number."""

from __future__ import annotations

import math
import re

from fmu_common.errors import InputError

MAX_DURATION = 86400.0   # s: a day of simulated time (the thesis's runs: thesis.RUN_DURATION)
MAX_STEPS = 200_000      # communication points a run records (a day at the thesis's sample period)
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._+-]{0,99}")


class ScenarioError(InputError):
    """A scenario file or card deck is unusable; the message names the file, line, column and field."""


def check_duration(duration, sample_period: float, where: str) -> float:
    """`duration` (s) as a float if a run can have it; else ScenarioError naming `where`."""
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) \
            or not 0 < duration <= MAX_DURATION:
        raise ScenarioError(f"{where}: {duration!r}: the duration must be a number of seconds in "
                            f"(0, {MAX_DURATION:.0f}] s")
    steps = duration / sample_period
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ScenarioError(f"{where}: {duration!r} s is not a whole number of sample periods "
                            f"({sample_period} s)")
    if round(steps) > MAX_STEPS:
        raise ScenarioError(f"{where}: {duration!r} s is {round(steps)} sample periods of {sample_period} s; "
                            f"a run records at most {MAX_STEPS}")
    return float(duration)


def check_name(name, where: str) -> str:
    """A scenario name names its output files (<name>.csv ...): it must be a plain file stem."""
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ScenarioError(f"{where}: {name!r} is not a plain file name (letters, digits and . _ + -, "
                            f"not starting with . + -, at most 100 characters); it names the output files")
    return name


def _boolean(where: str, key: str, value) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(f"{where} {key} = {value!r}: must be true or false (a TOML boolean, no quotes)")
    return value


def _number(where: str, key: str, value, kind=float):
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where}: {key}: must be an integer, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{where}: {key}: must be a finite number, got {value!r}")
    return float(value)
