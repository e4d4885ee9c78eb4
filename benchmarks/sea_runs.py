"""The seaway table of docs/seaway-runs.md: both rate estimators in calm water and at each bundled sea state.

    python benchmarks/sea_runs.py [--plant fmus/SubmarinePlant.fmu] [--controller fmus/Controller8080.fmu]

Runs, through our master and the pythonfmu FMUs by default (the native pair gives the same rows, bit for
bit, faster), the calm 60 ft depth
change (also with the default sensor noise) and calm periscope depth with `rate_estimator` lsq5 and
kalman, then every bundled seaway scenario
(periscope-depth-ss*, depth-60ft-ss4, each with its -kalman twin), and prints one Markdown row per run with
the summary's measures (orchestrator/report/: RMS errors and plane activity over the measuring window,
time at a plane limit and broaching over the whole run), then per pair the issue's goal: plane activity
(RMS rate and reversals of both planes) at least 3x lower with the Kalman filter at an equal or better RMS
depth error. Not run by the tests: about 2 min of wall time here (docs/seaway-runs.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.master import run  # noqa: E402
from orchestrator.report import _fmt, summarize  # noqa: E402
from orchestrator.scenario import DEFAULT_SENSOR_NOISE, bundled_scenarios, load_scenario  # noqa: E402

# calm runs: table label -> (bundled scenario, Scenario fields replaced)
CALM = {"thesis-depth-60ft": ("thesis-depth-60ft", {}), "periscope-depth": ("periscope-depth", {}),
        "thesis-depth-60ft` + `sensor_noise = true": ("thesis-depth-60ft", {"sensor_noise": DEFAULT_SENSOR_NOISE})}
SEA_PREFIXES = ("periscope-depth-ss", "depth-60ft-ss")
COLUMNS = ("RMS depth error (ft)", "RMS pitch error (deg)", "stern RMS rate (deg/s)", "stern rev/min",
           "bow RMS rate (deg/s)", "bow rev/min", "stern / bow at limit (s)", "broaching (s)",
           "first broach (s)", "least submergence (ft)")


def _row(name: str, estimator: str, s) -> str:
    cells = [_fmt(s.depth_rms_error_ft, ".3f"), _fmt(s.pitch_rms_error_deg, ".3f"),
             _fmt(s.stern_rate_rms_degps, ".2f"), _fmt(s.stern_reversals_per_min, ".1f"),
             _fmt(s.bow_rate_rms_degps, ".2f"), _fmt(s.bow_reversals_per_min, ".1f"),
             f"{_fmt(s.stern_at_limit_s, '.1f')} / {_fmt(s.bow_at_limit_s, '.1f')}",
             _fmt(s.broach_s, ".1f"), _fmt(s.first_broach_s, ".1f"), _fmt(s.least_submergence_ft, ".2f")]
    return f"| `{name}` | {estimator} | " + " | ".join(cells) + " |"


def _goal(name: str, lsq, kal) -> str | None:
    """The goal's row, or None when neither run moves its planes in the window (nothing to lower)."""
    ratios = []
    for plane in ("stern", "bow"):
        for measure in ("rate_rms_degps", "reversals_per_min"):
            a, b = getattr(lsq, f"{plane}_{measure}"), getattr(kal, f"{plane}_{measure}")
            if a == b == 0:
                return None
            ratios.append(float("inf") if b == 0 else a / b)
    depth_ok = kal.depth_rms_error_ft <= lsq.depth_rms_error_ft
    met = depth_ok and min(ratios) >= 3.0
    return (f"| `{name}` | {ratios[0]:.1f}x / {ratios[1]:.1f}x | {ratios[2]:.1f}x / {ratios[3]:.1f}x | "
            f"{lsq.depth_rms_error_ft:.3f} -> {kal.depth_rms_error_ft:.3f} ft | {'met' if met else 'not met'} |")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    args = parser.parse_args()
    for path in (args.plant, args.controller):
        if not path.is_file():
            print(f"sea_runs: {path} missing: run python build.py first", file=sys.stderr)
            return 2
    pairs = {}   # name -> {estimator: Summary}
    for label, (name, fields) in CALM.items():
        base = dataclasses.replace(load_scenario(name), **fields)
        pairs[label] = {e: summarize(run(dataclasses.replace(base, rate_estimator=e), args.plant, args.controller))
                        for e in ("lsq5", "kalman")}
    for name in bundled_scenarios():
        if name.startswith(SEA_PREFIXES) and not name.endswith("-kalman"):
            pairs[name] = {e: summarize(run(load_scenario(name if e == "lsq5" else f"{name}-kalman"),
                                            args.plant, args.controller)) for e in ("lsq5", "kalman")}
            print(f"  ran {name}, {name}-kalman", file=sys.stderr)
    print("| scenario | rate_estimator | " + " | ".join(COLUMNS) + " |")
    print("|---|---|" + "---:|" * len(COLUMNS))
    for name, runs in pairs.items():
        for estimator, s in runs.items():
            print(_row(name, estimator, s))
    print()
    print("| scenario | stern: RMS rate / reversals lower by | bow: RMS rate / reversals lower by | "
          "RMS depth error lsq5 -> kalman | goal (all four >= 3x, depth error not worse) |")
    print("|---|---:|---:|---:|---|")
    for name, runs in pairs.items():
        row = _goal(name, runs["lsq5"], runs["kalman"])
        print(row or f"| `{name}` | no plane motion in either run | | | - |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
