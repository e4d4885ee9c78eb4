"""Casualty drills (docs/trainer.md, "Casualty drills"): the named casualties the instructor injects and the
drills (exercises with a casualty) score the recovery from.

A casualty is a set of plant inputs held over the orders from the moment it starts (session.Session holds
them as it holds the instructor's raw inputs). A jam is "the surface driven to the angle, then jammed": its
order is held at the full angle (the plane limit, signed) until the surface has stopped there (two samples
alike), then the plant's jam input is set and the order released; the jammed surface stays where it is.

What the plant cannot do: it has no astern propulsion (the command speed is 0..40 ft/s, u > 0), so no
backing; a blown main ballast tank stays dry (no venting) and a flooded compartment is not pumped out.
"""

from __future__ import annotations

from dataclasses import dataclass

DRILL_DEPTH_FT = 300.0            # the drills start trimmed here: room above and below (our choice)
DRILL_SPEED_KN = 20.0             # "at high speed": 20 kn, above the 15 kn cruise (our choice)
DRILL_FLOODING_KG_S = 2000.0      # the flooding drill's rate: 2 t/s, the 2,000 t compartment full in 1,000 s
DRILL_HEAVY_LBF = 100_000.0       # the loss-of-propulsion drill's boat is this heavy (the planes hold her; issue 20)
RECOVERY_BAND_FT = 10.0           # recovered: back within this of the ordered depth, and staying (our choice)
BROACH_PENALTY = 100.0            # points added when the sail broke the surface during the drill (our choice)
CASUALTY_AT_S = 10.0              # the drills' casualty starts here (s of simulated time)
DRILL_DURATION_S = 300.0


@dataclass(frozen=True)
class Casualty:
    """A named casualty: inputs held (SI; a Boolean as bool) from its start; for a jam, the order input
    driven to `full` times the plane limit, then `jam` set once `surface` (a plant output) has stopped."""

    name: str
    title: str
    holds: tuple = ()                # (plant input, value)
    jam: str | None = None           # the plant's Boolean jam input
    order: str | None = None         # the order input driven to the full angle first
    full: float = 0.0                # +1: the positive limit, -1: the negative one
    surface: str | None = None       # the recorded column of the surface's actual angle

    def needs(self) -> tuple:
        """The plant inputs it sets."""
        return tuple(n for n in (self.jam, self.order, *(k for k, _ in self.holds)) if n is not None)


def _jam(name, title, surface, full):
    return Casualty(name, title, jam=f"{surface}_jammed", order=f"{surface}_order", full=full,
                    surface=f"plant.{surface}")


CASUALTIES: dict[str, Casualty] = {c.name: c for c in (
    # signs (docs/plant.md): a positive stern plane dives, a positive bow plane rises
    _jam("jam-dive", "stern planes jammed at full dive", "stern_plane", +1.0),
    _jam("jam-rise", "stern planes jammed at full rise", "stern_plane", -1.0),
    _jam("bow-jam", "bow planes jammed at full dive", "bow_plane", -1.0),
    Casualty("loss-of-propulsion", "loss of propulsion (command speed 0)", holds=(("command_speed", 0.0),)),
    Casualty("flooding", "flooding", holds=(("flooding_rate", DRILL_FLOODING_KG_S),)),
    Casualty("blow", "emergency main ballast blow", holds=(("main_ballast_blow", True),)),
)}


def flooding(rate_kg_s: float) -> Casualty:
    """Flooding at another rate (kg/s) than the drill's."""
    return Casualty("flooding", "flooding", holds=(("flooding_rate", float(rate_kg_s)),))


class Active:
    """A casualty under way in a session: its holds, then (a jam) the jam once the surface stopped."""

    def __init__(self, casualty: Casualty, started_s: float, plane_limit: float):
        self.casualty, self.started_s = casualty, started_s
        self.holds = dict(casualty.holds)
        self.jammed_s = None
        self._last = None
        if casualty.jam is not None:
            self.holds[casualty.order] = casualty.full * plane_limit

    def after_step(self, t_s: float, surface_angle: float | None) -> bool:
        """Called after every step with the surface's angle; True when the holds changed (jammed now)."""
        c = self.casualty
        if c.jam is None or self.jammed_s is not None:
            return False
        stopped = self._last is not None and surface_angle == self._last
        self._last = surface_angle
        if not stopped:
            return False
        self.jammed_s = t_s
        del self.holds[c.order]
        self.holds[c.jam] = True
        return True

    def status(self) -> dict:
        state = "held" if self.casualty.jam is None else ("jammed" if self.jammed_s is not None else "driven")
        return {"name": self.casualty.name, "title": self.casualty.title, "since_s": self.started_s,
                "state": state, "holds": [{"input": k, "value": v} for k, v in self.holds.items()]}

