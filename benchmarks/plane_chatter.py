"""Plane chatter after a depth change: the 5-point derivative against the Kalman filter (issue 12).

    python benchmarks/plane_chatter.py [--scenario thesis-depth-60ft] [--settled 250] [--controller F]

Runs the scenario once per controller `rate_estimator` through our master and prints, over t >= --settled
(the boat at its ordered depth in calm water, so what moves the planes is the quantised depth and pitch):
per plane the RMS plane rate (deg/s, of the actual plane angle, sample to sample) and the reversals per
minute (turning points beyond a 0.1 deg hysteresis, report.reversals), and the RMS depth and pitch errors.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.master import run  # noqa: E402
from orchestrator.report import reversals, rms, rms_rate  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

ESTIMATORS = ("lsq5", "kalman")


def activity(times: np.ndarray, plane: np.ndarray) -> tuple[float, float]:
    """(RMS rate in deg/s, reversals per minute) of a plane angle (rad) sampled at `times`, as the run
    summary defines them (orchestrator/report.py)."""
    span = times[-1] - times[0]
    return math.degrees(rms_rate(times, plane)), reversals(plane) / span * 60.0


def measure(scenario, plant: Path, controller: Path, settled: float, estimator: str) -> dict[str, float]:
    params = {**scenario.controller_parameters, "rate_estimator": estimator}
    result = run(dataclasses.replace(scenario, controller_parameters=params), plant, controller)
    t = result.time
    keep = t >= settled
    cols = result.signals
    ordered = np.array([scenario.commands_at(x)["ordered_depth"] for x in t[keep]])
    out = {"depth_rms_ft": rms(cols["plant.depth"][keep] - ordered) / 0.3048,
           "pitch_rms_deg": math.degrees(rms(cols["plant.pitch"][keep]))}
    for plane in ("stern_plane", "bow_plane"):
        out[f"{plane}_rate_rms_degps"], out[f"{plane}_reversals_per_min"] = activity(t[keep], cols[f"plant.{plane}"][keep])
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="thesis-depth-60ft")
    parser.add_argument("--settled", type=float, default=250.0, help="start of the measured window (s)")
    parser.add_argument("--plant", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    args = parser.parse_args()
    for path in (args.plant, args.controller):
        if not path.is_file():
            print(f"plane_chatter: {path} missing: run python build.py first", file=sys.stderr)
            return 2
    scenario = load_scenario(args.scenario)
    rows = {e: measure(scenario, args.plant, args.controller, args.settled, e) for e in ESTIMATORS}
    print(f"{scenario.name}, t >= {args.settled:g} s of {scenario.duration:g} s:")
    print(f"  {'':8s} {'depth RMS':>10s} {'pitch RMS':>10s} {'stern rate RMS':>15s} {'stern rev/min':>14s} "
          f"{'bow rate RMS':>13s} {'bow rev/min':>12s}")
    for e, r in rows.items():
        print(f"  {e:8s} {r['depth_rms_ft']:8.3f} ft {r['pitch_rms_deg']:7.3f} deg "
              f"{r['stern_plane_rate_rms_degps']:9.3f} deg/s {r['stern_plane_reversals_per_min']:14.1f} "
              f"{r['bow_plane_rate_rms_degps']:7.3f} deg/s {r['bow_plane_reversals_per_min']:12.1f}")
    lsq, kal = rows["lsq5"], rows["kalman"]
    for plane in ("stern_plane", "bow_plane"):
        print(f"  {plane}: RMS rate {lsq[f'{plane}_rate_rms_degps'] / kal[f'{plane}_rate_rms_degps']:.1f}x lower, "
              f"reversals {lsq[f'{plane}_reversals_per_min'] / max(kal[f'{plane}_reversals_per_min'], 1e-9):.1f}x "
              f"fewer with the Kalman filter")
    return 0


if __name__ == "__main__":
    sys.exit(main())
