"""Plane and rudder actuators after the thesis's subroutine PLGEN (Dockhorn 1976, III.A.2.c, Fig. 7).

Each surface moves toward its order at a constant rate, does not respond while the order lies within the
dead zone (+-0.5 deg in the thesis) of its position, and stops at the deflection limit (+-36 deg), which
one switch removes (thesis Fig. 11). PLGEN adds its increment "unless the increment is smaller than the
dead zone"; in continuous time that is: the surface moves while |order - position| exceeds the dead zone
and so comes to rest at the edge of the band, up to one dead zone short of the order. The motion is
piecewise linear, so we move it exactly over a substep instead of integrating a discontinuous rate.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SurfaceMotion:
    """The motion of one surface over a substep: start position, rate (rad/s) and how long it moves (s)."""

    start: float
    rate: float
    duration: float

    def at(self, tau: float) -> float:
        """Position tau seconds into the substep."""
        return self.start + self.rate * (tau if tau < self.duration else self.duration)

    @property
    def end(self) -> float:
        return self.start + self.rate * self.duration


def plan_motion(position: float, order: float, rate: float, dead_zone: float, limit: float | None,
                dt: float) -> SurfaceMotion:
    """How a surface at `position` moves during `dt` s toward `order` (all angles rad, rate rad/s).

    `limit` None means no deflection limit. A position outside the limit (limits switched back on) is
    brought to the limit at once.
    """
    if limit is not None:
        if position > limit:
            position = limit
        elif position < -limit:
            position = -limit
        target = min(max(order, -limit), limit)
    else:
        target = order
    error = target - position
    travel = abs(error) - dead_zone
    if travel <= 0.0 or rate <= 0.0:
        return SurfaceMotion(position, 0.0, 0.0)
    duration = travel / rate
    signed_rate = rate if error > 0 else -rate
    return SurfaceMotion(position, signed_rate, duration if duration < dt else dt)
