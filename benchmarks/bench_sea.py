"""The cost of the sea: the closed loop through our master, calm vs sea state 4, Python plant and native
plant, side by side in one run.

    python benchmarks/bench_sea.py [--fmus fmus] [--repeat 3] [--sea-state 4] [--direction-deg 0]

The loop is thesis-depth-60ft (400 s simulated, 800 steps of 0.5 s) with the native controller
(fmus/native/Controller8080.fmu), so that the plant's cost is what differs; per plant (pythonfmu, native)
and sea (calm, `[plant] sea_state`) the best of --repeat runs of orchestrator.master.run. Printed: the
real-time factor (simulated s per wall s) of the whole run and of the stepping loop, the time inside the
plant's doStep, and the ratio calm / sea (how many times slower the sea makes the loop). The issue's
target: >= 500x real time with a sea. Each sea run's recorded signals are compared between the two plant
builds (a fast wrong run is no result). Not a test: numbers vary with load.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from orchestrator.master import run  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

SCENARIO = "thesis-depth-60ft"
TARGET = 500.0   # x real time with a sea: the speed a seaway study asked of the plant


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus", help="build.py's output folder")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sea-state", type=int, default=4)
    parser.add_argument("--direction-deg", type=float, default=0.0, help="wave_direction (0: head sea)")
    args = parser.parse_args()
    plants = {"pythonfmu": args.fmus / "SubmarinePlant.fmu", "native": args.fmus / "native" / "SubmarinePlant.fmu"}
    controller = args.fmus / "native" / "Controller8080.fmu"
    for p in (*plants.values(), controller):
        if not p.is_file():
            print(f"{p} is missing: run python build.py", file=sys.stderr)
            return 2
    calm = load_scenario(SCENARIO)
    sea = dataclasses.replace(calm, plant_parameters={**calm.plant_parameters, "sea_state": args.sea_state,
                                                      "wave_direction": math.radians(args.direction_deg)})
    # interleaved, so that a change of load hits every configuration alike; the best of the repeats kept
    results: dict[tuple[str, str], object] = {}
    for _ in range(args.repeat):
        for label, plant in plants.items():
            for name, scenario in (("calm", calm), ("sea", sea)):
                r = run(scenario, plant, controller)
                key = (label, name)
                if key not in results or r.wall_time < results[key].wall_time:
                    results[key] = r
    a, b = results[("pythonfmu", "sea")], results[("native", "sea")]
    same = all(np.array_equal(a[k], b[k]) for k in a.signals)
    simulated = float(calm.duration)
    print(f"{SCENARIO}, {len(a.time) - 1} steps of 0.5 s ({simulated:g} s), native controller, "
          f"sea state {args.sea_state}, wave_direction {args.direction_deg:g} deg; best of {args.repeat}")
    print(f"{'plant':<10} {'sea':<5} {'x real time (run)':>18} {'x real time (loop)':>19} {'plant doStep ms':>16}")
    for (label, name), r in results.items():
        print(f"{label:<10} {name:<5} {simulated / r.wall_time:>18.0f} {simulated / r.loop_time:>19.0f} "
              f"{1e3 * r.fmu_time['plant']:>16.1f}")
    for label in plants:
        c, s = results[(label, "calm")], results[(label, "sea")]
        print(f"{label}: the sea makes the run {s.wall_time / c.wall_time:.1f} times slower "
              f"(loop {s.loop_time / c.loop_time:.1f}x)")
    native_sea = simulated / b.wall_time
    print(f"native plant in a sea: {native_sea:.0f}x real time, target {TARGET:g}x: "
          f"{'met' if native_sea >= TARGET else 'NOT met'}")
    print(f"sea runs of both plant builds bit-identical: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
