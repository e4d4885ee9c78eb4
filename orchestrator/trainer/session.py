"""One trainee's simulation: the plant and Controller8080 FMUs stepped by orchestrator.master.Stepper (the
loop of `orchestrator run`), paced against a clock, in autopilot or manual mode.

Not thread-safe by design: the server calls every method of one session from that session's own worker
thread, so its FMUs are always called from one thread and never concurrently.

Pacing: while running, the simulation is due at step n0 + floor((clock - w0) * factor / h) (anchor w0, n0
set at play, at every speed change and after a slip); advance() steps up to that, at most `max_steps` and
`budget_s` of work per call. `lag_s` is how far behind its pace the simulation is when advance() returns (whole steps due and not
yet done, in wall-clock s). Behind by more than MAX_LAG_S, the pace is re-anchored (the simulation slows down
instead of racing to catch up) and the slip is added to `slipped_s`.
"""

from __future__ import annotations

import math
import secrets
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from fmu_common import thesis
from fmu_common.units import DEG, FT
from orchestrator.connections import default_map
from orchestrator.fmu_instance import FmuInstance
from orchestrator.master import Ordering, Stepper
from orchestrator.scenario import MAX_DURATION, Change, Scenario, trim_scenario
from orchestrator.trainer import drills
from orchestrator.trainer import gain_computer as gc
from orchestrator.trainer.alarms import LOSS, Judge
from orchestrator.trainer.record import SessionRecord

SPEED_FACTOR_MIN, SPEED_FACTOR_MAX = 1.0, 50.0   # time acceleration (simulated s per wall-clock s)
MAX_LAG_S = 2.0            # wall-clock s behind pace before the pace is re-anchored
RECORD_LIMIT = 28_800      # samples kept for the CSV, all parts together: 4 h of simulated time at h = 0.5 s
FREE_PLAY = "free play"    # the record's label of a part that is no exercise
ORDERED_DEPTH_MAX_FT = 800.0   # inside the 8080's ordered-depth A/D range (+-832 ft at 1 inch per count)
ORDERED_PITCH_MAX_DEG = 30.0
SPEED_MAX_FTPS = 40.0      # command speed; trim is 25.34 ft/s
C_MIN, C_MAX = 8.0, 12.0   # control weights the gain table covers (controller_fmu.channels C_MIN/MAX_COUNTS)
IW_MIN, IW_MAX = 1, 5      # weight selectors (thesis)
MODES = ("autopilot", "manual")

# what a session reads and sets by name (docs/CONVENTIONS.md): the trainer takes no connection map
VARIABLES_USED = {
    "plant": ("stern_plane_order", "bow_plane_order", "rudder_order", "command_speed", "depth", "pitch",
              "speed", "stern_plane", "bow_plane", "rudder"),
    "controller": ("depth", "pitch", "speed", "ordered_depth", "ordered_pitch", "c1", "c2", "iw1", "iw2",
                   "error_limiter", "stern_plane_order", "bow_plane_order"),
}

# SI -> the page's units
_TO_FT, _TO_DEG = 1.0 / FT, 1.0 / DEG


@dataclass
class Commands:
    """What the trainee has set (thesis units): orders, weights, manual plane/rudder/speed orders."""

    ordered_depth_ft: float = thesis.TRIM_DEPTH_FT
    ordered_pitch_deg: float = 0.0
    command_speed_ftps: float = thesis.TRIM_SPEED_FTPS
    rudder_deg: float = 0.0
    stern_plane_deg: float = 0.0
    bow_plane_deg: float = 0.0
    iw1: int = thesis.NOMINAL_WEIGHT_SELECTOR
    iw2: int = thesis.NOMINAL_WEIGHT_SELECTOR
    c1: float = thesis.NOMINAL_CONTROL_WEIGHT
    c2: float = thesis.NOMINAL_CONTROL_WEIGHT

    def si(self) -> dict[str, float | int]:
        """Scenario command keys (orchestrator.scenario.COMMANDS) -> SI values."""
        return {"ordered_depth": self.ordered_depth_ft * FT, "ordered_pitch": self.ordered_pitch_deg * DEG,
                "command_speed": self.command_speed_ftps * FT, "rudder": self.rudder_deg * DEG,
                "c1": self.c1, "c2": self.c2, "iw1": self.iw1, "iw2": self.iw2}

    @classmethod
    def from_si(cls, values: dict, keep: "Commands") -> "Commands":
        """The scenario's command values (SI) with the manual plane orders of `keep`."""
        return cls(values["ordered_depth"] * _TO_FT, values["ordered_pitch"] * _TO_DEG,
                   values["command_speed"] * _TO_FT, values["rudder"] * _TO_DEG,
                   keep.stern_plane_deg, keep.bow_plane_deg, int(values["iw1"]), int(values["iw2"]),
                   float(values["c1"]), float(values["c2"]))


LAWS = ("heading_autopilot", "trim_control")   # the laws the trainee switches (scenario.SWITCHES)


def _both_laws_wired(scenario: Scenario) -> Scenario:
    """The scenario with both laws' outputs connected, so the trainee can switch them mid-run: the switch
    values themselves are delivered by Session._start_laws; a law switched off makes no pump order, and the
    rudder is then held at the trainee's order (Session._apply_manual)."""
    return replace(scenario, initial={**scenario.initial, **dict.fromkeys(LAWS, True)})


def free_play(sample_period: float = thesis.SAMPLE_PERIOD) -> Scenario:
    """The session's default: trimmed at 100 ft and 25.34 ft/s, nothing scheduled, a day long."""
    return replace(trim_scenario(sample_period, MAX_DURATION), name="trainer",
                   description="training session (free play)")


class Session:
    """A live simulation: a plant and a Controller8080 instance. close() frees them; a closed session does
    nothing more. `judge` (alarms.Judge) raises the alarms of each sample; below collapse depth the run
    stops (`lost`) until a reset or another exercise."""

    def __init__(self, plant_fmu: str | Path, controller_fmu: str | Path,
                 clock: Callable[[], float] = time.monotonic, record_limit: int = RECORD_LIMIT,
                 stamp: Callable[[], float] = time.time, judge: Judge | None = None,
                 on_result: Callable | None = None, gain_source: str = "table"):
        self.id = secrets.token_hex(16)   # 128 random bits: the CSV's address, never a path
        self.clock, self.stamp = clock, stamp
        self.mode = "autopilot"
        self.factor = 1.0
        self.running = False
        self.error_limiter = True
        self.gain_source = gain_source   # Controller8080's gain_source (gain_computer.py); fixed: set at start
        self.commands = Commands()
        self.laws = dict.fromkeys(LAWS, False)   # the heading autopilot and the trim loop, as switched now
        self.ordered_heading_deg = 0.0
        self.slipped_s = 0.0
        self.closed = False
        self.exercise = None          # orchestrator.trainer.exercises.Attempt while one runs
        self.judge = judge
        self.on_result = on_result    # on_result(session, attempt) once an attempt is done (results.py)
        self.trainee = ""             # the name the page signed in with
        self.casualties: dict[str, object] = {}   # plant input -> value (SI) the instructor holds it at
        self._pending: list[tuple[int, str, object]] = []   # (step, input, value) still to come
        self.named: list[drills.Active] = []       # named casualties under way (drills.py)
        self._named_pending: list[tuple[int, drills.Casualty]] = []   # (step, casualty) still to come
        self.blow = False             # the trainee's emergency main ballast blow (the valves open)
        self._plane_limit = None      # rad, the served plant's (read when a jam first needs it)
        self._plant_fmu = plant_fmu
        self.last_sample: dict | None = None       # the latest sample (the instructor's page reads it)
        self.lost = None              # {"reason", "t_s"} once the boat went below collapse depth
        self.record = SessionRecord(record_limit)
        self.plant = self.controller = None
        try:
            self.plant = FmuInstance(plant_fmu, "plant")
            self.controller = FmuInstance(controller_fmu, "controller")
        except BaseException:
            self.close()
            raise
        self._offers_gain_source = gc.offered(self.controller.variables)
        self._gain_clock_hz = gc.clock_hz(self.controller.variables)
        self._fresh = True
        try:
            self.start(free_play())
        except BaseException:
            self.close()
            raise

    # ----- life cycle -----
    def start(self, scenario: Scenario, label: str | None = None) -> None:
        """Back to t = 0 of `scenario` (its initial state and commands, then its schedule), paused; mode,
        speed factor and the manual plane orders are kept. The record begins a new part, `label` (by
        default that of the exercise under way, else free play)."""
        if not self._fresh:
            for fmu in (self.plant, self.controller):
                fmu.reset()
        self._fresh = False
        scenario = replace(scenario, error_limiter=self.error_limiter)
        if self._offers_gain_source:
            scenario = gc.configured(scenario, self.gain_source)
        self.scenario = scenario
        self._gain_watch = gc.Watch(self._gain_clock_hz) if self._offers_gain_source else None
        self.stepper = Stepper(_both_laws_wired(scenario), self.plant, self.controller, default_map(),
                               Ordering.GAUSS_SEIDEL)
        self._start_laws(scenario)
        self.h = scenario.sample_period
        self._last_step = int(round(scenario.duration / self.h))
        self.commands = Commands.from_si(scenario.initial, self.commands)
        self._held: dict = {}   # the plant inputs held over the connected ones (_apply_manual); none yet
        self._col = {name: i for i, name in enumerate(self.stepper.columns)}
        if label is None:
            label = FREE_PLAY if self.exercise is None else f"exercise {self.exercise.exercise.name}"
        self.record.begin(label, scenario)
        self.lost = None
        self.casualties, self._pending = {}, []   # a new start is a sound boat again
        self.named, self._named_pending, self.blow = [], [], False
        self.last_sample = self.sample()
        self._record(self.last_sample)
        self._apply_manual()
        self.running = False
        self.lag_s = 0.0
        if self.exercise is not None:   # a reset during an exercise starts the attempt again
            self.exercise = self.exercise.again()
            self._arm_drill()

    def start_exercise(self, attempt, scenario: Scenario) -> None:
        """Start an exercise (orchestrator.trainer.exercises.Attempt) from t = 0 of its scenario, running."""
        self.exercise = None
        self.start(scenario, f"exercise {attempt.exercise.name}")
        self.exercise = attempt
        self._arm_drill()
        self.play()

    def _arm_drill(self) -> None:
        """A drill's casualty (exercises.Exercise.casualty) scheduled at its event."""
        exercise = self.exercise.exercise
        if exercise.casualty is not None:
            self.inject_casualty(drills.CASUALTIES[exercise.casualty], exercise.event_s)

    def leave_exercise(self) -> None:
        """Back to free play at t = 0, paused."""
        self.exercise = None
        self.start(free_play())

    def close(self) -> None:
        """Terminate and free its FMU instances (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self.running = False
        self.exercise = None
        for fmu in (self.controller, self.plant):
            if fmu is not None:
                fmu.close()

    # ----- pacing -----
    def play(self) -> None:
        if not self.running and self.stepper.n < self._last_step and self.lost is None:
            self.running = True
            self._anchor()

    def pause(self) -> None:
        self.running = False
        self.lag_s = 0.0

    def set_factor(self, factor: float) -> None:
        self.factor = float(factor)
        if self.running:
            self._anchor()

    def _anchor(self) -> None:
        self._anchor_wall, self._anchor_n = self.clock(), self.stepper.n

    def _due(self) -> int:
        return self._anchor_n + int(math.floor((self.clock() - self._anchor_wall) * self.factor / self.h))

    def advance(self, max_steps: int, budget_s: float | None = None) -> list[dict]:
        """While running: the steps due by now, at most max_steps and (if given) no more than budget_s of
        work (perf_counter s: the frame goes out and the rest follows in the next); the samples computed."""
        if not self.running or self.closed:
            return []
        todo = max(0, min(self._due() - self.stepper.n, max_steps, self._last_step - self.stepper.n))
        samples = []
        started = time.perf_counter()
        for _ in range(todo):
            samples.append(self._step())
            if self.lost is not None or budget_s is not None and time.perf_counter() - started > budget_s:
                break
        due = self._due()
        if self.stepper.n >= self._last_step or self.lost is not None:
            self.pause()
            return samples
        behind_s = max(0, due - self.stepper.n) * self.h / self.factor
        if behind_s > MAX_LAG_S:
            self.slipped_s += behind_s
            self._anchor()
        self.lag_s = behind_s
        return samples

    def single_step(self) -> list[dict]:
        """Pause, then one sample period."""
        self.pause()
        if self.closed or self.stepper.n >= self._last_step or self.lost is not None:
            return []
        return [self._step()]

    def _step(self) -> dict:
        stepper = self.stepper
        stepper.deliver(stepper.schedule.get(stepper.n))
        self._note_scheduled(stepper.n)
        self._start_casualties(stepper.n)
        held = self.held_casualties()   # what the casualties held over this step (the CSV's column)
        stepper.step()
        self._named_after_step()
        self._watch_gain_computer()
        sample = self.last_sample = self.sample()
        self._record(sample, held)
        if LOSS in sample["alarms"]:   # below collapse depth: the boat is lost, the run ends here
            self.lost = {"reason": "below collapse depth", "t_s": stepper.time}
            self.pause()
        attempt = self.exercise
        if attempt is not None:
            attempt.update(self)
            if attempt.done and not attempt.reported:
                attempt.reported = True
                if self.on_result is not None:
                    self.on_result(self, attempt)
        return sample

    # ----- the page's messages -----
    def apply(self, kind: str, fields: dict, prepare_exercise: Callable[[str, str], tuple]) -> list[dict]:
        """Act on a checked message (protocol.schema's `kind` and its fields); the samples it computed (a
        single step, or the boat at t = 0 after a reset, a new gain source or an exercise's start).
        prepare_exercise(name, gain_source) gives (exercises.Attempt, its scenario)."""
        handlers = {"control": self._control, "speed": self.set_factor, "mode": self.set_mode,
                    "manual": self.set_commands, "orders": self.set_commands, "weights": self._weights,
                    "exercise": lambda name: self._exercise(name, prepare_exercise),
                    "trainee": self._sign_in, "laws": self.set_laws, "blow": self.set_blow,
                    "gains": self.set_gain_source}
        return handlers[kind](**fields) or []

    def _control(self, action: str) -> list[dict] | None:
        if action == "play":
            self.play()
        elif action == "pause":
            self.pause()
        elif action == "step":
            return self.single_step()
        else:   # reset
            self.start(self.scenario)
            return [self.sample()]   # the boat back at t = 0, before any step
        return None

    def _sign_in(self, name: str) -> None:
        self.trainee = name

    def _weights(self, error_limiter: bool | None = None, **weights) -> None:
        if weights:
            self.set_commands(**weights)
        if error_limiter is not None:
            self.set_error_limiter(error_limiter)

    def _exercise(self, name: str | None, prepare_exercise: Callable[[str, str], tuple]) -> list[dict]:
        if name is None:
            self.leave_exercise()
        else:
            self.start_exercise(*prepare_exercise(name, self.gain_source))
        return [self.sample()]   # the run (re)started at t = 0

    # ----- commands -----
    def set_mode(self, mode: str) -> None:
        self.mode = mode
        self._apply_manual()

    def set_commands(self, **changes) -> None:
        """Thesis-unit fields of Commands; orders and weights reach the FMUs before the next step."""
        for key, value in changes.items():
            setattr(self.commands, key, value)
        si = self.commands.si()
        delivered = {}
        for key in ("ordered_depth", "ordered_pitch", "command_speed", "rudder", "c1", "c2", "iw1", "iw2"):
            field_name = {"ordered_depth": "ordered_depth_ft", "ordered_pitch": "ordered_pitch_deg",
                          "command_speed": "command_speed_ftps", "rudder": "rudder_deg"}.get(key, key)
            if field_name in changes:
                self.stepper.command(key, si[key])
                delivered[key] = si[key]
        if delivered:
            self.record.note(Change(self.stepper.time, delivered))
        self._apply_manual()

    # ----- the heading autopilot and the trim loop (issue 20) -----
    def _start_laws(self, scenario: Scenario) -> None:
        """The laws as the scenario switches them at t = 0, delivered at step 0 over _both_laws_wired's."""
        self.laws = {law: bool(scenario.initial.get(law, False)) for law in LAWS}
        self.ordered_heading_deg = scenario.initial.get("ordered_heading", 0.0) * _TO_DEG
        for law, on in self.laws.items():
            ep = self.stepper.cmap.commands.get(law)
            if ep is not None:
                self.stepper.schedule.setdefault(0, {})[(ep.role, ep.name)] = on

    def set_laws(self, heading_autopilot: bool | None = None, trim_control: bool | None = None,
                 ordered_heading_deg: float | None = None) -> None:
        """Switch the heading autopilot or the trim loop, or order a heading (deg), before the next pass."""
        delivered = {}
        for law, on in (("heading_autopilot", heading_autopilot), ("trim_control", trim_control)):
            if on is not None:
                self.laws[law] = bool(on)
                self.stepper.command(law, bool(on))
                delivered[law] = bool(on)
        if ordered_heading_deg is not None:
            self.ordered_heading_deg = float(ordered_heading_deg)
            self.stepper.command("ordered_heading", self.ordered_heading_deg * DEG)
            delivered["ordered_heading"] = self.ordered_heading_deg * DEG
        if delivered:
            self.record.note(Change(self.stepper.time, delivered))
        self._apply_manual()

    def _laws_sample(self, get) -> dict:
        """The sample's heading and trim fields (docs/trainer.md, SAMPLE)."""
        tons = 1.0 / 1000.0
        steering = {"rudder_order_deg": get("controller.rudder_order", _TO_DEG)} if self.laws["heading_autopilot"] else {}
        return {"ordered_heading_deg": self.ordered_heading_deg, **self.laws, **steering,
                "forward_trim_tank_t": get("plant.forward_trim_tank", tons),
                "after_trim_tank_t": get("plant.after_trim_tank", tons),
                "auxiliary_tank_t": get("plant.auxiliary_tank", tons),
                "trim_pump_order": get("controller.trim_pump_order"),
                "ballast_pump_order": get("controller.ballast_pump_order")}

    # ----- the gain computer (issue 21) -----
    def set_gain_source(self, gain_source: str) -> list[dict]:
        """Controller8080's gain_source is a fixed parameter: another one is a new start of both FMUs, back
        to t = 0 of free play or of the exercise under way, paused (as a reset); the boat at t = 0. One the
        controller refuses raises protocol.Refused after a new start with the source it had."""
        if gain_source != self.gain_source:
            previous, self.gain_source = self.gain_source, gain_source
            try:
                self.start(self.scenario)
                # our FMUs log a refused parameter at initialisation and fail their first step with it
                why = "; ".join(self.controller.errors())
            except Exception as exc:
                why = str(exc)
            if why:   # refused (computed gains on another ROM or rate estimator): back to the source it had
                self.gain_source = previous
                self.start(self.scenario)
                from orchestrator.trainer.protocol import Refused   # (protocol imports this module)
                raise Refused(f"gain_source: the controller cannot run {gain_source!r} ({why}); the run started "
                              f"again with {previous!r}", "gain_source")
        return [self.sample()]

    def _watch_gain_computer(self) -> None:
        """After a step: the pass just made (at the step's start) seen by the gain computer's Watch."""
        if self._gain_watch is None:
            return
        row, col = self.stepper.row(), self._col
        self._gain_watch.after_pass(self.stepper.time - self.h, bool(row[col["controller.gain_computer_busy"]]),
                                    int(row[col["controller.gain_solutions"]]),
                                    int(row[col["controller.gain_solution_cycles"]]))

    def set_error_limiter(self, on: bool) -> None:
        """Controller8080's `error_limiter` is a tunable parameter (the firmware reads the switch at every
        pass, controller.asm), set before the next pass: the thesis's switch thrown between two passes."""
        if bool(on) != self.error_limiter:
            self.controller.set("error_limiter", bool(on))
            self.error_limiter = bool(on)

    def _apply_manual(self) -> None:
        """The plant inputs held over the connected ones: the trainee's planes in manual mode, then the
        instructor's casualties (which win: a casualty does not yield to an order)."""
        held = {}
        if self.mode == "manual":
            held = {"stern_plane_order": self.commands.stern_plane_deg * DEG,
                    "bow_plane_order": self.commands.bow_plane_deg * DEG}
        if not self.laws["heading_autopilot"]:   # the rudder is wired to the 8080: the trainee's order wins
            held["rudder_order"] = self.commands.rudder_deg * DEG
        if self.blow:
            held["main_ballast_blow"] = True
        held.update(self.held_casualties())
        released = self._held.keys() - held.keys()
        if released:
            # a released input gets the trainee's command again (commands are set once, not every step), or
            # its start value: one nothing connects keeps its last value (a connected one is written again
            # before the next step anyway)
            commanded = {ep.name: key for key, ep in self.stepper.cmap.commands.items() if ep and ep.role == "plant"}
            si = self.commands.si()
            for name in sorted(released):
                key = commanded.get(name)
                self.plant.set(name, si[key] if key in si else _start_value(self.plant.variables[name]))
        self._held = held
        self.stepper.override(held or None)

    def set_blow(self, on: bool) -> None:
        """The trainee's emergency main ballast blow: the plant's blow valves open (True) or shut."""
        self.blow = bool(on)
        self._apply_manual()

    def held_casualties(self) -> dict:
        """Every plant input a casualty holds (SI): the named ones', then the instructor's raw inputs."""
        held = {}
        for active in self.named:
            held.update(active.holds)
        held.update(self.casualties)
        return held

    # ----- the instructor's casualties -----
    def inject(self, name: str, value, at_s: float | None = None) -> None:
        """Hold plant input `name` at `value` (SI, its type) from simulated time at_s (None: the next step)."""
        self._pending.append((self._step_at(at_s), name, value))
        self._start_casualties(self.stepper.n)

    def inject_casualty(self, casualty: drills.Casualty, at_s: float | None = None) -> None:
        """A named casualty (drills.CASUALTIES) from simulated time at_s (None: the next step)."""
        self._named_pending.append((self._step_at(at_s), casualty))
        self._start_casualties(self.stepper.n)

    def _step_at(self, at_s: float | None) -> int:
        return self.stepper.n if at_s is None else max(self.stepper.n, int(math.ceil(at_s / self.h - 1e-9)))

    def clear_casualties(self) -> None:
        """Every casualty released (the plant's inputs connected again) and none pending."""
        self.casualties, self._pending = {}, []
        self.named, self._named_pending = [], []
        self._apply_manual()

    def _start_casualties(self, n: int) -> None:
        due = [p for p in self._pending if p[0] <= n]
        named = [p for p in self._named_pending if p[0] <= n]
        if due or named:
            self._pending = [p for p in self._pending if p[0] > n]
            self._named_pending = [p for p in self._named_pending if p[0] > n]
            for _, name, value in due:
                self.casualties[name] = value
            for _, casualty in named:
                if casualty.jam is not None and self._plane_limit is None:
                    from orchestrator.trainer.limits import served_limits
                    self._plane_limit = served_limits(self._plant_fmu).plane_limit
                self.named.append(drills.Active(casualty, n * self.h, self._plane_limit))
            self._apply_manual()

    def _named_after_step(self) -> None:
        """A jam's surface watched after each step: stopped at its full angle, it is jammed there."""
        changed = False
        row = None
        for active in self.named:
            column = active.casualty.surface
            if column is None or active.jammed_s is not None:
                continue
            row = self.stepper.row() if row is None else row
            changed |= active.after_step(self.stepper.time, float(row[self._col[column]]))
        if changed:
            self._apply_manual()

    def _note_scheduled(self, n: int) -> None:
        """A scheduled change (an exercise's) shows in the commands and the CSV's ordered depth."""
        scheduled = self.stepper.schedule.get(n)
        if not scheduled:
            return
        by_endpoint = {(ep.role, ep.name): key for key, ep in self.stepper.cmap.commands.items() if ep}
        values = {by_endpoint[k]: v for k, v in scheduled.items() if k in by_endpoint}
        if values:
            merged = {**self.commands.si(), **values}
            self.commands = Commands.from_si(merged, self.commands)
            self.record.note(Change(self.stepper.time, values))
            self._apply_manual()   # a scheduled rudder order is held over the 8080's wired rudder output

    # ----- what the page sees -----
    def sample(self) -> dict:
        """The latest sample in the page's units (docs/trainer.md, SAMPLE)."""
        row = self.stepper.row()
        col = self._col

        def get(name, factor=1.0):
            i = col.get(name)
            return None if i is None else row[i] * factor

        c = self.commands
        manual = self.mode == "manual"
        ctrl_stern = get("controller.stern_plane_order", _TO_DEG)
        ctrl_bow = get("controller.bow_plane_order", _TO_DEG)
        compute = get("controller.compute_time")
        sample = {
            "t_s": self.stepper.time, "wall_s": self.stamp(),
            "depth_ft": get("plant.depth", _TO_FT), "pitch_deg": get("plant.pitch", _TO_DEG),
            "speed_ftps": get("plant.speed", _TO_FT), "heading_deg": get("plant.heading", _TO_DEG),
            "roll_deg": get("plant.roll", _TO_DEG), "wave_elevation_ft": get("plant.wave_elevation", _TO_FT),
            "stern_plane_deg": get("plant.stern_plane", _TO_DEG), "bow_plane_deg": get("plant.bow_plane", _TO_DEG),
            "rudder_deg": get("plant.rudder", _TO_DEG),
            "stern_order_deg": c.stern_plane_deg if manual else ctrl_stern,
            "bow_order_deg": c.bow_plane_deg if manual else ctrl_bow,
            "rudder_order_deg": c.rudder_deg,
            "controller_stern_order_deg": ctrl_stern, "controller_bow_order_deg": ctrl_bow,
            "ordered_depth_ft": c.ordered_depth_ft, "ordered_pitch_deg": c.ordered_pitch_deg,
            "command_speed_ftps": c.command_speed_ftps,
            "cycles": _int(get("controller.cycles")),
            "busy_fraction": None if compute is None else compute / self.h,
            "dac_stern": _int(get("controller.dac_stern")), "dac_bow": _int(get("controller.dac_bow")),
            "clamp_flags": _int(get("controller.clamp_flags")), "table_index": _int(get("controller.table_index")),
        }
        sample.update(self._laws_sample(get))
        sample.update(gc.sample_fields(get, self._gain_watch))
        sample["alarms"] = [] if self.judge is None else self.judge.active(sample)
        return sample

    def status(self) -> dict:
        c = self.commands
        return {"mode": self.mode, "running": self.running, "speed_factor": self.factor,
                "lag_s": self.lag_s, "slipped_s": self.slipped_s, "t_s": self.stepper.time,
                "end_s": self.scenario.duration,
                "weights": {"iw1": c.iw1, "iw2": c.iw2, "c1": c.c1, "c2": c.c2},
                "error_limiter": self.error_limiter,
                "gain_source": self.gain_source if self._offers_gain_source else None,
                "lost": self.lost, "part": self.record.current.name,
                "trainee": self.trainee,
                "casualties": [{"input": k, "value": v} for k, v in self.casualties.items()],
                "pending_casualties": [{"input": k, "value": v, "at_s": n * self.h} for n, k, v in self._pending],
                "named_casualties": [a.status() for a in self.named],
                "pending_named_casualties": [{"name": c.name, "title": c.title, "at_s": n * self.h}
                                             for n, c in self._named_pending],
                "blow": self.blow,
                "exercise": None if self.exercise is None else self.exercise.status()}

    # ----- the record -----
    def _record(self, sample: dict, held: dict | None = None) -> None:
        self.record.add(self.stepper.time, self.stepper.row(), sample["alarms"], held or {})

    def recorded_time(self) -> np.ndarray:
        """s: the times of the current part (as far as the record still holds it)."""
        return self.record.times()

    def recorded(self, column: str) -> np.ndarray:
        """One recorded column (SI) of the current part."""
        return self.record.column(self._col[column])

    def csv(self) -> str:
        """The whole session as CSV: every part, in the format of `orchestrator run` (record.py)."""
        return self.record.csv(self.stepper)


def _start_value(variable):
    """A model variable's start value in its type (what a released input goes back to)."""
    if variable.type == "Boolean":
        return str(variable.start).lower() in ("true", "1")
    if variable.type == "Integer":
        return int(variable.start or 0)
    return float(variable.start or 0.0)


def _int(value):
    return None if value is None else int(value)
