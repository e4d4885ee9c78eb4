"""The trainer's exercises, their scores, and the autopilot's own score on each (docs/trainer.md, "Exercises").

An exercise is a scenario (initial state and scheduled commands) plus the depth to hold from an event on.
Its score, from the recorded depth and plane angles between the event and the end:

- settle_time_s: s from the event to the last entry into the band (ordered depth +- tolerance) that the
  depth does not leave again before the end; None if it is outside at the end;
- overshoot_ft: a depth change: how far the depth went past the new ordered depth (>= 0); a hold: the
  largest excursion from the ordered depth either way;
- plane_activity_deg_s: RMS plane rate, both planes together (deg/s), from the actual angles sample by sample;
- total: penalty points, lower is better: settle_time_s / 10 s + overshoot_ft / 1 ft + plane_activity_deg_s
  / (1 deg/s); not settled counts as settling at the end plus NOT_SETTLED_PENALTY_S.

A drill (drills.py) is an exercise with a casualty at its event: a hold of the ordered depth scored as
above on the recovery within drills.RECOVERY_BAND_FT, with the deepest depth (ft), whether the sail broke the
surface (drills.BROACH_PENALTY points more) and whether the boat went below collapse depth (the attempt fails).

The autopilot's score is that of a headless orchestrator.master.run of the same scenario with the same two
FMUs (the 8080 in the loop), computed once per exercise and FMU pair (AutopilotScores); a drill's is that of a
headless Session in autopilot mode, which suffers the same casualty the same way.
"""

from __future__ import annotations

import threading
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fmu_common import thesis
from fmu_common.units import DEG, FT, KNOT, LBF
from orchestrator.fmu_instance import FmuInstance
from orchestrator.master import run
from orchestrator.scenario import Change
from orchestrator.trainer import drills, gain_computer

NOT_SETTLED_PENALTY_S = 100.0
PERISCOPE_DEPTH_FT = 60.0      # depth of the CG; why: docs/trainer.md, "Exercises"
PERISCOPE_SEA_STATE = 3        # H1/3 0.88 m, Tp 7.5 s (docs/plant.md, "The sea")


@dataclass(frozen=True)
class Exercise:
    name: str
    title: str
    description: str
    duration_s: float
    event_s: float               # scoring starts here
    target_depth_ft: float       # the depth to hold from the event on
    tolerance_ft: float
    change: bool                 # a depth change (overshoot on the far side) or a hold
    initial_depth_ft: float = thesis.TRIM_DEPTH_FT
    changes: tuple = ()          # (time s, {scenario command: SI value})
    sea: bool = False            # in a sea, where the plant has one
    casualty: str | None = None  # a drill: the casualty (drills.CASUALTIES) that starts at event_s
    initial_speed: float | None = None   # m/s, trimmed there and ordered (None: the base's)
    plant: tuple = ()            # (plant parameter, SI value) set for the exercise

    def scenario(self, base, sea_available: bool):
        """The exercise as a scenario on `base` (the session's free play)."""
        initial = dict(base.initial, ordered_depth=self.initial_depth_ft * FT)
        speed = base.initial_speed
        if self.initial_speed is not None:
            speed = initial["command_speed"] = self.initial_speed
        plant = dict(base.plant_parameters, **dict(self.plant))
        if self.sea and sea_available:
            plant.update(sea_state=PERISCOPE_SEA_STATE)
        return replace(base, name=f"trainer-{self.name}", description=self.title, duration=self.duration_s,
                       initial_depth=self.initial_depth_ft * FT, initial_speed=speed, initial=initial,
                       plant_parameters=plant, changes=tuple(Change(t, values) for t, values in self.changes))

    def info(self, sea_available: bool) -> dict:
        extra = ""
        if self.sea:
            extra = (f" In sea state {PERISCOPE_SEA_STATE}." if sea_available else
                     " In calm water: this plant FMU has no sea.")
        return {"name": self.name, "title": self.title, "description": self.description + extra,
                "duration_s": self.duration_s, "tolerance_ft": self.tolerance_ft, "casualty": self.casualty,
                "casualty_at_s": self.event_s if self.casualty else None}


def _drill(casualty: str, title: str, recovery: str, plant: tuple = (), state: str = "") -> Exercise:
    c = drills.CASUALTIES[casualty]
    return Exercise(f"drill-{casualty}", title,
                    f"At {drills.DRILL_DEPTH_FT:g} ft and {drills.DRILL_SPEED_KN:g} kn{state}, at {drills.CASUALTY_AT_S:g} s: "
                    f"{c.title}. {recovery} Recovered: back within {drills.RECOVERY_BAND_FT:g} ft of "
                    f"{drills.DRILL_DEPTH_FT:g} ft and staying.",
                    drills.DRILL_DURATION_S, drills.CASUALTY_AT_S, drills.DRILL_DEPTH_FT, drills.RECOVERY_BAND_FT,
                    False, initial_depth_ft=drills.DRILL_DEPTH_FT, casualty=casualty,
                    initial_speed=drills.DRILL_SPEED_KN * KNOT, plant=plant)


EXERCISES: dict[str, Exercise] = {e.name: e for e in (
    Exercise("depth-60ft", "Change depth by 60 ft", "At 10 s the ordered depth goes from 100 ft to 160 ft: "
             "get there and hold it within 1 ft (thesis Figs. 10).", 300.0, 10.0, 160.0, 1.0, True,
             changes=((10.0, {"ordered_depth": 160.0 * FT}),)),
    Exercise("periscope-depth", "Hold periscope depth",
             f"Hold {PERISCOPE_DEPTH_FT:g} ft within 1 ft for 300 s.", 300.0, 0.0, PERISCOPE_DEPTH_FT, 1.0,
             False, initial_depth_ft=PERISCOPE_DEPTH_FT, sea=True),
    Exercise("turn", "The turn", "At 20 s the rudder goes to 20 deg (thesis Figs. 9): hold 100 ft within 1 ft "
             "through the turn and its 30 % speed loss.", 300.0, 20.0, thesis.TRIM_DEPTH_FT, 1.0, False,
             changes=((20.0, {"rudder": 20.0 * DEG}),)),
    _drill("jam-dive", "Drill: stern planes jammed at full dive",
           "Bow planes to full rise, slow down (no backing: the plant has no astern power), blow (key B) if "
           "the depth keeps going."),
    _drill("jam-rise", "Drill: stern planes jammed at full rise",
           "Bow planes to full dive, slow down; do not broach."),
    _drill("bow-jam", "Drill: bow planes jammed at full dive",
           "Counter with the stern planes (manual mode)."),
    _drill("loss-of-propulsion", "Drill: loss of propulsion",
           "The speed falls and with it the planes' force, which held her heavy weight: hold depth with the "
           "planes while they bite, blow (key B) if she sinks.",
           plant=(("initial_excess_weight", drills.DRILL_HEAVY_LBF * LBF),),
           state=f", {drills.DRILL_HEAVY_LBF:,.0f} lb heavy"),
    _drill("flooding", "Drill: flooding",
           f"{drills.DRILL_FLOODING_KG_S:g} kg/s into the engine room: planes up, speed up, blow (key B) "
           "before the depth runs away."),
)}


def score(exercise: Exercise, time_s: np.ndarray, depth_m: np.ndarray, stern_rad: np.ndarray,
          bow_rad: np.ndarray) -> dict:
    """The score of a run of `exercise` from its recorded time (s), depth (m) and plane angles (rad)."""
    keep = time_s >= exercise.event_s - 1e-9
    t, depth = time_s[keep], depth_m[keep] / FT
    error = depth - exercise.target_depth_ft
    outside = np.abs(error) > exercise.tolerance_ft
    if outside[-1]:
        settle = None
    else:
        last_out = np.flatnonzero(outside)
        settle = 0.0 if len(last_out) == 0 else float(t[last_out[-1] + 1] - exercise.event_s)
    if exercise.change:
        direction = np.sign(exercise.target_depth_ft - exercise.initial_depth_ft)
        overshoot = max(0.0, float(np.max(direction * error)))
    else:
        overshoot = float(np.max(np.abs(error)))
    h = float(t[1] - t[0]) if len(t) > 1 else 1.0
    rates = np.concatenate([np.diff(stern_rad[keep]), np.diff(bow_rad[keep])]) / h / DEG
    activity = float(np.sqrt(np.mean(rates ** 2))) if len(rates) else 0.0
    settle_for_total = settle if settle is not None else float(t[-1] - exercise.event_s) + NOT_SETTLED_PENALTY_S
    return {"settle_time_s": settle, "overshoot_ft": overshoot, "plane_activity_deg_s": activity,
            "total": settle_for_total / 10.0 + overshoot + activity}


def drill_score(exercise: Exercise, time_s: np.ndarray, depth_m: np.ndarray, stern_rad: np.ndarray,
                bow_rad: np.ndarray, sail_height_ft: float | None) -> dict:
    """A drill's score: the hold's (recovery time as settle_time_s, largest excursion as overshoot_ft,
    plane activity) with the deepest depth (ft) and whether the sail broke the surface (calm sea level)."""
    got = score(exercise, time_s, depth_m, stern_rad, bow_rad)
    keep = time_s >= exercise.event_s - 1e-9
    depth_ft = depth_m[keep] / FT
    broached = sail_height_ft is not None and bool(np.min(depth_ft) < sail_height_ft)
    got.update(deepest_ft=float(np.max(depth_ft)), surfaced=broached, collapse=False)
    if broached:
        got["total"] += drills.BROACH_PENALTY
    return got


def plant_has_sea(plant_fmu: str | Path) -> bool:
    """Does this plant FMU accept a sea (sea_state > 0)? Asked of the FMU itself: a partner's plant may
    refuse one at initialisation or lack the parameter."""
    with FmuInstance(plant_fmu, "plant-probe") as plant:
        if "sea_state" not in plant.variables:
            return False
        try:
            plant.initialize(0.0, 10.0, {"sea_state": PERISCOPE_SEA_STATE})
            plant.do_step(0.0, thesis.SAMPLE_PERIOD)
        except Exception:   # FmuCallError: the FMU refused it
            return False
    return True


class AutopilotScores:
    """The autopilot's score per (exercise, plant, controller, gain source), computed once in a background
    thread; the scenario carries the controller's gain_source (gain_computer.configured) if it has one."""

    def __init__(self, judge=None):
        self.judge = judge           # alarms.Judge: a drill's headless session is lost below collapse depth
        self._lock = threading.Lock()
        self._futures: dict[tuple, Future] = {}
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="autopilot-score")

    def get(self, exercise: Exercise, scenario, plant_fmu: Path, controller_fmu: Path) -> Future:
        key = (exercise.name, str(Path(plant_fmu).resolve()), str(Path(controller_fmu).resolve()),
               scenario.controller_parameters.get(gain_computer.PARAMETER))
        with self._lock:
            future = self._futures.get(key)
            if future is None:
                runner = _autopilot if exercise.casualty is None else self._autopilot_drill
                future = self._futures[key] = self._pool.submit(runner, exercise, scenario, plant_fmu,
                                                                controller_fmu)
            return future

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def _autopilot_drill(self, exercise: Exercise, scenario, plant_fmu: Path, controller_fmu: Path) -> dict:
        """The 8080's own recovery: a headless Session in autopilot mode suffers the drill's casualty."""
        from orchestrator.trainer.session import Session
        source = scenario.controller_parameters.get(gain_computer.PARAMETER, "table")
        session = Session(plant_fmu, controller_fmu, judge=self.judge, gain_source=source)
        try:
            attempt = Attempt(exercise, None)
            session.start_exercise(attempt, scenario)
            session.pause()
            while not attempt.done:
                session.single_step()
            return attempt.score
        finally:
            session.close()


def _autopilot(exercise: Exercise, scenario, plant_fmu: Path, controller_fmu: Path) -> dict:
    result = run(scenario, plant_fmu, controller_fmu)
    return score(exercise, result.time, result["plant.depth"], result["plant.stern_plane"],
                 result["plant.bow_plane"])


class Attempt:
    """An exercise under way in a session: done at its end, then scored from the session's record."""

    def __init__(self, exercise: Exercise, autopilot: Future | None):
        self.exercise, self._autopilot = exercise, autopilot
        self.done = False
        self.score = None
        self.failed = None           # why the attempt failed (the boat lost), else None
        self.reported = False        # its result handed to the session's on_result
        self.elapsed_s = 0.0

    def again(self) -> "Attempt":
        return Attempt(self.exercise, self._autopilot)

    def update(self, session) -> None:
        self.elapsed_s = session.stepper.time
        if not self.done and session.lost is not None:   # no score (a drill: no total): the attempt failed
            self.done = True
            self.failed = f"the boat went {session.lost['reason']} at {session.lost['t_s']:.1f} s"
            if self.exercise.casualty is not None:
                self.score = dict(self._score(session), collapse=True, total=None)
        if not self.done and self.elapsed_s >= self.exercise.duration_s - 1e-9:
            self.done = True
            self.score = self._score(session)

    def _score(self, session) -> dict:
        recorded = (session.recorded_time(), session.recorded("plant.depth"), session.recorded("plant.stern_plane"),
                    session.recorded("plant.bow_plane"))
        if self.exercise.casualty is None:
            return score(self.exercise, *recorded)
        sail = None if session.judge is None else session.judge.depths.sail_height_ft
        return drill_score(self.exercise, *recorded, sail)

    def autopilot_score(self):
        f = self._autopilot
        if f is None or not f.done() or f.cancelled() or f.exception() is not None:
            return None
        return f.result()

    def status(self) -> dict:
        return {"name": self.exercise.name, "elapsed_s": self.elapsed_s, "done": self.done,
                "score": self.score, "failed": self.failed, "autopilot_score": self.autopilot_score()}
