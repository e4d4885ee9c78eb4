"""Command line of program GAIN: `python -m controller_fmu.design.gains` writes the LQR gain table of a vehicle.

The design is `controller_fmu.design` (linear model, Riccati equation, table, plots), the table format
`controller_fmu.gain_table`; docs/gains.md explains both.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from controller_fmu.design.plots import plot_histories
from controller_fmu.design.riccati import C_NOMINAL
from controller_fmu.design.tabulate import gain_table
from controller_fmu.gain_table import THESIS_SCHEDULE, T_FINAL, Variant, weight_indices
from fmu_common.errors import ProjectError
from fmu_common.files import atomic_write
from fmu_common.thesis import SPEED_STEP_FTPS
from plant_fmu.vehicle import DEFAULT_VEHICLE, load_vehicle

_S = THESIS_SCHEDULE


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, as for every other bad input
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m controller_fmu.design.gains",
        description="Program GAIN (Dockhorn 1976): steady-state LQR depth/pitch gains F = -K B for every "
                    f"speed 1..{len(_S.speeds_ftps)} kn ({_S.speeds_ftps[0]}..{_S.speeds_ftps[-1]} ft/s), "
                    f"w1 in {{{_S.w1[0]}..{_S.w1[-1]}}}, w2 in {{{_S.w2[0]:g}..{_S.w2[-1]:g}}}, written as "
                    "the table FF[IU][IW1][IW2][I][J] in JSON (see docs/gains.md). The controller applies "
                    "delta = S^-1 F^T y; c1, c2 other than the nominal values only scale the outputs.")
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE,
                   help=f"bundled vehicle name or path to a vehicle file (default {DEFAULT_VEHICLE})")
    p.add_argument("--out", default="gains.json", help="output JSON file, written atomically (default "
                   "gains.json)")
    p.add_argument("--variant", default=Variant.THESIS.value,
                   help="linear model: 'thesis' (zdot = w, no BG moment, as the thesis) or 'full' (adds "
                        "-u_a theta to zdot and the BG restoring moment) (default thesis)")
    p.add_argument("--c1", type=float, default=C_NOMINAL,
                   help=f"nominal stern-plane control weight for the table (default {C_NOMINAL:g})")
    p.add_argument("--c2", type=float, default=C_NOMINAL,
                   help=f"nominal bow-plane control weight for the table (default {C_NOMINAL:g})")
    p.add_argument("--t-final", type=float, default=T_FINAL,
                   help=f"length of the backward Riccati integration in s (default {T_FINAL:g})")
    p.add_argument("--fmi3-start-values", metavar="FILE", type=Path,
                   help="also write the table as the FMI 3.0 controller's gain_table start value: FF as the "
                        "firmware uses it, row-major, space-separated, the form fmpy takes for an array "
                        "(fmpy simulate fmus/fmi3/Controller8080.fmu --start-values gain_table \"$(cat FILE)\")")
    p.add_argument("--plot", metavar="DIR",
                   help="also write F(I,J) vs time PNGs at u_a = 5.07 and 25.35 ft/s (w1 = 1, w2 = 3000)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        vehicle = load_vehicle(args.vehicle)
        variant = Variant.parse(args.variant)
        table = gain_table(vehicle, variant, c1=args.c1, c2=args.c2, t_final=args.t_final)
        path = table.write_json(args.out)
        print(f"wrote {path}: FF{list(table.ff.shape)} for {vehicle.name}, {variant.value} model, "
              f"c1 = {table.c1:g}, c2 = {table.c2:g} "
              f"(ARE {table.timings['are_s']:.2f} s, Riccati integration {table.timings['riccati_s']:.2f} s)")
        if args.fmi3_start_values:
            print(f"wrote {write_fmi3_start_values(table, args.fmi3_start_values)}: gain_table start value "
                  f"({table.ff.size} numbers) for fmus/fmi3/Controller8080.fmu")
        i1, i2 = weight_indices(1.0, 3000.0, table.schedule)
        print("settle time (1 %, w1 = 1, w2 = 3000) per speed:")
        for u, ts in zip(table.schedule.speeds_ftps, table.settle_times[:, i1 - 1, i2 - 1]):
            txt = f"{ts:6.1f} s" if math.isfinite(ts) else f"> {table.t_final:g} s"
            print(f"  u_a = {u:7.3f} ft/s ({u / SPEED_STEP_FTPS:4.1f} kn): {txt}")
        if args.plot:
            for p in plot_histories(vehicle, variant, args.plot, c1=args.c1, c2=args.c2, t_final=args.t_final):
                print(f"wrote {p}")
    except ProjectError as exc:
        print(f"gains: error: {exc}", file=sys.stderr)
        return 2
    return 0


def write_fmi3_start_values(table, path: Path) -> Path:
    """`path`: the FMI 3.0 controller's gain_table (the gains the firmware multiplies the measured signals by,
    GainTable.measured_gains) as fmpy reads an array start value from text: numbers split at white space,
    row-major; each printed so that it reads back as the same double."""
    text = " ".join(repr(float(x)) for x in table.measured_gains().reshape(-1)) + "\n"
    try:
        return atomic_write(path, text)
    except OSError as exc:
        raise ProjectError(f"--fmi3-start-values {path}: cannot write there: {exc}") from None


if __name__ == "__main__":
    sys.exit(main())
