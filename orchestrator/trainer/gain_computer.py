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


def served(controller_fmu: Path) -> dict | None:
    """The hello's `gain_computer` from the controller FMU's model description (the server reads it once at
    start): {"clock_hz"} if it has the gain computer's parameter, else None."""
    variables = {v.name: v for v in read_fmu(controller_fmu, f"--controller {controller_fmu}").modelVariables}
    return {"clock_hz": clock_hz(variables)} if offered(variables) else None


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


# ----- what a trainee waits for: python -m orchestrator.trainer.gain_computer [--plant F] [--controller F]
def _until_posted(session, most_steps: int) -> dict:
    """Single steps until a set newer than the one in use is posted; that sample."""
    posted = session.last_sample["gain_solutions"]
    for _ in range(most_steps):
        sample = session.single_step()[0]
        if sample["gain_solutions"] > posted:
            return sample
    raise RuntimeError(f"no new set within {most_steps} steps")


def measure(plant_fmu: Path, controller_fmu: Path, speed_change_s: float = 60.0) -> list[str]:
    """A computed-gains session from free play: the first set, a weight change (iw1 3 -> 5) and a speed
    order of 15 ft/s (from 25.34), as the trainer's session sees them; then the wall time per step of that
    speed change against the same in table mode, side by side in one process."""
    import time

    from orchestrator.trainer.session import Session
    lines = []
    session = Session(plant_fmu, controller_fmu, gain_source="computed")
    try:
        first = _until_posted(session, 20)
        lines.append(f"first set (from reset at t = 0): {first['gain_solution_cycles']:,} T-states = "
                     f"{first['gain_solution_s']:.3f} s, posted at {first['gain_posted_s']:.3f} s, in use from the "
                     f"sample at {first['t_s']:.1f} s")
        session.set_commands(iw1=5)
        changed = session.stepper.time
        new = _until_posted(session, 20)
        lines.append(f"iw1 3 -> 5 at {changed:.1f} s: {new['gain_solution_cycles']:,} T-states = "
                     f"{new['gain_solution_s']:.3f} s, posted {new['gain_posted_s'] - changed:.3f} s after the change, "
                     f"in use from the sample at {new['t_s']:.1f} s")
    finally:
        session.close()
    per_step = {}
    for source in GAIN_SOURCES:
        session = Session(plant_fmu, controller_fmu, gain_source=source)
        try:
            session.set_commands(command_speed_ftps=15.0)
            steps = int(round(speed_change_s / session.h))
            began = time.perf_counter()
            samples = [session.single_step()[0] for _ in range(steps)]
            per_step[source] = (time.perf_counter() - began) / steps
        finally:
            session.close()
        if source == "computed":
            took = [s["gain_solution_s"] for s in samples if s["gain_solution_s"] is not None]
            busy = sum(bool(s["gain_computer_busy"]) for s in samples) * session.h
            lines.append(f"speed order 25.34 -> 15 ft/s, {speed_change_s:g} s: {samples[-1]['gain_solutions']} sets "
                         f"posted, each {min(took):.3f}-{max(took):.3f} s; busy {busy:g} s of {speed_change_s:g} s; "
                         f"speed {samples[-1]['speed_ftps']:.2f} ft/s at the end")
    lines.append(f"wall time per step over that speed change: table {per_step['table'] * 1e3:.2f} ms, computed "
                 f"{per_step['computed'] * 1e3:.2f} ms ({per_step['computed'] / per_step['table']:.2f}x); a session "
                 f"keeps pace at up to about {0.5 / per_step['computed']:.0f}x with computed gains")
    return lines


def main(argv=None) -> int:
    import argparse
    root = Path(__file__).resolve().parents[2]
    parser = argparse.ArgumentParser(description="what a trainee waits for with computed gains")
    parser.add_argument("--plant", type=Path, default=root / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=root / "fmus" / "Controller8080.fmu")
    args = parser.parse_args(argv)
    print(f"plant {args.plant}, controller {args.controller}")
    for line in measure(args.plant, args.controller):
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
