"""The sweep's speed: runs per minute per worker, its overhead against bare runs, scaling to 2 workers.

    python benchmarks/bench_sweep.py [--native] [--duration 400] [--iw2 4] [--count K]
    python benchmarks/bench_sweep.py --spec weights-by-sea-state [--native] [--iw2 2]

All figures from one run of this script, over a grid of iw1 = 1..3 x iw2 = 1..N (default 12 runs; x K
speeds with --count K, default 10 with --native) of thesis-depth-60ft (400 s), pythonfmu FMUs from fmus/
(--native: fmus/native/):
- bare: the same runs in this process, master.run_instances on one FMU pair reset between runs (what a
  sweep worker does, without the sweep), and one master.run (fresh instances) for reference;
- sweep: orchestrator.sweep.sweep with 1 and 2 local workers, on the full grid and on its first half
  (iw2 = 1..N/2). Wall time includes the process pool's start; the marginal cost of a run,
  (T(full) - T(half)) / (runs in full - runs in half), excludes it;
- overhead = marginal sweep time per run / bare time per run - 1 (goal <= 10 %);
- scaling = 1-worker / 2-worker time, on wall times and on marginal times (goal >= 1.8x).
--spec NAME (a bundled sweep of orchestrator/sweeps/, or a spec file) measures that sweep instead, its
grid's iw2 cut to 1..N (--iw2; its other fields and its duration as the spec has them), e.g.
weights-by-sea-state with --iw2 2: 60 runs of 600 s in sea states 3-5 (half: 30).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator import sweep  # noqa: E402
from orchestrator.connections import default_map  # noqa: E402
from orchestrator.fmu_instance import FmuInstance  # noqa: E402
from orchestrator.master import Ordering, run, run_instances  # noqa: E402

SPEC = """[sweep]
scenario = "thesis-depth-60ft"
duration_s = {duration}
[grid]
iw1 = [1, 2, 3]
iw2 = {iw2}
"""
# --count K > 1: K speeds per grid point, for FMUs so fast that 12 runs are too few to time
RANDOM = """[random]
count = {count}
seed = 1
speed_kn = [9.5, 10.5]
"""


def _spec(folder: Path, name: str, duration: float, iw2: list[int], count: int) -> sweep.Spec:
    path = folder / f"{name}.toml"
    text = SPEC.format(duration=duration, iw2=iw2) + (RANDOM.format(count=count) if count > 1 else "")
    path.write_text(text)
    return sweep.load_spec(path)


def _bundled(name: str, iw2: list[int]) -> sweep.Spec:
    """A bundled sweep spec (or a spec file) with its grid's iw2 replaced (the spec's text says so too, so
    that a sweep folder records what ran)."""
    path = Path(name) if name.endswith(".toml") else sweep.SWEEP_DIR / f"{name}.toml"
    spec = sweep.load_spec(path)
    if "iw2" not in spec.grid:
        raise SystemExit(f"bench_sweep: {path}: the spec's [grid] has no iw2 to cut")
    return dataclasses.replace(spec, grid={**spec.grid, "iw2": iw2}, text=f"{spec.text}\n# bench_sweep: iw2 = {iw2}\n")


def _bare(spec: sweep.Spec, plant: Path, controller: Path) -> tuple[float, float]:
    """(seconds per run with one reset pair, seconds of one master.run with fresh instances)."""
    cmap, runs = default_map(), sweep.expand(spec)
    with FmuInstance(plant, "plant") as p, FmuInstance(controller, "controller") as c:
        run_instances(sweep.scenario_for(spec.base, runs[0][1], runs[0][0]), p, c, cmap)   # warm-up
        start = time.perf_counter()
        for rid, values in runs:
            p.reset()
            c.reset()
            run_instances(sweep.scenario_for(spec.base, values, rid), p, c, cmap)
        per_run = (time.perf_counter() - start) / len(runs)
    start = time.perf_counter()
    run(sweep.scenario_for(spec.base, runs[0][1], runs[0][0]), plant, controller, cmap)
    return per_run, time.perf_counter() - start


def _sweep(spec: sweep.Spec, out: Path, plant: Path, controller: Path, workers: int) -> float:
    start = time.perf_counter()
    with contextlib.redirect_stderr(io.StringIO()):   # the progress line
        new, total = sweep.sweep(spec, out, plant, controller, default_map(), Ordering.GAUSS_SEIDEL.value,
                                 workers=workers)
    wall = time.perf_counter() - start
    rows = sweep.read_journal(out / "journal.jsonl")
    failed = [r["error"] for r in rows.values() if "error" in r]
    if new != total or failed:
        raise SystemExit(f"bench_sweep: {out}: {new} of {total} runs, failed: {failed[:1]}")
    return wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--native", action="store_true", help="the native FMUs of fmus/native/")
    parser.add_argument("--duration", type=float, default=400.0, help="simulated seconds per run")
    parser.add_argument("--iw2", type=int, default=4,
                        help="grid iw2 = 1..N, N in 2..5 (3N runs; the half: iw2 = 1..N//2)")
    parser.add_argument("--spec", help="a bundled sweep (e.g. weights-by-sea-state) or a spec file instead of "
                        "the 60 ft depth change grid; --duration and --count do not apply")
    parser.add_argument("--count", type=int, help="K speeds (9.5..10.5 kn) per grid point: 3N x K runs "
                        "(default 1; 10 with --native)")
    args = parser.parse_args()
    count = args.count or (10 if args.native else 1)
    folder = ROOT / "fmus" / ("native" if args.native else "")
    plant, controller = folder / "SubmarinePlant.fmu", folder / "Controller8080.fmu"
    for path in (plant, controller):
        if not path.is_file():
            print(f"bench_sweep: {path} missing: run python build.py first", file=sys.stderr)
            return 2
    if not 2 <= args.iw2 <= 5:
        print("bench_sweep: --iw2: 2..5", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        if args.spec:
            full = _bundled(args.spec, list(range(1, args.iw2 + 1)))
            half = _bundled(args.spec, list(range(1, args.iw2 // 2 + 1)))
        else:
            full = _spec(tmp, "full", args.duration, list(range(1, args.iw2 + 1)), count)
            half = _spec(tmp, "half", args.duration, list(range(1, args.iw2 // 2 + 1)), count)
        n_full, n_half = len(sweep.expand(full)), len(sweep.expand(half))
        bare, fresh = _bare(full, plant, controller)
        wall = {(w, name): _sweep(spec, tmp / f"{name}-{w}", plant, controller, w)
                for w in (1, 2) for name, spec in (("half", half), ("full", full))}
    marginal = {w: (wall[w, "full"] - wall[w, "half"]) / (n_full - n_half) for w in (1, 2)}
    duration = full.base.duration if args.spec else args.duration
    print(f"{args.spec or full.base.name}: {duration:.0f} s simulated per run, {n_full} runs (half: {n_half}); "
          f"FMUs {folder.relative_to(ROOT)}/")
    print(f"  bare, one process, reset pair : {bare:7.3f} s/run  ({60 / bare:6.1f} runs/min)")
    print(f"  bare, master.run (fresh pair) : {fresh:7.3f} s/run")
    for w in (1, 2):
        print(f"  sweep, {w} worker{'s' if w > 1 else ' '}              : wall {wall[w, 'full']:6.2f} s "
              f"({wall[w, 'half']:5.2f} s for half), marginal {marginal[w]:6.3f} s/run; "
              f"{60 * n_full / wall[w, 'full'] / w:6.1f} runs/min/worker on wall, "
              f"{60 / marginal[w] / w:6.1f} marginal")
    print(f"  sweep overhead per run (1 worker, marginal vs bare): {100 * (marginal[1] / bare - 1):+.1f} % "
          f"(goal <= 10 %); on wall incl. start: {100 * (wall[1, 'full'] / n_full / bare - 1):+.1f} %")
    print(f"  scaling 1 -> 2 workers: {wall[1, 'full'] / wall[2, 'full']:.2f}x on wall, "
          f"{marginal[1] / marginal[2]:.2f}x marginal (goal >= 1.8x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
