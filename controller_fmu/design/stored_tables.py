"""The gain tables of the bundled vehicles, stored as data (controller_fmu/design/tables/): the ROM build
reads them and runs no LAPACK, so the same commit builds the same Controller8080.fmu on every machine.

Why stored: a table comes from eigen-decompositions and linear solves (numpy and scipy on OpenBLAS/LAPACK),
and OpenBLAS picks its kernels by CPU, so a table's last bits differ between machines (and between
OPENBLAS_CORETYPE values on one machine). docs/gains.md "Reproducibility" gives the measured movement, the
tolerance derived from it and why the fp24 ROM words cannot move.

    python -m controller_fmu.design.stored_tables           # regenerate, print each table's movement
    python -m controller_fmu.design.stored_tables --write   # rewrite the tables that moved beyond TOLERANCE

A stored table is the JSON `python -m controller_fmu.design.gains` writes, without the settle times (the ROM
needs the steady gains only); the FMU carries it as resources/gains_<variant>.json. The heading autopilot's
table (gain_table.HeadingTable, one gain set per speed) is stored beside them as <vehicle>_heading.json.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import sys
from pathlib import Path

import numpy as np

from controller_fmu.gain_table import GainsError, GainTable, HeadingTable, Variant
from fmu_common.errors import ProjectError

TABLES_DIR = Path(__file__).resolve().with_name("tables")
VEHICLES = ("hypothetical-sub", "healey-lienard-sdv")
REGENERATE = "python -m controller_fmu.design.stored_tables --write"

# A regenerated table agrees with the stored one if no entry moves by more than TOLERANCE times its scale:
# for F(I, J) the largest |F(I', J)| of its gain set and plane, for G and B the largest entry of the speed's
# matrix. Measured between OpenBLAS kernels: at most 2.7e-14 (docs/gains.md); the smallest distance of a ROM
# gain from an fp24 rounding boundary is 3.6e-9 of the gain.
TOLERANCE = 1e-11


def table_path(vehicle: str, variant: Variant, folder: Path = TABLES_DIR) -> Path:
    return Path(folder) / f"{vehicle}_{variant.value}.json"


def heading_table_path(vehicle: str, folder: Path = TABLES_DIR) -> Path:
    return Path(folder) / f"{vehicle}_heading.json"


def _vehicle_sha256(vehicle: str) -> str:
    from plant_fmu.vehicle import VEHICLE_DIR
    return hashlib.sha256((VEHICLE_DIR / f"{vehicle}.toml").read_bytes()).hexdigest()


def stored_table(vehicle: str, variant: Variant, folder: Path = TABLES_DIR) -> GainTable:
    """The stored table; GainsError if it was made from another version of the vehicle file."""
    path = table_path(vehicle, variant, folder)
    if not path.is_file():
        raise GainsError(f"{path}: no stored gain table; make it with {REGENERATE}")
    table = GainTable.from_json(path)
    if table.vehicle_sha256 != _vehicle_sha256(vehicle):
        raise GainsError(f"{path}: made from another {vehicle}.toml (sha256 {table.vehicle_sha256}); "
                         f"regenerate it with {REGENERATE}")
    return table


def stored_heading_table(vehicle: str, folder: Path = TABLES_DIR) -> HeadingTable:
    """The stored heading table; GainsError if it was made from another version of the vehicle file."""
    path = heading_table_path(vehicle, folder)
    if not path.is_file():
        raise GainsError(f"{path}: no stored heading gain table; make it with {REGENERATE}")
    table = HeadingTable.from_json(path)
    if table.vehicle_sha256 != _vehicle_sha256(vehicle):
        raise GainsError(f"{path}: made from another {vehicle}.toml (sha256 {table.vehicle_sha256}); "
                         f"regenerate it with {REGENERATE}")
    return table


def computed_heading_table(vehicle: str) -> HeadingTable:
    from controller_fmu.design.tabulate import heading_table
    from plant_fmu.vehicle import load_vehicle
    return heading_table(load_vehicle(vehicle))


def heading_movement(table: HeadingTable, reference: HeadingTable) -> float:
    """The largest difference of F, G, B between two heading tables, in units of the largest entry of each
    speed's F, G or B; inf if their shapes differ."""
    worst = 0.0
    for a, b in ((table.ff, reference.ff), (table.g, reference.g), (table.b, reference.b)):
        if a.shape != b.shape:
            return float("inf")
        axes = tuple(range(1, b.ndim))
        scale = np.max(np.abs(b), axis=axes, keepdims=True)
        worst = max(worst, float(np.max(np.abs(a - b) / scale)))
    return worst


def heading_alike(table: HeadingTable, reference: HeadingTable) -> bool:
    def rest(t):
        return {k: v for k, v in t.to_dict().items() if k not in ("ff", "G", "B", "poles_applied_law")}
    return rest(table) == rest(reference)


def computed_table(vehicle: str, variant: Variant) -> GainTable:
    """The table as the design computes it on this machine (LAPACK): what the stored one is made from."""
    from controller_fmu.design.tabulate import gain_table
    from plant_fmu.vehicle import load_vehicle
    return gain_table(load_vehicle(vehicle), variant, integrate=False)


def movement(table: GainTable, reference: GainTable) -> float:
    """The largest difference between the two tables' F, G and B, in units of each entry's scale (see
    TOLERANCE); inf if their shapes differ."""
    pairs = ((table.ff, reference.ff, (-2,)), (table.g, reference.g, (-2, -1)), (table.b, reference.b, (-2, -1)))
    worst = 0.0
    for a, b, axes in pairs:
        if a.shape != b.shape:
            return float("inf")
        scale = np.max(np.abs(b), axis=axes, keepdims=True)
        diff = np.abs(a - b)
        with np.errstate(divide="ignore", invalid="ignore"):   # a zero scale: any difference is infinite
            worst = max(worst, float(np.max(np.where(diff == 0.0, 0.0, diff / scale))))
    return worst


def entry_movement(table: GainTable, reference: GainTable) -> float:
    """The largest difference of an F entry relative to that entry (what its fp24 rounding sees)."""
    ref = reference.ff[reference.ff != 0.0]
    return float(np.max(np.abs(table.ff[reference.ff != 0.0] - ref) / np.abs(ref)))


def fp24_margin(values) -> float:
    """The smallest distance of any value from an fp24 rounding boundary, relative to the value: fp24 rounds
    the 16-bit mantissa half away from zero (fp24.from_float), so a value whose mantissa m * 2^16 lies this
    close to floor(m * 2^16) + 1/2 changes its fp24 word when it moves by more. Zeros are skipped."""
    worst = math.inf
    for v in values:
        if v != 0.0:
            m = math.frexp(abs(float(v)))[0] * 65536.0
            worst = min(worst, abs(m - (math.floor(m) + 0.5)) / m)
    return worst


def described_alike(table: GainTable, reference: GainTable) -> bool:
    """Everything but the numbers F, G, B is the same (vehicle file, schedule, weights, variant, format)."""
    def rest(t):
        return {k: v for k, v in t.to_dict().items() if k not in ("ff", "G", "B")}
    return rest(table) == rest(reference)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, as for every other bad input
        self.exit(2, f"{self.prog}: error: {message}\n")



def _compare(label, path, table, old, alike, movement, detail, write: bool, moved: list) -> None:
    """One table against its stored file (old, None: none): say how far apart (detail(table, old) when alike), write it
    with --write when it moved beyond TOLERANCE, else note the path in `moved`."""
    far = old is None or not alike(table, old) or movement(table, old) > TOLERANCE
    what = "no stored table" if old is None else "another design" if not alike(table, old) else detail(table, old)
    if far and write:
        table.write_json(path)
        what += f": wrote {path}"
    elif far:
        moved.append(path)
    print(f"{label}: {what}")

def main(argv: list[str] | None = None) -> int:
    parser = _Parser(prog="python -m controller_fmu.design.stored_tables", description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true",
                        help="rewrite each stored table that is missing, describes another design or moved "
                             f"beyond the tolerance ({TOLERANCE:g}); keep the others byte for byte")
    args = parser.parse_args(argv)
    from controller_fmu.build import roms      # the ROM's scaling, to show its fp24 margin (outside the FMU both)
    rom_vehicle = roms.VEHICLE
    moved = []
    try:
        for vehicle in VEHICLES:
            for variant in Variant:
                path = table_path(vehicle, variant)
                table = computed_table(vehicle, variant)
                old = GainTable.from_json(path) if path.is_file() else None
                _compare(f"{vehicle} {variant.value}", path, table, old, described_alike, movement,
                         lambda new, was: f"largest movement {movement(new, was):.2e} of the scale (tolerance "
                                          f"{TOLERANCE:g}), {entry_movement(new, was):.2e} of an entry",
                         args.write, moved)
                if vehicle == rom_vehicle:
                    print(f"  ROM gains: smallest distance from an fp24 rounding boundary "
                          f"{fp24_margin(roms.rom_gains(table).reshape(-1)):.2e} of the gain")
            path = heading_table_path(vehicle)
            heading = computed_heading_table(vehicle)
            old = HeadingTable.from_json(path) if path.is_file() else None
            _compare(f"{vehicle} heading", path, heading, old, heading_alike, heading_movement,
                     lambda new, was: f"largest movement {heading_movement(new, was):.2e} of the scale", args.write,
                     moved)
            if vehicle == rom_vehicle:
                print(f"  ROM heading gains: smallest distance from an fp24 rounding boundary "
                      f"{fp24_margin(roms.heading_rom_gains(heading).reshape(-1)):.2e} of the gain")
    except ProjectError as exc:
        print(f"stored_tables: error: {exc}", file=sys.stderr)
        return 2
    if moved:
        print(f"stored_tables: {len(moved)} table(s) differ beyond the tolerance; after checking why, "
              f"{REGENERATE}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
