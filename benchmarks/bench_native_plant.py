"""The native plant core against the Python plant: one communication step of 0.5 s, side by side.

    python benchmarks/bench_native_plant.py [--vehicle hypothetical-sub] [--seconds 600] [--step 0.5]
                                            [--integration-step 0.1] [--repeat 3]

Builds the core into a temporary folder (plant_fmu/build/native_plant.py build), then steps both plants
through the same manoeuvre (stern planes +-3 deg switched every 40 s, as benchmarks/bench_plant.py) at
the same integration step: the Python plant by plant_fmu.integrator.advance in-process, the native one
through ctypes (its call overhead included, a few microseconds a step). Prints the time per doStep of each,
the ratio, and the largest difference between the two trajectories. The best of --repeat runs counts.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from plant_fmu.dynamics import PlantModel  # noqa: E402
from plant_fmu.integrator import ActuatorSettings, PlantState, advance  # noqa: E402
from plant_fmu.build import native_plant  # noqa: E402
from plant_fmu.build.native_library import NativeLibrary  # noqa: E402
from fmu_common.thesis import TRIM_DEPTH as DEFAULT_DEPTH  # noqa: E402
from plant_fmu.vehicle import load_vehicle  # noqa: E402


def order_at(t: float) -> float:
    """Stern planes +-3 deg, switched every 40 s (rad)."""
    return math.radians(3.0) * (1 if int(t // 40) % 2 == 0 else -1)


def python_plant(vehicle, speed: float, n: int, step: float, h: float) -> tuple[float, list[float]]:
    model = PlantModel.from_vehicle(vehicle)
    act = ActuatorSettings((vehicle.stern_plane_rate, vehicle.bow_plane_rate, vehicle.rudder_rate),
                           vehicle.dead_zone, vehicle.plane_limit)
    state = PlantState()
    state.body[0], state.body[8] = speed, DEFAULT_DEPTH
    start = time.perf_counter()
    for k in range(n):
        t = k * step
        state = advance(state, step, (order_at(t), 0.0, 0.0), speed, model, act, h, t)
    return time.perf_counter() - start, state.body + state.surfaces


def native(lib: NativeLibrary, name: str, speed: float, n: int, step: float, h: float) -> tuple[float, list[float]]:
    plant = lib.create(name, initial_speed=speed, initial_depth=DEFAULT_DEPTH, integration_step=h)
    start = time.perf_counter()
    for k in range(n):
        t = k * step
        plant.step(t, step, (order_at(t), 0.0, 0.0, speed))
    elapsed = time.perf_counter() - start
    return elapsed, plant.get_state()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default="hypothetical-sub")
    parser.add_argument("--seconds", type=float, default=600.0, help="simulated time per run (s)")
    parser.add_argument("--step", type=float, default=0.5, help="communication step (s)")
    parser.add_argument("--integration-step", type=float, default=0.1, help="RK4 step (s), both plants")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)

    vehicle = load_vehicle(args.vehicle)
    speed = 7.72 * math.sqrt(vehicle.length / 91.44)  # 15 kn for the 300 ft boat, its Froude image otherwise
    n = int(round(args.seconds / args.step))
    with tempfile.TemporaryDirectory() as tmp:
        lib = NativeLibrary(native_plant.build(tmp))
        runs_py = [python_plant(vehicle, speed, n, args.step, args.integration_step) for _ in range(args.repeat)]
        runs_c = [native(lib, args.vehicle, speed, n, args.step, args.integration_step) for _ in range(args.repeat)]
    t_py, end_py = min(runs_py)
    t_c, end_c = min(runs_c)
    worst = max(abs(a - b) / max(abs(a), 1e-300) for a, b in zip(end_py, end_c))
    print(f"vehicle {args.vehicle}, {n} steps of {args.step:g} s, integration step {args.integration_step:g} s, "
          f"best of {args.repeat}")
    print(f"  Python plant (integrator.advance):  {1e6 * t_py / n:9.1f} us per step, "
          f"{args.seconds / t_py:9.0f} x real time")
    print(f"  native plant (ctypes, plant_step):  {1e6 * t_c / n:9.1f} us per step, "
          f"{args.seconds / t_c:9.0f} x real time")
    print(f"  ratio Python / native: {t_py / t_c:.1f}")
    print(f"  final states: largest relative difference {worst:.3g}"
          f"{' (bit-identical)' if end_py == end_c else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
