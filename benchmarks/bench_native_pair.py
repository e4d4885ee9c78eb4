"""The thesis 60 ft depth change through our master: native pair vs pythonfmu pair, side by side in one run.

    python benchmarks/bench_native_pair.py [--fmus fmus] [--repeat 5] [--ordering gauss-seidel|jacobi] [--fmi3]

Per pairing (pythonfmu pair, the two mixed pairs, native pair) the best of --repeat runs of
orchestrator.master.run on thesis-depth-60ft (800 steps of 0.5 s): the whole run (load, initialise, step),
the stepping loop, the time inside each FMU's doStep and inside the get/set calls, and what is left of the loop
for the master itself (its Python bookkeeping). The ratio is pythonfmu pair / pairing, on the whole run and
on the loop. Each pairing's recorded signals are compared with the pythonfmu pair's (a fast wrong run is no
result). --fmi3 adds the FMI 3.0 pair (fmus/fmi3/) and its ratio to the native FMI 2.0 pair. Not a test: numbers
vary with load.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from orchestrator.master import run  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

SCENARIO = "thesis-depth-60ft"


def best_of(repeat: int, scenario, plant: Path, controller: Path, ordering: str):
    """The run with the shortest wall time of `repeat` runs."""
    return min((run(scenario, plant, controller, ordering=ordering) for _ in range(repeat)),
               key=lambda r: r.wall_time)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus", help="build.py's output folder")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--ordering", default="gauss-seidel", choices=("gauss-seidel", "jacobi"))
    parser.add_argument("--fmi3", action="store_true", help="also the FMI 3.0 pair (fmus/fmi3/)")
    args = parser.parse_args()
    py_plant, py_ctrl = args.fmus / "SubmarinePlant.fmu", args.fmus / "Controller8080.fmu"
    nat_plant, nat_ctrl = args.fmus / "native" / "SubmarinePlant.fmu", args.fmus / "native" / "Controller8080.fmu"
    fmi3_plant, fmi3_ctrl = args.fmus / "fmi3" / "SubmarinePlant.fmu", args.fmus / "fmi3" / "Controller8080.fmu"
    for p in (py_plant, py_ctrl, nat_plant, nat_ctrl, *((fmi3_plant, fmi3_ctrl) if args.fmi3 else ())):
        if not p.is_file():
            print(f"{p} is missing: run python build.py", file=sys.stderr)
            return 2
    scenario = load_scenario(SCENARIO)
    pairings = [("pythonfmu pair", py_plant, py_ctrl), ("native plant + pythonfmu ctrl", nat_plant, py_ctrl),
                ("pythonfmu plant + native ctrl", py_plant, nat_ctrl), ("native pair", nat_plant, nat_ctrl)]
    if args.fmi3:
        pairings.append(("FMI 3.0 native pair", fmi3_plant, fmi3_ctrl))
    results = [(label, best_of(args.repeat, scenario, p, c, args.ordering)) for label, p, c in pairings]
    reference = results[0][1]
    steps = len(reference.time) - 1
    print(f"{SCENARIO}, {steps} steps, {args.ordering}, best of {args.repeat}; ms per run")
    print(f"{'pairing':<31} {'run':>7} {'loop':>7} {'plant':>7} {'ctrl':>7} {'get/set':>8} {'master':>7} "
          f"{'ratio run':>10} {'ratio loop':>11}")
    for label, r in results:
        inside = sum(r.fmu_time.values())
        io = sum(r.io_time.values())
        master = r.loop_time - inside - io
        same = all(np.array_equal(reference[n], r[n]) for n in reference.signals)
        print(f"{label:<31} {r.wall_time * 1e3:7.1f} {r.loop_time * 1e3:7.1f} {r.fmu_time['plant'] * 1e3:7.1f} "
              f"{r.fmu_time['controller'] * 1e3:7.1f} {io * 1e3:8.1f} {master * 1e3:7.1f} "
              f"{reference.wall_time / r.wall_time:9.1f}x {reference.loop_time / r.loop_time:10.1f}x"
              f"{'' if same else '  SIGNALS DIFFER'}")
    nat = results[3][1]
    per_step = (nat.loop_time - sum(nat.fmu_time.values()) - sum(nat.io_time.values())) / steps * 1e6
    print(f"master's own overhead with the native pair: {per_step:.1f} us per step "
          f"({(nat.loop_time - sum(nat.fmu_time.values())) / nat.loop_time:.0%} of the loop incl. get/set)")
    if args.fmi3:
        fmi3 = results[4][1]
        print(f"FMI 3.0 pair / FMI 2.0 native pair: {fmi3.wall_time / nat.wall_time:.2f} (run), "
              f"{fmi3.loop_time / nat.loop_time:.2f} (loop)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
