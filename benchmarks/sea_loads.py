"""The sea's first-order loads on the hypothetical-sub against the continuous strip integral.

    python benchmarks/sea_loads.py [--depth-ft 60]

A regular wave of 1 m amplitude, the boat level at rest with the CG at --depth-ft, no cross-flow drag (so
only the first-order loads remain; the suction is steady and drops out of the first harmonic, taken over
64 instants of one period). The continuous strip integral of the uniform sections over [-L/2, L/2] at the
sections' centres (the hull's axis, z_B above the CG): per length (rho S + m33) a e^(ikx) in heave,
rho S a in surge, so |Z| = c a 2 sin(kL/2)/k and M = z_B X - int x f_z dx (the closed forms of
tests/test_sea_loads.py). Printed per period: the plant's heave and pitch against them (relative error;
for the pitch also as a share of |Z| L/2, which stays meaningful where M itself vanishes, near 6.4 s), and
in a beam sea the roll moment K (N m per m of wave) with the static heel it would give, K / (B BG).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from fmu_common.units import FT  # noqa: E402
from plant_fmu.seaway import Seaway  # noqa: E402
from plant_fmu.vehicle import load_vehicle  # noqa: E402
from plant_fmu.wave_forces import SeaForces  # noqa: E402

PERIODS = (5.0, 6.0, 6.4, 7.0, 8.0, 9.0, 10.0, 12.0, 15.0)


def first_harmonic(vehicle, period: float, depth: float, heading: float) -> np.ndarray:
    forces = SeaForces(vehicle, Seaway.regular(1.0, period, 0.0, vehicle.g))
    t = np.arange(64) * (period / 64)
    state = [0.0] * 8 + [depth, 0.0, 0.0, heading]
    return (2 / 64) * (np.exp(-2j * math.pi / period * t) @ np.array(
        [forces.generalised_force(ti, state) for ti in t]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depth-ft", type=float, default=60.0, help="the CG's depth")
    args = parser.parse_args()
    boat = load_vehicle("hypothetical-sub")
    boat = dataclasses.replace(boat, cross_flow=dataclasses.replace(boat.cross_flow, Cdy=0.0, Cdz=0.0))
    rho, g, z_b = boat.rho, boat.g, boat.r_b[2]
    volume = boat.buoyancy / (rho * g)
    half = boat.cross_flow.x[-1]
    depth = args.depth_ft * FT
    c = (rho * volume - boat.dimensional("Zwdot")) / (2 * half)
    print(f"hypothetical-sub, CG at {args.depth_ft:g} ft, axis {(depth + z_b) / FT:g} ft, 1 m regular wave")
    print(f"{'T s':>5} {'lambda/L':>8} {'heave err %':>11} {'pitch err %':>11} {'pitch err / |Z|L/2':>19} "
          f"{'beam K N m':>11} {'heel deg':>8}")
    for period in PERIODS:
        w = 2 * math.pi / period
        k = w * w / g
        a = w * w * math.exp(-k * (depth + z_b))
        heave = c * a * 2 * math.sin(k * half) / k
        surge = -1j * rho * volume / (2 * half) * a * 2 * math.sin(k * half) / k
        pitch = z_b * surge - 1j * c * a * 2 * (math.sin(k * half) / k ** 2 - half * math.cos(k * half) / k)
        head = first_harmonic(boat, period, depth, 0.0)
        beam = first_harmonic(boat, period, depth, math.pi / 2)
        print(f"{period:>5g} {2 * math.pi / k / (2 * half):>8.2f} {100 * (abs(head[2]) / abs(heave) - 1):>11.2f} "
              f"{100 * (abs(head[4]) / abs(pitch) - 1):>11.2f} "
              f"{abs(head[4] - pitch) / (abs(heave) * half):>19.4f} {abs(beam[3]):>11.3g} "
              f"{math.degrees(abs(beam[3]) / (boat.buoyancy * -z_b)):>8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
