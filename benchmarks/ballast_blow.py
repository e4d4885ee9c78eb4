"""The emergency blow from several depths, and the plane angles that hold an out-of-trim boat level.

    python benchmarks/ballast_blow.py [--fmu fmus/SubmarinePlant.fmu] [--depths-ft 160 300 500 1000]

The hypothetical-sub at rest (command speed 0) with `main_ballast_blow` true from t = 0, 0.5 s steps
through the FMU for 200 s: when the main ballast tanks are dry, the air left, the water left when the banks
fell to the sea's pressure (docs/plant.md "Variable weight"). Then the steady stern- and bow-plane angles
that carry 100,000 lb of excess weight and 3,000,000 ft lb of bow-heavy moment at 15 kn (issue 20's
out-of-trim case), from Z'ds, Z'db, M'ds, M'db of the vehicle file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from fmu_common.thesis import TRIM_SPEED  # noqa: E402
from fmu_common.units import DEG, FT, FT_LBF, LBF  # noqa: E402
from orchestrator.fmu_instance import FmuInstance  # noqa: E402
from plant_fmu.vehicle import load_vehicle  # noqa: E402


def blow(fmu: Path, depth_ft: float, duration: float = 200.0, step: float = 0.5) -> tuple[float | None, float, float]:
    """(s until the tanks are dry or None, kg of water left, kg of air left)."""
    with FmuInstance(fmu) as plant:
        plant.initialize(parameters={"initial_speed": 0.0, "initial_depth": depth_ft * FT})
        plant.set("command_speed", 0.0)
        plant.set("main_ballast_blow", True)
        dry = None
        for k in range(int(round(duration / step))):
            plant.do_step(k * step, step)
            if dry is None and plant.get("main_ballast_water") <= 0.0:
                dry = (k + 1) * step
        return dry, plant.get("main_ballast_water"), plant.get("blow_air_remaining")


def holding_planes(weight_lb: float = 1e5, moment_ftlb: float = 3e6) -> tuple[float, float]:
    """(stern, bow) plane angles (deg) of level flight at the trim speed: rho/2 L^2 u^2 (Z'ds ds + Z'db db)
    = -W0, rho/2 L^3 u^2 (M'ds ds + M'db db) = M0."""
    boat = load_vehicle("hypothetical-sub")
    q2 = 0.5 * boat.rho * boat.length ** 2 * TRIM_SPEED ** 2
    a = np.array([[q2 * boat.prime("Zds"), q2 * boat.prime("Zdb")],
                  [q2 * boat.length * boat.prime("Mds"), q2 * boat.length * boat.prime("Mdb")]])
    ds, db = np.linalg.solve(a, [-weight_lb * LBF, moment_ftlb * FT_LBF])
    return ds / DEG, db / DEG


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--depths-ft", type=float, nargs="+", default=[160.0, 300.0, 500.0, 1000.0])
    args = parser.parse_args(argv)
    for depth in args.depths_ft:
        dry, water, air = blow(args.fmu, depth)
        when = f"dry after {dry:.1f} s" if dry is not None else f"not dry: {water / 1000:.0f} t left"
        print(f"blow from {depth:g} ft: {when}, {air:.0f} kg of air left")
    ds, db = holding_planes()
    print(f"100,000 lb heavy, 3,000,000 ft lb bow heavy at {TRIM_SPEED / FT:.2f} ft/s: stern plane {ds:.2f} deg, "
          f"bow plane {db:.2f} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
