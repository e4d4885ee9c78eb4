"""What the plant FMU costs under fmpy: real-time factor, memory per instance, interface share.

    python benchmarks/bench_plant.py [--fmu fmus/SubmarinePlant.fmu] [--seconds 600] [--step 0.5]

All figures come from one run of this script:
- simulated seconds per wall second at the default internal step (0.05 s) with fmpy stepping the FMU at
  the communication step (default 0.5 s, the controller sample period) and reading the outputs a master
  reads each step;
- the same manoeuvre computed in-process by plant_fmu.integrator.advance alone; the difference is the FMI
  interface (fmpy + pythonfmu + variable get/set);
- peak memory per instance: resident-set growth over 10 extra instances (they share the interpreter).
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.fmu_instance import FmuInstance  # noqa: E402
from plant_fmu.dynamics import PlantModel  # noqa: E402
from plant_fmu.integrator import ActuatorSettings, PlantState, advance  # noqa: E402
from fmu_common.thesis import TRIM_DEPTH, TRIM_SPEED  # noqa: E402
from plant_fmu.variables import DEFAULT_STEP  # noqa: E402
from plant_fmu.vehicle import load_vehicle  # noqa: E402

OUTPUTS = ("depth", "pitch", "speed", "heave_velocity", "pitch_rate", "stern_plane", "bow_plane")


def order_at(t: float) -> float:
    """A manoeuvre that keeps the equations busy: stern planes +-3 deg, switched every 40 s (rad)."""
    return math.radians(3.0) * (1 if int(t // 40) % 2 == 0 else -1)


def through_fmu(fmu: Path, seconds: float, step: float) -> float:
    with FmuInstance(fmu) as plant:
        plant.initialize()
        set_order, read_outputs = plant.writer(["stern_plane_order"]), plant.reader(OUTPUTS)
        n = int(round(seconds / step))
        start = time.perf_counter()
        for k in range(n):
            t = k * step
            set_order([order_at(t)])
            plant.do_step(t, step)
            read_outputs()
        return time.perf_counter() - start


def in_process(seconds: float, step: float) -> float:
    vehicle = load_vehicle()
    model = PlantModel.from_vehicle(vehicle)
    act = ActuatorSettings((vehicle.stern_plane_rate, vehicle.bow_plane_rate, vehicle.rudder_rate),
                           vehicle.dead_zone, vehicle.plane_limit)
    state = PlantState()
    state.body[0], state.body[8] = TRIM_SPEED, TRIM_DEPTH
    n = int(round(seconds / step))
    start = time.perf_counter()
    for k in range(n):
        t = k * step
        state = advance(state, step, (order_at(t), 0.0, 0.0), TRIM_SPEED, model, act, DEFAULT_STEP, t)
    return time.perf_counter() - start


def rss_kib() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def memory_per_instance(fmu: Path, count: int = 10) -> float:
    first = FmuInstance(fmu)  # the first one also loads the interpreter-wide modules
    first.initialize()
    first.do_step(0.0, 0.5)
    before = rss_kib()
    extra = []
    for i in range(count):
        inst = FmuInstance(fmu, instance_name=f"plant{i}")
        inst.initialize()
        inst.do_step(0.0, 0.5)
        extra.append(inst)
    after = rss_kib()
    for inst in extra + [first]:
        inst.close()
    return (after - before) / count


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--seconds", type=float, default=600.0, help="simulated time per run (s)")
    parser.add_argument("--step", type=float, default=0.5, help="communication step (s)")
    args = parser.parse_args()
    if not args.fmu.is_file():
        print(f"bench_plant: {args.fmu} missing: run python build.py first", file=sys.stderr)
        return 2
    wall_fmu = through_fmu(args.fmu, args.seconds, args.step)
    wall_eq = in_process(args.seconds, args.step)
    per_instance = memory_per_instance(args.fmu)
    print(f"plant FMU under fmpy, internal step {DEFAULT_STEP} s, communication step {args.step} s, "
          f"{args.seconds:.0f} s simulated")
    print(f"  real-time factor through the FMU : {args.seconds / wall_fmu:8.0f} x  "
          f"({wall_fmu * 1e3 / (args.seconds / args.step):.3f} ms per doStep)")
    print(f"  real-time factor, equations alone: {args.seconds / wall_eq:8.0f} x")
    share = max(0.0, wall_fmu - wall_eq) / wall_fmu
    print(f"  share of the FMU time in the FMI interface: {100 * share:.1f} %  "
          f"(equations and integrator: {100 * (1 - share):.1f} %)")
    print(f"  resident memory per extra instance: {per_instance:.0f} KiB")
    print(f"  target >= 300 x (aim 1000 x): ratio to target {args.seconds / wall_fmu / 300:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
