"""The thesis 60 ft depth change through our master: native pair vs pythonfmu pair, C loop vs Python loop, side by
side in one run.

    python benchmarks/bench_native_pair.py [--fmus fmus] [--repeat 5] [--ordering gauss-seidel|jacobi] [--fmi3]

Per pairing (pythonfmu pair, the two mixed pairs, native pair; --fmi3 adds the FMI 3.0 pair of fmus/fmi3/) and
per loop (the master's coupling loop in C, orchestrator/coupling.py, and the Python loop, Stepper.step)
--repeat runs of orchestrator.master.run on thesis-depth-60ft (800 steps of 0.5 s), interleaved (one run of
each pairing and loop, then the next round, each round starting at the next one), so that a change of the
machine's load hits every one alike; each figure is the median over the rounds. Per run: the whole run (load,
initialise, step), the stepping loop, the time inside each FMU's doStep and inside the get/set calls, what is
left of the loop for the master itself, and the setup (run less loop). The ratio is the pythonfmu pair's in
the Python loop / this one's, on the whole run and on the loop. Each run's recorded signals are compared with
the pythonfmu pair's in the Python loop (a fast wrong run is no result). The sums include whatever the
machine's load preempted; the median of the steps of one run in the Python loop (Stepper.step less its
doSteps, and the recording) does not.

Per pairing the C loop's and the Python loop's get/set + the master's own work a step, and their ratio. Then, on
the native pair: a run on a reset pair (what a sweep worker does: fmi2Reset, the run's parameters set again,
in the C loop where it loads), its setup against a fresh pair's, and bit-identity with it. With --fmi3: the FMI 3.0 pair / the
FMI 2.0 native pair (the median of the rounds' ratios), and what setting a user gain table (the 'full' table
on the controller's 'thesis' ROM, gain_table) adds to the controller's initialisation. Not a test: numbers
vary with load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from orchestrator import coupling  # noqa: E402
from orchestrator.fmu_instance import FmuInstance  # noqa: E402
from orchestrator.master import Stepper, run, run_instances  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

SCENARIO = "thesis-depth-60ft"


def figures(r) -> dict[str, float]:
    """One run's times, s."""
    inside = sum(r.fmu_time.values())
    return {"run": r.wall_time, "loop": r.loop_time, "plant": r.fmu_time["plant"],
            "ctrl": r.fmu_time["controller"], "io": r.io_time, "master": r.loop_time - inside - r.io_time,
            "setup": r.wall_time - r.loop_time, "overhead": r.loop_time - inside}


def median(runs: list[dict], key: str) -> float:
    return statistics.median(f[key] for f in runs)


def same_signals(a, b) -> bool:
    return a.signals.keys() == b.signals.keys() and all(np.array_equal(a[n], b[n]) for n in a.signals)


def reused_runs(scenario, plant: Path, controller: Path, ordering: str, repeat: int):
    """`repeat` runs on one reset pair (the first on the fresh pair is not counted): their figures, the last
    result."""
    out = []
    with FmuInstance(plant, "plant") as p, FmuInstance(controller, "controller") as c:
        result = run_instances(scenario, p, c, ordering=ordering)
        for _ in range(repeat):
            start = time.perf_counter()
            p.reset()
            c.reset()
            result = run_instances(scenario, p, c, ordering=ordering, start_wall=start)
            out.append(figures(result))
    return out, result


def per_step_overhead(scenario, plant: Path, controller: Path, ordering: str) -> tuple[float, float]:
    """Median over the steps of one run of (one Stepper.step, less the time inside its two doSteps), and of
    recording the step's outputs as run_instances does (one copy of the outputs' block), s:
    a median is not moved by the few steps the machine's load preempts, which the sums above include."""
    clock = time.perf_counter
    with FmuInstance(plant, "plant") as p, FmuInstance(controller, "controller") as c:
        stepper = Stepper(scenario, p, c, ordering=ordering)
        sides = list(stepper.sides.values())
        n_steps = int(round(scenario.duration / scenario.sample_period))
        view = stepper.outputs.view()
        records = np.empty((n_steps + 1, len(view)), np.uint8)
        steps, recording = [], []
        for n in range(n_steps):
            stepper.deliver(stepper.schedule.get(n))
            busy = sum(side.busy for side in sides)
            start = clock()
            stepper.step()
            middle = clock()
            records[n + 1] = view
            end = clock()
            steps.append(middle - start - (sum(side.busy for side in sides) - busy))
            recording.append(end - middle)
    return statistics.median(steps), statistics.median(recording)


def gain_table_cost(controller: Path, repeat: int) -> tuple[float, float]:
    """Median s of the FMI 3.0 controller's initialize() without and with the 'full' gain table set."""
    from controller_fmu import channels as ch
    from controller_fmu.build.roms import table_for
    table = table_for(ch.GainVariant.FULL).measured_gains().reshape(-1)
    plain, with_table = [], []
    with FmuInstance(controller, "controller") as c:
        for _ in range(repeat):
            for parameters, into in ((None, plain), ({"gain_table": table}, with_table)):
                c.reset()
                start = time.perf_counter()
                c.initialize(0.0, 400.0, parameters)
                into.append(time.perf_counter() - start)
    return statistics.median(plain), statistics.median(with_table)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus", help="build.py's output folder")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--ordering", default="gauss-seidel", choices=("gauss-seidel", "jacobi"))
    parser.add_argument("--fmi3", action="store_true", help="also the FMI 3.0 pair (fmus/fmi3/)")
    args = parser.parse_args()
    if args.repeat < 1:
        print(f"--repeat {args.repeat}: give at least 1", file=sys.stderr)
        return 2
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
    loops = ("c", "python")
    if coupling.unavailable():
        print(f"{coupling.unavailable()}: the Python loop alone", file=sys.stderr)
        loops = ("python",)
    cases = [(f"{label}, {loop} loop", plant, controller, loop) for label, plant, controller in pairings
             for loop in loops]
    runs: dict[str, list[dict]] = {label: [] for label, *_ in cases}
    last = {}
    for r in range(args.repeat):
        k = r % len(cases)   # each round starts at another case: none always follows the same one
        for label, plant, controller, loop in cases[k:] + cases[:k]:
            last[label] = run(scenario, plant, controller, ordering=args.ordering, loop=loop)
            runs[label].append(figures(last[label]))
    baseline = "pythonfmu pair, python loop"
    reference = last[baseline]
    steps = len(reference.time) - 1
    load = os.getloadavg()[0]
    print(f"{SCENARIO}, {steps} steps, {args.ordering}, median of {args.repeat} interleaved rounds; ms per run; "
          f"load average {load:.1f} on {os.cpu_count()} CPUs")
    print(f"{'pairing, loop':<42} {'run':>7} {'loop':>7} {'plant':>7} {'ctrl':>7} {'get/set':>8} {'master':>7} "
          f"{'setup':>7} {'ratio run':>10} {'ratio loop':>11}")
    ref_run, ref_loop = median(runs[baseline], "run"), median(runs[baseline], "loop")
    for label, *_ in cases:
        f = {k: median(runs[label], k) for k in runs[label][0]}
        print(f"{label:<42} {f['run'] * 1e3:7.1f} {f['loop'] * 1e3:7.1f} {f['plant'] * 1e3:7.1f} "
              f"{f['ctrl'] * 1e3:7.1f} {f['io'] * 1e3:8.1f} {f['master'] * 1e3:7.1f} {f['setup'] * 1e3:7.1f} "
              f"{ref_run / f['run']:9.1f}x {ref_loop / f['loop']:10.1f}x"
              f"{'' if same_signals(reference, last[label]) else '  SIGNALS DIFFER'}"
              f"{'' if last[label].loop == label.split(', ')[1].split()[0] else '  RAN IN ANOTHER LOOP'}")
    for pairing in ("pythonfmu pair", "native pair") + (("FMI 3.0 native pair",) if args.fmi3 else ()):
        for loop in loops:
            label = f"{pairing}, {loop} loop"
            print(f"get/set + the master's own work, {label}: {median(runs[label], 'overhead') / steps * 1e6:.1f} "
                  f"us per step (get/set {median(runs[label], 'io') / steps * 1e6:.1f}, master "
                  f"{median(runs[label], 'master') / steps * 1e6:.1f}); "
                  f"{median(runs[label], 'overhead') / median(runs[label], 'loop'):.0%} of the loop")
        if len(loops) == 2:
            ratio = statistics.median(p["overhead"] / c["overhead"] for c, p in
                                      zip(runs[f"{pairing}, c loop"], runs[f"{pairing}, python loop"]))
            print(f"  {pairing}: the Python loop's get/set + own work / the C loop's: {ratio:.1f} (median of the "
                  f"rounds' ratios)")

    for label, plant, controller in (pairings[0], pairings[3]):   # the pythonfmu and the native pair
        stepping, recording = per_step_overhead(scenario, plant, controller, args.ordering)
        print(f"  {label}, Python loop, median of the steps: {stepping * 1e6:.1f} us get/set and stepping work "
              f"+ {recording * 1e6:.1f} us recording = {(stepping + recording) * 1e6:.1f} us per step")

    native = f"native pair, {loops[0]} loop"
    reused, result = reused_runs(scenario, nat_plant, nat_ctrl, args.ordering, args.repeat)
    print(f"native pair reset and reused (a sweep worker's run, {result.loop} loop): setup "
          f"{median(reused, 'setup') * 1e3:.1f} ms (fresh pair: {median(runs[native], 'setup') * 1e3:.1f} ms), run "
          f"{median(reused, 'run') * 1e3:.1f} ms; "
          f"{'bit-identical to a fresh pair' if same_signals(result, last[native]) else 'SIGNALS DIFFER'}")
    if args.fmi3:
        for loop in loops:
            a_runs, b_runs = runs[f"FMI 3.0 native pair, {loop} loop"], runs[f"native pair, {loop} loop"]
            ratio = {k: statistics.median(a[k] / b[k] for a, b in zip(a_runs, b_runs)) for k in ("run", "loop", "setup")}
            print(f"FMI 3.0 pair / FMI 2.0 native pair, {loop} loop: {ratio['run']:.2f} (run), {ratio['loop']:.2f} "
                  f"(loop), {ratio['setup']:.2f} (setup)")
        plain, with_table = gain_table_cost(fmi3_ctrl, args.repeat)
        print(f"FMI 3.0 controller initialisation: {plain * 1e3:.2f} ms, with a user gain table (3,600 values) "
              f"{with_table * 1e3:.2f} ms: the table adds {(with_table - plain) * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
