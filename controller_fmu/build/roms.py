"""Build the controller ROMs: generated equates and tables + controller.asm + fp24.asm -> one image per gain variant.

Sources, in assembly order:
  controller_equ.asm     generated from controller_fmu.channels (ports, scales' integer limits, flags)
  controller.asm         the firmware (hand-written)
  fp24.asm               the floating-point library
  heading.asm, trim.asm  the heading autopilot and the trim loop (switch bits 1 and 2)
  (kalman.asm)           the Kalman ROMs only
  controller_tables.asm  generated: derivative weights and constants (the heading gains by IU from the
                         stored heading table, the trim loop's from design/trim.py); then, appended as a
                         blob at GAINS, the gain table (18 x 5 x 5 rows of 8 fp24 gains, 10,800 bytes)
                         from the stored table (design/stored_tables.py)

ROM gain layout: row n = (IU-1)*25 + (IW1-1)*5 + (IW2-1) at GAINS + 24 n holds G(1,1) G(2,1) G(3,1) G(4,1)
G(1,2) .. G(4,2), with G(I,J) = F(I,J) * LSB_I * 2^10 / DAC_LSB (F in the thesis units rad/ft, rad/(ft/s),
rad/rad, rad/(rad/s); LSB_I the A/D count of y_I in the same units; 2^10 = 1 / WEIGHT_LSB), so that
D/A counts = sum_I G(I,J) Y_I / (c_J in counts).

CLI: python -m controller_fmu.build.roms --out DIR -- the ROMs the FMU bundles, bit for bit, with the
listing (T-states) and symbol map of the code; exit 2 with one line if the output folder cannot be written.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.design import kalman, trim
from controller_fmu.design.stored_tables import stored_heading_table, stored_table, table_path
from controller_fmu.gain_table import GainsError, GainTable, HeadingTable, Variant
from controller_fmu.build.toolchain import AssemblyResult, ToolchainError, assemble
from fmu_common import thesis
from fmu_common.files import atomic_write
from fmu_common.units import FT
from plant_fmu.vehicle import load_vehicle

FIRMWARE = Path(__file__).resolve().parents[1] / "firmware"
VEHICLE = "hypothetical-sub"
ROM_LIMIT = 0x4000           # ROM ends at 3FFFH (memory map)
GAIN_ROWS = 18 * 5 * 5       # IU x IW1 x IW2

_VARIANT = {ch.GainVariant.THESIS: Variant.THESIS, ch.GainVariant.FULL: Variant.FULL}

# LSB of each state y_I in the gain table's units, per A/D count (rates: per count per second).
STATE_LSB = (ch.DEPTH_LSB / FT, ch.DEPTH_LSB / FT, ch.PITCH_LSB, ch.PITCH_LSB)


@functools.lru_cache(maxsize=None)
def table_for(variant: ch.GainVariant) -> GainTable:
    """The float64 gain table a ROM is built from (thesis program GAIN, bundled vehicle): the stored one,
    not computed here, so no LAPACK runs at build time (design/stored_tables.py says why)."""
    return stored_table(VEHICLE, _VARIANT[variant])


def table_json(variant: ch.GainVariant) -> bytes:
    """resources/gains_<variant>.json: the stored table's file as it is."""
    table_for(variant)                      # checks it was made from the bundled vehicle file
    return table_path(VEHICLE, _VARIANT[variant]).read_bytes()


def rom_gains(table: GainTable) -> np.ndarray:
    """float64 G[iu, iw1, iw2, J, I] (0-based) = F(I,J) * LSB_I / (WEIGHT_LSB * DAC_LSB), before rounding."""
    lsb = np.array(STATE_LSB)
    scaled = table.measured_gains() * lsb[None, None, None, :, None] / (ch.WEIGHT_LSB * ch.DAC_LSB)   # [.., I, J]
    return np.ascontiguousarray(np.swapaxes(scaled, 3, 4))                               # [.., J, I]


def heading_rom_gains(table: HeadingTable) -> np.ndarray:
    """float64 [iu, (G_psi, G_r)] of the heading law (heading.asm): G = F / c_r * HEADING_LSB / DAC_LSB, so
    rudder D/A counts = G_psi E + G_r R with E in heading counts and R in counts/s; F(v) is not applied."""
    scale = ch.HEADING_LSB / (table.c_r * ch.DAC_LSB)
    return np.stack([table.ff[:, 2] * scale, table.ff[:, 1] * scale], axis=1)


def _db(label: str, values: list[float], comment: str) -> list[str]:
    lines = [f"; {comment}", f"{label}:"]
    for start in range(0, len(values), 4):
        chunk = values[start:start + 4]
        items = ", ".join(", ".join(f"{b:03X}H" for b in fp24.from_float(v)) for v in chunk)
        lines.append(f"        DB      {items}")
    return lines


# controller.asm's RATE hard-codes these weights (Horner's rule over their bits); DWTS keeps them in the ROM.
FIRMWARE_DERIVATIVE_WEIGHTS = (26, -27, -40, -13, 54)


def tables_source(estimator: ch.RateEstimator = ch.RateEstimator.LSQ5, gain_table: bool = True) -> str:
    """controller_tables.asm: the constants (the gains follow as a blob); the Kalman ROM adds its gains.
    gain_table=False (the computed-gains ROM, gain_computer_rom.py): GAINS ends the constants and no GEND,
    as no table follows."""
    if tuple(ch.DERIVATIVE_WEIGHTS) != FIRMWARE_DERIVATIVE_WEIGHTS:
        raise RuntimeError(f"channels.DERIVATIVE_WEIGHTS {ch.DERIVATIVE_WEIGHTS} differ from the weights "
                           f"controller.asm's RATE hard-codes {FIRMWARE_DERIVATIVE_WEIGHTS}")
    weights = ", ".join(str(w) for w in ch.DERIVATIVE_WEIGHTS)
    lines = ["; generated by controller_fmu/build/roms.py - do not edit",
             "; 5-point least-squares quadratic derivative at the newest sample, times 70 h",
             f"DWTS:   DB      {weights}"]
    lines += _db("DEFK", [ch.rate_scale(thesis.SAMPLE_PERIOD)], f"K = 1/(70 h) for h = {thesis.SAMPLE_PERIOD} s (1/s)")
    heading = heading_rom_gains(stored_heading_table(VEHICLE))
    lines += _db("HGAINS", [float(v) for v in heading.reshape(-1)],
                 f"heading law (heading.asm): per IU 1..{len(heading)} G_psi, G_r (rudder counts per count, "
                 "per count/s)")
    for label, values in trim.rom_constants(load_vehicle(VEHICLE)).items():
        lines += _db(label, values, f"trim loop (design/trim.py): {label}")
    if estimator is ch.RateEstimator.KALMAN:
        for label, values in kalman.rom_constants().items():
            lines += _db(label, values, f"Kalman filter (design/kalman.py): {label}")
    if not gain_table:
        # step 4 still assembles LXI D,GAINS (its row is not used): GAINS stays where the table would start
        return "\n".join(lines + ["; no gain table in this ROM: gain_window.asm follows", "GAINS:"]) + "\n"
    # The gain table goes in as a blob (table_blob): assembling 10,800 DB bytes takes seconds.
    lines += ["; GAINS follows as a blob appended by roms.rom_image",
              "GAINS:",
              f"GEND    EQU     GAINS+{3 * 8 * GAIN_ROWS}"]
    return "\n".join(lines) + "\n"


def table_blob(table: GainTable) -> bytes:
    """GAINS: 450 rows of 8 fp24 gains, 10,800 bytes."""
    gains = b"".join(fp24.from_float(float(v)) for v in rom_gains(table).reshape(-1))
    if len(gains) != 3 * 8 * GAIN_ROWS:
        raise ValueError(f"gain table of shape {table.ff.shape} does not give {GAIN_ROWS} rows")
    return gains


def assemble_code(out_dir: Path, estimator: ch.RateEstimator = ch.RateEstimator.LSQ5) -> AssemblyResult:
    """Assemble the code and constants (the same for every gain variant) into out_dir/controller.* (the
    5-point derivative) or out_dir/controller_kalman.* (with kalman.asm)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    kal = estimator is ch.RateEstimator.KALMAN
    stem = "controller_kalman" if kal else "controller"
    equ = out_dir / "controller_equ.asm"
    tables = out_dir / f"{stem.replace('controller', 'controller_tables')}.asm"
    atomic_write(equ, ch.firmware_equates())
    atomic_write(tables, tables_source(estimator))
    extra = [FIRMWARE / "kalman.asm"] if kal else []
    result = assemble([equ, FIRMWARE / "controller.asm", FIRMWARE / "fp24.asm", FIRMWARE / "heading.asm",
                       FIRMWARE / "trim.asm", *extra, tables], out_dir,
                      name=stem)
    if result.symbols["GAINS"] != result.origin + len(result.image):
        raise RuntimeError(f"GAINS at {result.symbols['GAINS']:#06x} is not the end of the assembled image")
    return result


def rom_image(code: AssemblyResult, variant: ch.GainVariant) -> bytes:
    """The ROM for one gain variant: the assembled code with GAINS appended."""
    image = code.image + table_blob(table_for(variant))
    if code.symbols["GEND"] != code.origin + len(image):
        raise RuntimeError("the appended tables do not end at GEND")
    if len(image) > ROM_LIMIT:
        raise RuntimeError(f"ROM for {variant.value} is {len(image)} bytes, above the {ROM_LIMIT} bytes "
                           f"of ROM (0000H-3FFFH)")
    return image


def build_roms(out_dir: Path, estimator: ch.RateEstimator = ch.RateEstimator.LSQ5
               ) -> tuple[AssemblyResult, dict[ch.GainVariant, bytes]]:
    """Assemble once and make every variant's ROM for one rate estimator; writes channels.rom_name files."""
    code = assemble_code(out_dir, estimator)
    images = {}
    for variant in ch.GainVariant:
        images[variant] = rom_image(code, variant)
        atomic_write(Path(out_dir) / ch.rom_name(variant, estimator), images[variant])
    return code, images


def bundle() -> dict[str, bytes]:
    """The FMU's resources: per variant and rate estimator the ROM image, per variant the float64 gain
    table; per estimator the listing and symbol map (the variants differ only in the appended tables)."""
    files = {}
    with tempfile.TemporaryDirectory(prefix="controller-rom-") as tmp:
        for estimator in ch.RateEstimator:
            code, images = build_roms(Path(tmp), estimator)
            files[code.listing_path.name] = code.listing_path.read_bytes()
            files[code.symbols_path.name] = code.symbols_path.read_bytes()
            for variant, image in images.items():
                files[ch.rom_name(variant, estimator)] = image
        for variant in ch.GainVariant:
            files[f"gains_{variant.value}.json"] = table_json(variant)
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m controller_fmu.build.roms",
        description="Build the shipped Controller8080 ROMs, bit-identical to the ones inside the FMU: "
                    "controller_<variant>.bin, the listing with T-states and the symbol map of the code "
                    "(controller.lst, controller.sym.json), the code alone (controller.bin), the generated "
                    "sources (controller_equ.asm, controller_tables.asm) and the gain tables (gains_*.json).")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    args = parser.parse_args(argv)
    if args.out.exists() and not args.out.is_dir():
        print(f"roms: error: --out {args.out}: is a file, not a folder", file=sys.stderr)
        return 2
    try:
        built = [build_roms(args.out, estimator) for estimator in ch.RateEstimator]
        for variant in ch.GainVariant:
            atomic_write(args.out / f"gains_{variant.value}.json", table_json(variant))
    except (ToolchainError, GainsError) as exc:  # the shipped sources do not assemble: say where, in one line
        print(f"roms: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"roms: error: --out {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    for estimator, (code, images) in zip(ch.RateEstimator, built):
        for variant, image in images.items():
            print(f"{args.out / ch.rom_name(variant, estimator)}: {len(image)} bytes ({variant.value} gains, "
                  f"{estimator.value} rates)")
        print(f"{code.listing_path}: listing with T-states; {code.symbols_path}: symbols")
    print(json.dumps({k: f"{v:04X}H" for k, v in sorted(code.symbols.items())
                      if k in ("START", "PASS", "FADD", "GAINS", "GEND")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
