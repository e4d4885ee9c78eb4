"""The closed loop's cost: real-time factor, the master's own overhead, and libcosim beside us.

    python benchmarks/bench_closed_loop.py [--scenario thesis-depth-60ft] [--plant F] [--controller F]
                                           [--map FILE] [--repeat 3]

All figures from one run of this script (best of --repeat for each wall time):
- real-time factor of the scenario with our master (Gauss-Seidel, the default) and in Jacobi mode;
- the master's own overhead = stepping-loop wall time minus the time inside the FMUs' FMI calls (doStep and
  the fmi2Get/fmi2Set that move the connected values and record every output), as a share of the time inside
  the FMUs; the get/set time is also shown on its own;
- the same scenario under libcosim (Jacobi, from our OSP system structure, values read only at the end).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.connections import default_map, load_map  # noqa: E402
from orchestrator.libcosim_runner import run_libcosim  # noqa: E402
from orchestrator.master import Ordering, run  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="thesis-depth-60ft")
    parser.add_argument("--plant", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    parser.add_argument("--map", type=Path)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    for path in (args.plant, args.controller):
        if not path.is_file():
            print(f"bench_closed_loop: {path} missing: run python build.py first", file=sys.stderr)
            return 2
    scenario = load_scenario(args.scenario)
    cmap = load_map(args.map) if args.map else default_map()
    best = {}
    for ordering in (Ordering.GAUSS_SEIDEL, Ordering.JACOBI):
        runs = [run(scenario, args.plant, args.controller, cmap, ordering) for _ in range(args.repeat)]
        best[ordering] = min(runs, key=lambda r: r.wall_time)
    cosim = min(run_libcosim(scenario, args.plant, args.controller, {"plant": ["depth"]}, cmap,
                             read_every_step=False)[2] for _ in range(args.repeat))
    gs = best[Ordering.GAUSS_SEIDEL]
    stepping = sum(gs.fmu_time.values())
    io = gs.io_time
    inside = stepping + io
    overhead = gs.loop_time - inside
    print(f"{scenario.name}: {scenario.duration:.0f} s simulated, sample period {scenario.sample_period} s, "
          f"{int(round(scenario.duration / scenario.sample_period))} steps; controller {args.controller.name}")
    for ordering, r in best.items():
        print(f"  ours, {ordering.value:12s}: {r.wall_time:6.3f} s wall  ->  {scenario.duration / r.wall_time:7.0f}x "
              f"real time (loop {r.loop_time:.3f} s)")
    print(f"  libcosim (jacobi)    : {cosim:6.3f} s wall  ->  {scenario.duration / cosim:7.0f}x real time")
    print(f"  ours / libcosim wall time (jacobi): {best[Ordering.JACOBI].wall_time / cosim:.2f}")
    print(f"  inside doStep: plant {gs.fmu_time['plant']:.3f} s, controller {gs.fmu_time['controller']:.3f} s")
    print(f"  inside get/set (both FMUs): {io:.3f} s "
          f"({100 * io / stepping:.1f} % of the doStep time)")
    print(f"  master's own overhead: {overhead:.3f} s = {100 * overhead / inside:.1f} % of the time inside the FMUs "
          f"(target <= 10 %)")
    print(f"  real-time factor target >= 200x (aim 1000x): ratio to target {scenario.duration / gs.wall_time / 200:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
