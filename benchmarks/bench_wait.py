"""What a user waits for: `python -m orchestrator run` of a 4,000 s run with plots, whole and by phase, side
by side in one run.

    python benchmarks/bench_wait.py [--repeat 5] [--scenario thesis-depth-60ft] [--duration 4000]
                                    [--fmus fmus/native] [--baseline-tree DIR]

Each repeat (interleaved, so load drifts hit every line alike) measures in fresh processes: the bare
interpreter (`python -c pass`), the command's start-up (`import orchestrator.__main__`), the whole command
with and without plots, and the phases of one run in a process of their own (the command's imports; the
simulation; the CSV; the PNGs drawn here, serially, matplotlib's import apart, in the command's two shares,
then the overview made from them; the PNGs drawn beside the CSV by report.PlotProcess, from start() to
wait(), the process forked before the run as the command does). Each line: the median wall time
and the median CPU time (user + system, the process and the children it reaped). --baseline-tree DIR adds
the whole command run from another checkout (e.g. `git archive main | tar -x -C DIR`) with the same FMUs.

A loaded machine stretches wall times far more than CPU times, so the quiet-machine estimate is made from CPU
times: start-up + the longer of (the simulation, matplotlib's import beside it) + the longest of (the CSV,
the longer drawing share and then the overview, the CSV and all of the drawing on two cores) + the rest of
the whole command's own CPU time (checking the inputs, the summary, exit). Not a test: numbers vary with load.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# the phases of one run, timed inside one process (printed as JSON: name -> [wall s, CPU s])
_PHASES = r"""
import json, sys, time
from pathlib import Path
t0, c0 = time.perf_counter(), time.process_time()
def lap(name, out={}, last=[t0, c0]):
    t, c = time.perf_counter(), time.process_time()
    out[name] = [t - last[0], c - last[1]]
    last[:] = [t, c]
    return out
import orchestrator.__main__   # the command's imports, and what it sets before them
from orchestrator.connections import default_map
from orchestrator.master import run
from orchestrator.report import PlotProcess, write_csv, write_overview, write_plots
from orchestrator.scenario import load_scenario
scenario_name, duration, plant, controller, out = sys.argv[1:6]
out = Path(out)
lap("imports")
sc = load_scenario(scenario_name, float(duration), "--duration")
with PlotProcess() as beside:
    lap("fork")
    result = run(sc, Path(plant), Path(controller), default_map())
    lap("simulation")
    beside.start(result, out / "beside")
    beside.wait()
    lap("plots beside")
write_csv(result, out / "run.csv")
lap("csv")
import matplotlib.figure
lap("matplotlib import")
for k in range(2):
    write_plots(result, out / "here", (k, 2))
    lap(f"plots here, share {k + 1} of 2")
write_overview(result, out / "here")
lap("overview, from the PNGs")
print(json.dumps(lap("end")))
"""


def _timed(cmd: list[str], tree: Path) -> tuple[float, float]:
    """Wall and CPU time (s) of a command run from a checkout (its folder the first on the path), its
    children included."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=tree, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {done.returncode}\n{done.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--scenario", default="thesis-depth-60ft")
    parser.add_argument("--duration", type=float, default=4000.0, help="s (default 4000)")
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus" / "native", help="the pair's folder")
    parser.add_argument("--baseline-tree", type=Path, help="another checkout to run the whole command from")
    args = parser.parse_args()
    plant, controller = args.fmus / "SubmarinePlant.fmu", args.fmus / "Controller8080.fmu"
    for p in (plant, controller):
        if not p.is_file():
            print(f"{p} is missing: run python build.py", file=sys.stderr)
            return 2
    py = sys.executable
    with tempfile.TemporaryDirectory(prefix="bench-wait-") as tmp:
        run_cmd = [py, "-m", "orchestrator", "run", args.scenario, "--duration", f"{args.duration:g}",
                   "--plant", str(plant.resolve()), "--controller", str(controller.resolve()), "--out"]
        lines: dict[str, list[tuple[float, float]]] = {}
        phases: dict[str, list[tuple[float, float]]] = {}
        for i in range(args.repeat):
            measures = {
                "interpreter (python -c pass)": ([py, "-c", "pass"], ROOT),
                "start-up (import orchestrator.__main__)": ([py, "-c", "import orchestrator.__main__"], ROOT),
                "whole command, --no-plots": (run_cmd + [f"{tmp}/n{i}", "--no-plots"], ROOT),
                "whole command, with plots": (run_cmd + [f"{tmp}/p{i}"], ROOT)}
            if args.baseline_tree:
                measures["baseline tree, with plots"] = (run_cmd + [f"{tmp}/b{i}"], args.baseline_tree.resolve())
            for name, (cmd, tree) in measures.items():
                lines.setdefault(name, []).append(_timed(cmd, tree))
            done = subprocess.run([py, "-c", _PHASES, args.scenario, f"{args.duration:g}", str(plant.resolve()),
                                   str(controller.resolve()), f"{tmp}/f{i}"], env=dict(os.environ, PYTHONPATH=str(ROOT)),
                                  cwd=ROOT,
                                  capture_output=True, text=True, check=True)
            for name, value in json.loads(done.stdout.splitlines()[-1]).items():
                phases.setdefault(name, []).append(tuple(value))
    load = os.getloadavg()[0]
    print(f"{args.scenario}, {args.duration:g} s, {args.fmus}; median of {args.repeat}; "
          f"load average {load:.1f} on {os.cpu_count()} cores")
    print(f"{'what':<44} {'wall s':>7} {'CPU s':>7}")
    med = {name: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
           for name, v in {**lines, **{f"  phase: {k}": v for k, v in phases.items() if k != 'end'}}.items()}
    for name, (wall, cpu) in med.items():
        print(f"{name:<44} {wall:7.3f} {cpu:7.3f}")
    cpu = {name.removeprefix("  phase: "): c for name, (_, c) in med.items()}
    csv_s, share = cpu["csv"], [cpu[f"plots here, share {k} of 2"] for k in (1, 2)]
    overview = cpu["overview, from the PNGs"]   # made after both shares, in share 1's process
    drawing = max(csv_s, max(share) + overview, (csv_s + sum(share) + overview) / 2)
    start_up = cpu["start-up (import orchestrator.__main__)"]
    # the drawing begins once both the run and the drawing process's matplotlib import are done
    simulation = max(cpu["simulation"], cpu["matplotlib import"])
    rest = max(0.0, cpu["whole command, --no-plots"] - start_up - cpu["simulation"] - csv_s)
    estimate = start_up + simulation + drawing + rest
    print(f"quiet-machine estimate of the whole command with plots: {estimate:.2f} s = start-up {start_up:.2f} + "
          f"the longer of the simulation and matplotlib's import {simulation:.2f} + the CSV beside the PNGs on "
          f"2 cores {drawing:.2f} + the rest {rest:.2f} (CPU times)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
