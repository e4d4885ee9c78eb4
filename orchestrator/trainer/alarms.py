"""The trainer's alarms, judged on every sample by the server (so the page, the instructor and the CSV see the
same ones; docs/trainer.md, "Alarms").

Each alarm is a name, a text and a level (danger / warning) and a test on the sample; `Judge.active(sample)`
gives the names of those that are on. The depth limits and the sail's height come from the vehicle file the
plant FMU carries (limits.served_limits); an alarm whose limit the vehicle does not give is not judged.
`LOSS` is the one that ends a run: below collapse depth the boat is lost (session.py stops the run there).

A later alarm (a casualty's, e.g. flooding) is one more row of ALARMS with its test on the sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from fmu_common.units import FT, KNOT

PITCH_WARNING_DEG = 20.0   # the two pitch alarms: beyond +-20 deg a warning, +-30 deg danger
PITCH_DANGER_DEG = 30.0
# Low speed: the planes' force goes with u^2, so at 5 kn they have (5/15)^2 = 1/9 of their force at the
# 15 kn cruise; below it depth is held by trim more than by planes. Our choice (reasoned), in knots.
LOW_SPEED_KN = 5.0
AT_LIMIT_FRACTION = 0.99   # at the limit: within the dead zone of it (the actuator stops there), or 1 %
LOSS = "collapse"


@dataclass(frozen=True)
class DepthLimits:
    """ft; None where the vehicle file gives none."""

    test_depth_ft: float | None
    collapse_depth_ft: float | None
    sail_height_ft: float | None   # the sail's top above the point whose depth is reported


@dataclass(frozen=True)
class Alarm:
    name: str
    text: str
    level: str                       # "danger" | "warning"
    test: Callable[[dict, DepthLimits, float], bool]   # (sample, depth limits, at-limit angle deg) -> on?
    needs: str | None = None         # the DepthLimits field it needs (None: always judged)

    def info(self) -> dict:
        return {"name": self.name, "text": self.text, "level": self.level}


def _value(sample: dict, key: str) -> float | None:
    value = sample.get(key)
    return None if value is None else float(value)


def _beyond(key: str, limit: float) -> Callable:
    return lambda s, d, p: (v := _value(s, key)) is not None and abs(v) > limit


def _at_limit(key: str) -> Callable:
    return lambda s, d, p: (v := _value(s, key)) is not None and abs(v) >= p


ALARMS: tuple[Alarm, ...] = (
    Alarm(LOSS, "COLLAPSE DEPTH: boat lost", "danger",
          lambda s, d, p: s["depth_ft"] > d.collapse_depth_ft, "collapse_depth_ft"),
    Alarm("test-depth", "beyond test depth", "danger",
          lambda s, d, p: s["depth_ft"] > d.test_depth_ft, "test_depth_ft"),
    Alarm("broach", "broaching: sail out of the water", "danger",
          lambda s, d, p: s["depth_ft"] - d.sail_height_ft < -(s.get("wave_elevation_ft") or 0.0),
          "sail_height_ft"),
    Alarm("pitch-30", f"pitch beyond ±{PITCH_DANGER_DEG:g}°", "danger", _beyond("pitch_deg", PITCH_DANGER_DEG)),
    Alarm("pitch-20", f"pitch beyond ±{PITCH_WARNING_DEG:g}°", "warning", _beyond("pitch_deg", PITCH_WARNING_DEG)),
    Alarm("stern-plane-limit", "stern planes at the limit", "warning", _at_limit("stern_plane_deg")),
    Alarm("bow-plane-limit", "bow planes at the limit", "warning", _at_limit("bow_plane_deg")),
    Alarm("rudder-limit", "rudder at the limit", "warning", _at_limit("rudder_deg")),
    Alarm("low-speed", f"low speed (under {LOW_SPEED_KN:g} kn)", "warning",
          lambda s, d, p: (v := _value(s, "speed_ftps")) is not None and v < LOW_SPEED_KN * KNOT / FT),
)
BY_NAME = {a.name: a for a in ALARMS}


class Judge:
    """The alarms of one plant: its depth limits, plane limit and dead zone (deg)."""

    def __init__(self, depths: DepthLimits, plane_limit_deg: float, dead_zone_deg: float = 0.0):
        self.depths = depths
        # an order to the limit stops the surface anywhere within the dead zone short of it
        self.at_limit_deg = min(plane_limit_deg - dead_zone_deg, AT_LIMIT_FRACTION * plane_limit_deg)
        self.judged = tuple(a for a in ALARMS if a.needs is None or getattr(depths, a.needs) is not None)

    def active(self, sample: dict) -> list[str]:
        """The names of the alarms on for this sample (page units, session.Session.sample), in ALARMS order;
        the pitch warning is left out while the danger is on, test depth while collapse is."""
        on = [a.name for a in self.judged if a.test(sample, self.depths, self.at_limit_deg)]
        for worse, lesser in ((LOSS, "test-depth"), ("pitch-30", "pitch-20")):
            if worse in on and lesser in on:
                on.remove(lesser)
        return on

    def hello(self) -> list[dict]:
        return [a.info() for a in self.judged]
