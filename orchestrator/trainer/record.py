"""A session's whole record: every part of it (free play, each exercise attempt, each reset's new start) in
order, for the CSV the page downloads (docs/trainer.md, "Records").

A part is one run from t = 0 (its scenario, the command changes made in it, its samples and the alarms on at
each). The CSV is each part's `orchestrator run` CSV (orchestrator.report.csv_text of the part as a master
Result) one after the other under one header, with four more columns: `part` (which part a row belongs
to: "1 free play", "2 exercise depth-60ft", ...), `session_time` (simulated s since the session began,
summed over the parts), `alarms` (the names of the alarms on, space-separated) and `casualties` (the plant
inputs the instructor held over the step that ends at the row, "name=value" in SI, space-separated). At most `limit` rows are
kept in all; the oldest go first.
"""

from __future__ import annotations

import csv
import io
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from orchestrator.master import Result
from orchestrator.report import csv_text
from orchestrator.scenario import Change, Scenario

EXTRA_COLUMNS = (("part", ""), ("session_time", "s"), ("alarms", ""), ("casualties", ""))


@dataclass
class Part:
    number: int
    label: str                       # "free play" | "exercise <name>"
    scenario: Scenario
    start_s: float                   # session time (simulated s) at its t = 0
    times: deque = field(default_factory=deque)
    rows: deque = field(default_factory=deque)
    alarms: deque = field(default_factory=deque)
    casualties: deque = field(default_factory=deque)
    changes: list = field(default_factory=list)
    end_s: float = 0.0               # its last sample's time

    @property
    def name(self) -> str:
        return f"{self.number} {self.label}"


class SessionRecord:
    """The parts of one session; the newest is the one being recorded."""

    def __init__(self, limit: int):
        self.limit = limit
        self.parts: list[Part] = []
        self.count = 0               # rows held in all

    def begin(self, label: str, scenario: Scenario) -> Part:
        start = self.parts[-1].start_s + self.parts[-1].end_s if self.parts else 0.0
        number = self.parts[-1].number + 1 if self.parts else 1
        self.parts = [p for p in self.parts if p.times]   # a part that recorded nothing is left out
        self.parts.append(Part(number, label, scenario, start))
        return self.parts[-1]

    @property
    def current(self) -> Part:
        return self.parts[-1]

    def add(self, time_s: float, row: list, alarms: list[str], casualties: dict) -> None:
        part = self.current
        part.times.append(time_s)
        part.rows.append(row)
        part.alarms.append(" ".join(alarms))
        part.casualties.append(" ".join(f"{name}={value!r}" for name, value in casualties.items()))
        part.end_s = time_s
        self.count += 1
        while self.count > self.limit:   # the oldest rows go (a part emptied so goes with them)
            oldest = self.parts[0]
            oldest.times.popleft()
            oldest.rows.popleft()
            oldest.alarms.popleft()
            oldest.casualties.popleft()
            self.count -= 1
            if not oldest.times and len(self.parts) > 1:
                self.parts.pop(0)

    def note(self, change: Change) -> None:
        self.current.changes.append(change)

    def column(self, index: int) -> np.ndarray:
        """One column of the current part (as far as it is still held)."""
        return np.array([row[index] for row in self.current.rows], dtype=float)

    def times(self) -> np.ndarray:
        return np.array(self.current.times, dtype=float)

    def result(self, part: Part, stepper) -> Result:
        """A part as a master Result (its scenario carries the command changes made in it)."""
        times = np.array(part.times, dtype=float)
        rows = np.array(part.rows, dtype=float).reshape(len(times), len(stepper.columns))
        scenario = replace(part.scenario, duration=max(part.end_s, stepper.h),
                           changes=tuple(sorted(part.changes, key=lambda ch: ch.time)))
        return Result(times, {c: rows[:, i].copy() for i, c in enumerate(stepper.columns)}, stepper.units(),
                      scenario, stepper.ordering, {role: str(ep) for role, ep in stepper.roles.items()},
                      stepper.cmap)

    def csv(self, stepper) -> str:
        """The whole session as one CSV (module docstring)."""
        out = io.StringIO(newline="")
        writer = csv.writer(out)
        first = True
        for part in self.parts:
            if not part.times:
                continue
            lines = csv.reader(io.StringIO(csv_text(self.result(part, stepper)), newline=""))
            header, units = next(lines), next(lines)
            if first:
                writer.writerow(header + [name for name, _ in EXTRA_COLUMNS])
                writer.writerow(units + [unit for _, unit in EXTRA_COLUMNS])
                first = False
            for row, t, alarms, casualties in zip(lines, part.times, part.alarms, part.casualties):
                writer.writerow(row + [part.name, repr(part.start_s + t), alarms, casualties])
        return out.getvalue()
