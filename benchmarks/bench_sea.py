"""The cost of the sea: the closed loop through our master, calm vs sea state 4, Python plant and native
plant, side by side in one run.

    python benchmarks/bench_sea.py [--fmus fmus] [--repeat 3] [--sea-state 4] [--direction-deg 0]
                                   [--baseline OTHER_SOURCE_TREE] [--native-only] [--sea-cutoff C]
                                   [--integration-step H]
    python benchmarks/bench_sea.py --errors [--sea-cutoff C] [--integration-step H]

The loop is thesis-depth-60ft (400 s simulated, 800 steps of 0.5 s) with the native controller
(fmus/native/Controller8080.fmu), so that the plant's cost is what differs. The four configurations (plant
pythonfmu / native, calm / `[plant] sea_state`) run interleaved, --repeat times, so that a change of load
hits each alike; per configuration the medians of: the real-time factor (simulated s per wall s) of the
whole run and of the stepping loop, the wall time inside the plant's doStep, and the process's CPU time of
the run (time.process_time: what the run itself cost, whatever else the machine does). Then per plant the
ratio sea / calm of the run's wall and CPU time and of the loop: the issue's target is at most 2 for the
native plant. Each sea run's recorded signals are compared between the two plant builds (a fast wrong run
is no result). With --baseline, another source tree's pythonfmu plant (e.g. the previous commit's: `git
archive` it to a folder, `python build.py` there) runs interleaved beside as a fifth and sixth configuration,
in a process of its own on that tree's code (pythonfmu units in one process share the interpreter's modules:
two builds' plants there run the same code) with that tree's own native controller (an older master may
refuse this build's), and the line "pythonfmu sea run, baseline / this build" says
how much faster this build's Python sea is (its sea run is compared with this build's too). --native-only
leaves the pythonfmu plant out (quick; note that the native calm run then costs less CPU than after pythonfmu
runs in the same process, so its ratios are higher). --sea-cutoff C adds the sea with the plant parameter
sea_cutoff = C (the approximation, docs/plant.md) as a third configuration per plant, compares it between
the builds and prints its largest difference from the exact sea run (depth ft, pitch deg, and relative to
each recorded column's largest value). --integration-step H does the same for the other approximation a user
can choose, a longer RK4 step (the plant parameter integration_step = H s instead of its default): fewer
evaluations of the sea, and of everything else; its ratios are to the calm run at the default settings and
to the calm run at that step ("calm-step"). With --baseline, each approximation's Python sea run is also
compared with the baseline's exact one.
--errors prints, instead, for every bundled scenario with a sea (the native pair), each approximation's
largest difference from the exact run and the change of the run's RMS depth and pitch errors (the figures
the sweeps rank weights by), beside the same for the exact model integrated more finely (integration_step
halved): the closed loop's own sensitivity, the yardstick (in a sea its quantised A/D inputs turn any
difference into another trajectory, feet apart at periscope depth). Not a test: numbers vary with load.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from orchestrator.master import run  # noqa: E402
from fmu_common.units import FT  # noqa: E402
from orchestrator.report.summary import summarize  # noqa: E402
from orchestrator.scenario import bundled_scenarios, load_scenario  # noqa: E402
from plant_fmu.variables import DEFAULT_STEP, MAX_SEA_CUTOFF  # noqa: E402

SCENARIO = "thesis-depth-60ft"
TARGET_RATIO = 2.0   # the native sea run at most twice the calm run (issue 25)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus", help="build.py's output folder")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sea-state", type=int, default=4)
    parser.add_argument("--direction-deg", type=float, default=0.0, help="wave_direction (0: head sea)")
    parser.add_argument("--baseline", type=Path, help="another source tree, built: its pythonfmu plant beside")
    parser.add_argument("--native-only", action="store_true",
                        help="the native plant alone (quick; no comparison of the two builds)")
    parser.add_argument("--sea-cutoff", type=float, default=0.0,
                        help="also the sea with this plant sea_cutoff (the approximation), and its error")
    parser.add_argument("--integration-step", type=float, default=None, metavar="H",
                        help=f"also the sea with this plant integration_step (s; the plant's default is "
                             f"{DEFAULT_STEP:g} s), and its error")
    parser.add_argument("--errors", action="store_true",
                        help="only the approximations' errors over every bundled sea scenario (native pair)")
    args = parser.parse_args()
    if not (0.0 <= args.sea_cutoff <= MAX_SEA_CUTOFF):
        print(f"--sea-cutoff {args.sea_cutoff!r} must lie in [0, {MAX_SEA_CUTOFF:g}]", file=sys.stderr)
        return 2
    if args.integration_step is not None and not (math.isfinite(args.integration_step)
                                                  and 0.0 < args.integration_step <= 0.5):
        print(f"--integration-step {args.integration_step!r} s must lie in (0, 0.5] (0.5 s: one RK4 step per "
              f"communication step of the scenario)", file=sys.stderr)
        return 2
    approximations = {}   # configuration name: the plant parameters that make it
    if args.sea_cutoff > 0.0:
        approximations["cutoff"] = {"sea_cutoff": args.sea_cutoff}
    if args.integration_step is not None:
        approximations["step"] = {"integration_step": args.integration_step}
    if args.errors and not approximations:
        print("--errors needs --sea-cutoff C > 0 or --integration-step H", file=sys.stderr)
        return 2
    plants = {"pythonfmu": args.fmus / "SubmarinePlant.fmu", "native": args.fmus / "native" / "SubmarinePlant.fmu"}
    if args.native_only or args.errors:
        if args.baseline is not None:
            print("--native-only and --baseline: the baseline is a pythonfmu plant", file=sys.stderr)
            return 2
        del plants["pythonfmu"]
    if args.baseline is not None:
        plants["baseline"] = args.baseline / "fmus" / "SubmarinePlant.fmu"
    controller = args.fmus / "native" / "Controller8080.fmu"
    for p in (*plants.values(), controller):
        if not p.is_file():
            print(f"{p} is missing: run python build.py", file=sys.stderr)
            return 2
    if args.errors:
        return _approximation_errors(approximations, plants["native"], controller)
    calm = load_scenario(SCENARIO)
    sea = dataclasses.replace(calm, plant_parameters={**calm.plant_parameters, "sea_state": args.sea_state,
                                                      "wave_direction": math.radians(args.direction_deg)})
    configurations = {"calm": calm, "sea": sea}
    for name, parameters in approximations.items():
        configurations[name] = dataclasses.replace(sea, plant_parameters={**sea.plant_parameters, **parameters})
    if "step" in approximations:   # the calm run at that step too: "the same run in calm water"
        configurations["calm-step"] = dataclasses.replace(
            calm, plant_parameters={**calm.plant_parameters, **approximations["step"]})
    seas = [name for name in configurations if not name.startswith("calm")]
    # interleaved, so that a change of load hits every configuration alike; medians of the repeats
    samples: dict[tuple[str, str], list[tuple[float, float, float, float]]] = {}
    results = {}
    for _ in range(args.repeat):
        for label, plant in plants.items():
            if label == "baseline":
                for name, (sample, signals) in _baseline_runs(args, plant, controller).items():
                    samples.setdefault((label, name), []).append(sample)
                    if name == "sea":
                        results[(label, name)] = signals
                continue
            for name, scenario in configurations.items():
                cpu = time.process_time()
                r = run(scenario, plant, controller)
                cpu = time.process_time() - cpu
                samples.setdefault((label, name), []).append((r.wall_time, r.loop_time, r.fmu_time["plant"], cpu))
                if name in seas:
                    results[(label, name)] = r.signals
    median = {key: [statistics.median(v[i] for v in rows) for i in range(4)] for key, rows in samples.items()}
    simulated = float(calm.duration)
    print(f"{SCENARIO}, {round(simulated / 0.5)} steps of 0.5 s ({simulated:g} s), native controller, "
          f"sea state {args.sea_state}, wave_direction {args.direction_deg:g} deg"
          f"{''.join(f', {n}: {_described(p)}' for n, p in approximations.items())}; median of {args.repeat}")
    print(f"{'plant':<10} {'sea':<9} {'x real time (run)':>18} {'x real time (loop)':>19} {'plant doStep ms':>16} "
          f"{'CPU s (run)':>12}")
    for (label, name), (wall, loop, plant_time, cpu) in median.items():
        print(f"{label:<10} {name:<9} {simulated / wall:>18.0f} {simulated / loop:>19.0f} {1e3 * plant_time:>16.1f} "
              f"{cpu:>12.3f}")

    def against(name: str) -> list[str]:   # the calm runs a sea run is compared with
        return ["calm", "calm-step"] if name == "step" else ["calm"]

    for label in plants:
        for name in seas if label != "baseline" else ("sea",):
            for calm_name in against(name):
                c, s = median[(label, calm_name)], median[(label, name)]
                print(f"{label}: {name} / {calm_name}: run {s[0] / c[0]:.2f}x wall, {s[3] / c[3]:.2f}x CPU; "
                      f"loop {s[1] / c[1]:.2f}x")
    for name in seas:
        for calm_name in against(name):
            c, s = median[("native", calm_name)], median[("native", name)]
            print(f"native plant: the {name} run costs {s[3] / c[3]:.2f}x the {calm_name} run's CPU "
                  f"({s[0] / c[0]:.2f}x wall), target <= {TARGET_RATIO:g}x: "
                  f"{'met' if s[3] / c[3] <= TARGET_RATIO else 'NOT met'}")
    same = True
    if "pythonfmu" in plants:
        for name in seas:
            equal = _identical(results[("pythonfmu", name)], results[("native", name)])
            print(f"{name} runs of both plant builds bit-identical: {equal}")
            same = same and equal
    for name, parameters in approximations.items():
        print(f"{_described(parameters)} against the exact sea (native): "
              f"{_error(results[('native', 'sea')], results[('native', name)])}")
    if args.baseline is not None:
        c, s = median[("baseline", "sea")], median[("pythonfmu", "sea")]
        same_as_baseline = _identical(results[("pythonfmu", "sea")], results[("baseline", "sea")])
        print(f"pythonfmu sea run, baseline / this build: {c[0] / s[0]:.2f}x wall, {c[3] / s[3]:.2f}x CPU, "
              f"plant doStep {c[2] / s[2]:.2f}x; bit-identical to the baseline's: {same_as_baseline}")
        for name, parameters in approximations.items():
            s = median[("pythonfmu", name)]
            print(f"pythonfmu sea run with {_described(parameters)}, baseline's exact sea run / it: "
                  f"{c[0] / s[0]:.2f}x wall, {c[3] / s[3]:.2f}x CPU")
        same = same and same_as_baseline
    return 0 if same else 1


def _identical(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def _error(exact: dict, approximate: dict) -> str:
    """The approximation's largest difference: in depth (ft) and pitch (deg), and over every recorded column
    relative to that column's largest magnitude in the exact run (the column named)."""
    depth = float(np.max(np.abs(approximate["plant.depth"] - exact["plant.depth"]))) / FT
    pitch = math.degrees(float(np.max(np.abs(approximate["plant.pitch"] - exact["plant.pitch"]))))
    worst, column = 0.0, None
    for k, e in exact.items():
        scale = float(np.max(np.abs(e))) if len(e) else 0.0
        if scale > 0.0:
            d = float(np.max(np.abs(approximate[k] - e))) / scale
            if d > worst:
                worst, column = d, k
    return f"depth {depth:.2e} ft, pitch {pitch:.2e} deg, largest relative {worst:.2e} ({column})"


def _described(parameters: dict) -> str:
    return ", ".join(f"{k} = {v:g}{' s' if k == 'integration_step' else ''}" for k, v in parameters.items())


def _rms_change(exact, other) -> str:
    """The change of the run's RMS depth (ft) and pitch (deg) errors, relative to the exact run's."""
    a, b = summarize(exact), summarize(other)
    parts = []
    for field, unit in (("depth_rms_error_ft", "ft"), ("pitch_rms_error_deg", "deg")):
        x, y = getattr(a, field), getattr(b, field)
        parts.append(f"{field} {x:.4g} -> {y:.4g} {unit} ({(y - x) / x:+.2%})" if x else f"{field} n/a")
    return ", ".join(parts)


def _approximation_errors(approximations: dict[str, dict], plant: Path, controller: Path) -> int:
    """Each approximation's run against the exact one for every bundled scenario with a sea, native pair,
    beside the exact model with half the integration step (the loop's own sensitivity)."""
    refined = {"integration_step": DEFAULT_STEP / 2.0}
    print(f"against the exact model at the default settings, native pair, every bundled scenario with a sea: "
          f"{'; '.join(_described(p) for p in approximations.values())}; yardstick: {_described(refined)}")
    for name in bundled_scenarios():
        s = load_scenario(name)
        p = s.plant_parameters
        if not (s.sea_state or p.get("sea_state", 0) or p.get("significant_wave_height", 0.0)):
            continue
        exact = run(s, plant, controller)
        for parameters in (*approximations.values(), refined):
            other = run(dataclasses.replace(s, plant_parameters={**p, **parameters}), plant, controller)
            print(f"  {name}, {_described(parameters)}: {_error(exact.signals, other.signals)}; "
                  f"{_rms_change(exact, other)}", flush=True)
    return 0


# one calm and one sea run of a pythonfmu plant in a process of its own on that source tree's code: prints
# per run (wall, loop, plant doStep, CPU) and writes the sea run's signals to an .npz
_BASELINE = """
import dataclasses, json, math, sys, time
import numpy as np
from orchestrator.master import run
from orchestrator.scenario import load_scenario
plant, controller, sea_state, direction, out = sys.argv[1:]
calm = load_scenario(%r)
sea = dataclasses.replace(calm, plant_parameters={**calm.plant_parameters, "sea_state": int(sea_state),
                                                  "wave_direction": math.radians(float(direction))})
samples = {}
for name, scenario in (("calm", calm), ("sea", sea)):
    cpu = time.process_time()
    r = run(scenario, plant, controller)
    samples[name] = (r.wall_time, r.loop_time, r.fmu_time["plant"], time.process_time() - cpu)
    if name == "sea":
        np.savez(out, **r.signals)
print(json.dumps(samples))
""" % SCENARIO


def _baseline_runs(args, plant: Path, controller: Path) -> dict:
    """{calm, sea: ((wall, loop, plant doStep, CPU), sea signals)} of the baseline tree's pythonfmu plant,
    with the baseline's own native controller where it has one (an older master may refuse this build's
    controller: inputs it does not know), else this build's."""
    own = args.baseline / "fmus" / "native" / "Controller8080.fmu"
    controller = own if own.is_file() else controller
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sea.npz"
        done = subprocess.run([sys.executable, "-c", _BASELINE, str(plant), str(controller.resolve()),
                               str(args.sea_state), str(args.direction_deg), str(out)], cwd=args.baseline,
                              env={**os.environ, "PYTHONPATH": str(args.baseline.resolve())},
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise SystemExit(f"the baseline's runs failed ({args.baseline}):\n{done.stderr[-2000:]}")
        samples = json.loads(done.stdout.splitlines()[-1])
        with np.load(out) as signals:
            sea = dict(signals)
    return {name: (tuple(v), sea) for name, v in samples.items()}


if __name__ == "__main__":
    sys.exit(main())
