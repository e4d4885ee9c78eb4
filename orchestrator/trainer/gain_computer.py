"""The gain computer as the trainer sees it (issue 21; docs/controller.md "The gain computer: a second 8080").

Controller8080's fixed parameter `gain_source` ("table" | "computed") picks where the control CPU's gains come
from; being fixed, a change takes a new start of the controller (Session.set_gain_source: the run goes back
to t = 0). Each sample carries the gain computer's outputs and what the session derives from them on the
pass timeline: when the solution in flight began and when the newest set was posted (its start plus its
T-states at the controller's clock).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from fmu_common import thesis
from orchestrator.fmu_instance import read_fmu
from orchestrator.scenario import Scenario

GAIN_SOURCES = ("table", "computed")
PARAMETER = "gain_source"
STATES = 4     # G(I, J), I = 1..4: the law's y = [z - z_ord, dz/dt, theta - theta_ord, dtheta/dt]
PLANES = ("stern", "bow")   # J = 1, 2


def offered(variables) -> bool:
    """Whether a controller (its model variables by name) has the gain computer's parameter."""
    return PARAMETER in variables


def controller_offers(controller_fmu: Path) -> bool:
    """The same, from the controller FMU's model description (the server asks once at start)."""
    return offered({v.name for v in read_fmu(controller_fmu, f"--controller {controller_fmu}").modelVariables})


def configured(scenario: Scenario, gain_source: str) -> Scenario:
    """The scenario with the controller's gain_source set (always: a reset FMU is not relied on to forget)."""
    return replace(scenario, controller_parameters={**scenario.controller_parameters, PARAMETER: gain_source})


def clock_hz(controller_variables) -> float:
    """The controller's clock (Hz): its `clock_frequency` start value, which the trainer never sets; the
    gain computer's T-states count on the same common clock (controller8080_fmu.py)."""
    variable = controller_variables.get("clock_frequency")
    return float(variable.start) if variable is not None and variable.start else thesis.CLOCK_FREQUENCY


@dataclass
class Watch:
    """Follows the gain computer pass by pass: a solution starts at a pass where it is busy and was not
    (or where a post was seen and it is busy again: the next one began at once); the newest set was posted
    at its solution's start + its T-states / clock. Times are the passes' simulated times (s)."""

    clock_hz: float
    busy: bool = False
    solutions: int = 0
    solving_since_s: float | None = None   # the pass the solution in flight began at
    posted_s: float | None = None          # when the newest set was posted

    def after_pass(self, pass_s: float, busy: bool, solutions: int, cycles: int) -> None:
        if solutions > self.solutions and self.solving_since_s is not None:
            self.posted_s = self.solving_since_s + cycles / self.clock_hz
        if busy and (not self.busy or solutions > self.solutions):
            self.solving_since_s = pass_s
        elif not busy:
            self.solving_since_s = None
        self.busy, self.solutions = busy, solutions


def sample_fields(get, watch: Watch | None) -> dict:
    """The sample's gain computer fields (docs/trainer.md, SAMPLE); all null for a controller without one.
    `get(name)` reads a recorded output ("controller.<name>") or None."""
    busy, solutions, cycles = (get(f"controller.{n}") for n in
                               ("gain_computer_busy", "gain_solutions", "gain_solution_cycles"))
    if watch is None or solutions is None:
        return dict.fromkeys(("gain_computer_busy", "gain_solutions", "gain_solution_cycles",
                              "gain_solution_s", "gain_solving_since_s", "gain_posted_s", "gains"))
    solutions, cycles = int(solutions), int(cycles)
    gains = None
    if solutions:   # 0 before the first set and in table mode: no numbers to show
        gains = {plane: [get(f"controller.gain_{plane}_{i}") for i in range(1, STATES + 1)] for plane in PLANES}
    return {"gain_computer_busy": bool(busy), "gain_solutions": solutions, "gain_solution_cycles": cycles,
            "gain_solution_s": cycles / watch.clock_hz if solutions else None,
            "gain_solving_since_s": watch.solving_since_s, "gain_posted_s": watch.posted_s, "gains": gains}
