"""Native vs pythonfmu Controller8080: what one doStep costs under fmpy, side by side in one run.

    python benchmarks/bench_native_controller.py [--fmus fmus] [--steps 2000]

Both FMUs get the same manoeuvring inputs (every A/D word changes every step); per doStep it times the call
alone and the call with the set of the inputs and the get of the outputs a master reads, for exact_timing
false and true, and prints the native/pythonfmu ratio. It also checks the orders agree step by step (a fast
wrong FMU is no result). Target: <= 50 us per native doStep. Not a test: numbers vary with load.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

H = 0.5  # s
INPUTS = ("depth", "pitch", "speed", "ordered_depth")
READ = ("stern_plane_order", "bow_plane_order", "compute_time")


def _open(path: Path, exact: bool):
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=path.parent.name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setBoolean([vr["exact_timing"]], [exact])
    fmu.exitInitializationMode()
    return fmu, [vr[n] for n in INPUTS], [vr[n] for n in READ]


def _inputs(k: int) -> list[float]:
    return [30.48 + 3.0 * math.sin(0.01 * k), 0.05 * math.sin(0.07 * k), 7.7 + 0.5 * math.cos(0.003 * k),
            30.48 + (18.288 if (k // 200) % 2 else 0.0)]


def measure(path: Path, exact: bool, steps: int) -> tuple[float, float, float, list]:
    """(us per raw fmi2DoStep call, us per fmpy doStep, us per doStep with the set and the get, the orders of
    every step). The raw call goes straight to the binary through ctypes, without fmpy's Python wrapper."""
    fmu, ins, outs = _open(path, exact)
    raw = fmu._functions["fmi2DoStep"]  # fmpy's ctypes function (the wrapper adds its status check)
    t0 = time.perf_counter()
    for k in range(steps):
        raw(fmu.component, k * H, H, 1)
    raw_time = (time.perf_counter() - t0) / steps * 1e6
    fmu.terminate()
    fmu.freeInstance()
    fmu, ins, outs = _open(path, exact)
    step_time = total = 0.0
    orders = []
    for k in range(steps):
        values = _inputs(k)
        t0 = time.perf_counter()
        fmu.setReal(ins, values)
        t1 = time.perf_counter()
        fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        t2 = time.perf_counter()
        got = fmu.getReal(outs)
        t3 = time.perf_counter()
        step_time += t2 - t1
        total += t3 - t0
        orders.append(got[:2])
    fmu.terminate()
    fmu.freeInstance()
    return raw_time, step_time / steps * 1e6, total / steps * 1e6, orders


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus", help="build.py's output folder")
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    python_fmu, native_fmu = args.fmus / "Controller8080.fmu", args.fmus / "native" / "Controller8080.fmu"
    for p in (python_fmu, native_fmu):
        if not p.is_file():
            print(f"{p} is missing: run python build.py", file=sys.stderr)
            return 2
    print(f"{args.steps} doSteps of h = {H} s; us per step: raw fmi2DoStep (ctypes) / fmpy doStep / fmpy "
          f"doStep with set+get")
    print(f"{'exact_timing':>12} {'pythonfmu':>26} {'native':>26} {'ratio':>7}")
    for exact in (False, True):
        py_raw, py_step, py_total, py_orders = measure(python_fmu, exact, args.steps)
        nat_raw, nat_step, nat_total, nat_orders = measure(native_fmu, exact, args.steps)
        same = "" if py_orders == nat_orders else "  ORDERS DIFFER"
        print(f"{str(exact):>12} {py_raw:7.1f} /{py_step:7.1f} /{py_total:7.1f}   {nat_raw:7.1f} /{nat_step:7.1f} /"
              f"{nat_total:7.1f} {py_raw / nat_raw:6.1f}x{same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
