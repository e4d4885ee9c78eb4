"""Closed loop with gains from the gain computer beside the table: the bundled pairs of issue 21.

    python benchmarks/gain_computer_closed_loop.py [--plant FMU] [--controller FMU] [PAIR ...]

Runs each bundled pair S and S-computed (the same scenario but `[controller] gain_source = "computed"`)
through the given FMUs (default the native pair, fmus/native/, else fmus/) and prints, computed minus table:
the largest differences of depth, pitch and the planes' actual angles over the whole run; the overshoot and
settling time of both (orchestrator.report.summarize, what `python -m orchestrator compare S S-computed`
prints beside its overlaid plots); the thesis's cost J = integral of (w1 dz^2 + w2 theta^2 + c1 ds^2 +
c2 db^2) dt (ft, rad; w1 = 1, w2 = 3000, c = 10) from the first command change on; and the gain computer's
timing: sets posted, the solution T-states, the interval between sets, for each command change the first
sets solved from inputs read at or after it and the samples the control CPU first flew on them, and the
table run's row changes (table_index). PAIR: the table scenarios' names (default: all of PAIRS); an unknown
one exits 2 with the scenario loader's message.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from controller_fmu.gain_computer import CLOCK_HZ  # noqa: E402
from orchestrator.master import run  # noqa: E402
from orchestrator.report import summarize  # noqa: E402
from fmu_common.units import FT  # noqa: E402
from orchestrator.scenario import ScenarioError, load_scenario  # noqa: E402

# the table scenario of each bundled pair; its computed twin is NAME-computed
PAIRS = ("thesis-speed-change", "speed-change-depth-60ft", "weight-change-15kn", "weight-change-15kn-kalman",
         "depth-60ft-12.5kn", "depth-60ft-1.5kn")
COMPUTED_SUFFIX = "-computed"
FIRST_SETS = 12          # sets listed after each command change


def first_change(scenario) -> float:
    """s: the first command change of the scenario (the speed or depth order), the start of J."""
    return min(c.time for c in scenario.changes)


def cost(result, start: float) -> float:
    """J from `start` (s) on, ft and rad, left-point rule over the recorded samples."""
    t, s = result.time, result.signals
    keep = t >= start
    ordered = np.array([result.scenario.commands_at(x)["ordered_depth"] for x in t[keep]])
    dz = (s["plant.depth"][keep] - ordered) / FT
    terms = dz ** 2 + 3000.0 * s["plant.pitch"][keep] ** 2 + 10.0 * (s["plant.stern_plane"][keep] ** 2
                                                                     + s["plant.bow_plane"][keep] ** 2)
    return float(np.sum(terms[:-1] * np.diff(t[keep])))


def posts(result) -> tuple[np.ndarray, np.ndarray]:
    """(s, T-states): the sample at which the control CPU first flew on each new set, and how long its
    solution took. A row of the record holds the outputs of the step that ended there, so the step whose
    gain_solutions grew began one row earlier."""
    t, s = result.time, result.signals
    new = np.nonzero(np.diff(s["controller.gain_solutions"]))[0] + 1
    return t[new - 1], s["controller.gain_solution_cycles"][new]


def latched(when: np.ndarray, cycles: np.ndarray, h: float) -> np.ndarray:
    """s: the sample at which each set's solution read its inputs: the last one at least its T-states
    before the sample it was first used at."""
    return np.floor((when - cycles / CLOCK_HZ) / h + 1e-9) * h


def row_changes(result) -> list[tuple[float, int]]:
    """(s, table_index) each time the table run's pass took another speed row."""
    t, iu = result.time, result.signals["controller.table_index"]
    return [(float(t[k]), int(iu[k])) for k in np.nonzero(np.diff(iu))[0] + 1]


def _range(values, fmt: str, unit: str) -> str:
    return f"{format(min(values), fmt)} / {format(float(np.mean(values)), fmt)} / {format(max(values), fmt)} {unit}"


def compare_pair(table_sc, computed_sc, plant: Path, controller: Path) -> None:
    name = table_sc.name
    table, computed = run(table_sc, plant, controller), run(computed_sc, plant, controller)
    a, b = table.signals, computed.signals
    diff = {k: float(np.max(np.abs(b[f"plant.{k}"] - a[f"plant.{k}"])))
            for k in ("depth", "pitch", "stern_plane", "bow_plane")}
    st, sc = summarize(table), summarize(computed)
    start = first_change(table_sc)

    def settle(s) -> str:
        return "n/a" if s.settling_time_s is None else f"{s.settling_time_s:.1f} s"

    print(f"{name} vs {name}{COMPUTED_SUFFIX}:")
    print(f"  max |computed - table|: depth {diff['depth'] / FT:.3f} ft, pitch {math.degrees(diff['pitch']):.3f} "
          f"deg, stern {math.degrees(diff['stern_plane']):.2f} deg, bow {math.degrees(diff['bow_plane']):.2f} deg")
    print(f"  overshoot table / computed {st.overshoot_ft:.2f} / {sc.overshoot_ft:.2f} ft, settling "
          f"{settle(st)} / {settle(sc)}; J from {start:g} s: table {cost(table, start):,.0f}, computed "
          f"{cost(computed, start):,.0f}")
    when, cycles = posts(computed)
    print(f"  gain computer: {len(when)} sets, the first at {when[0]:g} s ({cycles[0]:,.0f} T-states from reset); "
          f"solutions min / mean / max {_range(cycles[1:] / CLOCK_HZ, '.3f', 's')}, interval between sets "
          f"{_range(np.diff(when), '.1f', 's')}")
    read = latched(when, cycles, computed_sc.sample_period)
    for change in computed_sc.changes:
        after = np.nonzero(read >= change.time - 1e-9)[0]
        what = ", ".join(sorted(change.values))
        if after.size:
            k = after[0]
            print(f"  {what} at {change.time:g} s: the first set solved after it read its inputs at "
                  f"{read[k]:g} s ({cycles[k]:,.0f} T-states = {cycles[k] / CLOCK_HZ:.3f} s) and was flown from "
                  f"{when[k]:g} s, {when[k] - change.time:g} s after the change")
            later = when[after[:FIRST_SETS]] - change.time
            print(f"    the first {len(later)} sets after it were flown from (s after the change): "
                  f"{', '.join(f'{x:g}' for x in later)}")
        else:
            print(f"  {what} at {change.time:g} s: no set solved after it")
    rows = row_changes(table)
    print(f"  table run's speed rows (s, IU): {', '.join(f'{t:g} {iu}' for t, iu in rows[:12])}"
          f"{' ...' if len(rows) > 12 else ''} ({len(rows)} row changes)")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    native = ROOT / "fmus" / "native"
    pair_dir = native if (native / "Controller8080.fmu").exists() else ROOT / "fmus"
    p.add_argument("--plant", type=Path, default=pair_dir / "SubmarinePlant.fmu")
    p.add_argument("--controller", type=Path, default=pair_dir / "Controller8080.fmu")
    p.add_argument("pairs", nargs="*", default=list(PAIRS), help="table scenarios (their twins end in -computed)")
    args = p.parse_args(argv)
    try:
        pairs = [(load_scenario(name), load_scenario(name + COMPUTED_SUFFIX)) for name in args.pairs]
    except ScenarioError as exc:
        print(f"gain_computer_closed_loop: error: {exc}", file=sys.stderr)
        return 2
    print(f"plant {args.plant}, controller {args.controller}")
    for table_sc, computed_sc in pairs:
        compare_pair(table_sc, computed_sc, args.plant, args.controller)
    return 0


if __name__ == "__main__":
    sys.exit(main())
