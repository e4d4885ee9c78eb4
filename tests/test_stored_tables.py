"""The stored gain tables (controller_fmu/design/stored_tables.py): what the design computes on this machine
agrees within the derived tolerance, rounds to the very fp24 ROM words, and so under other BLAS kernels."""

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from controller_fmu import channels as ch
from controller_fmu.build import roms
from controller_fmu.design import kalman, stored_tables
from controller_fmu.design.stored_tables import TOLERANCE, computed_table, movement, stored_table
from controller_fmu.design.tabulate import gain_table
from controller_fmu.gain_table import GainsError, Variant
from plant_fmu.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parent.parent
TABLES = [(v, variant) for v in stored_tables.VEHICLES for variant in Variant]
OTHER_KERNELS = ("Prescott", "Sandybridge", "Atom")   # OpenBLAS kernels that gave other LAPACK bits here


@pytest.mark.parametrize("vehicle, variant", TABLES)
def test_the_regenerated_table_is_within_the_tolerance_of_the_stored_one(vehicle, variant):
    table, stored = computed_table(vehicle, variant), stored_table(vehicle, variant)
    assert stored_tables.described_alike(table, stored)
    assert movement(table, stored) <= TOLERANCE


@pytest.mark.parametrize("variant", list(ch.GainVariant))
def test_the_regenerated_rom_table_rounds_to_the_stored_tables_fp24_words(variant):
    regenerated = computed_table(roms.VEHICLE, roms._VARIANT[variant])
    assert roms.table_blob(regenerated) == roms.table_blob(roms.table_for(variant))


def _kernel_report() -> dict:
    """What must not move with the BLAS kernel: the ROM tables' fp24 words and movement, Kalman's ROM constants."""
    out = {"kalman": {k: [x.hex() for x in v] for k, v in kalman.rom_constants().items()}}
    for variant in ch.GainVariant:
        table = computed_table(roms.VEHICLE, roms._VARIANT[variant])
        out[variant.value] = {"blob": roms.table_blob(table).hex(),
                              "movement": movement(table, roms.table_for(variant))}
    return out


@pytest.mark.parametrize("kernel", OTHER_KERNELS)
def test_under_another_blas_kernel_the_rom_words_and_kalman_constants_are_the_same(kernel):
    code = "import json; from tests.test_stored_tables import _kernel_report; print(json.dumps(_kernel_report()))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                          env=dict(os.environ, OPENBLAS_CORETYPE=kernel))
    assert done.returncode == 0, done.stderr
    there = json.loads(done.stdout)
    assert there["kalman"] == {k: [x.hex() for x in v] for k, v in kalman.rom_constants().items()}
    for variant in ch.GainVariant:
        assert there[variant.value]["movement"] <= TOLERANCE
        assert bytes.fromhex(there[variant.value]["blob"]) == roms.table_blob(roms.table_for(variant))


def test_the_kalman_rom_constants_are_the_dares_to_the_last_fp24_bit():
    from controller_fmu import fp24
    (az, bz), (at, bt) = kalman.DEPTH.gains(), kalman.PITCH.gains()
    dare = [az - 1.0, bz, at - 1.0, bt]
    rom = kalman.rom_constants()
    assert [fp24.from_float(x) for x in rom["KGZ"] + rom["KGT"]] == [fp24.from_float(x) for x in dare]


def test_a_change_that_matters_is_beyond_the_tolerance():
    stored = stored_table(roms.VEHICLE, Variant.THESIS)
    nudged = stored.ff.copy()
    nudged[14, 2, 2, 3, 0] *= 1.0 + 1e-9     # one entry, below the smallest fp24 rounding margin (3.6e-9)
    assert movement(dataclasses.replace(stored, ff=nudged), stored) > TOLERANCE
    other_c = gain_table(load_vehicle(roms.VEHICLE), Variant.THESIS, c1=10.0001, integrate=False)
    assert movement(other_c, stored) > 100 * TOLERANCE


def test_a_table_made_from_another_vehicle_file_is_refused_with_the_command_that_remakes_it(tmp_path):
    data = json.loads(stored_tables.table_path(roms.VEHICLE, Variant.FULL).read_text())
    data["vehicle"]["sha256"] = "0" * 64
    stale = stored_tables.table_path(roms.VEHICLE, Variant.FULL, tmp_path)
    stale.write_text(json.dumps(data))
    with pytest.raises(GainsError, match=rf"{stale}: made from another hypothetical-sub.toml .*"
                                         r"python -m controller_fmu.design.stored_tables --write"):
        stored_table(roms.VEHICLE, Variant.FULL, tmp_path)


def test_the_command_reports_every_table_within_the_tolerance():
    done = subprocess.run([sys.executable, "-m", "controller_fmu.design.stored_tables"], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.count(f"(tolerance {TOLERANCE:g})") == len(TABLES), done.stdout


def test_the_fp24_margin_is_the_distance_from_the_boundary_where_the_fp24_word_changes():
    from controller_fmu import fp24
    boundary = 32768.5 / 65536.0                  # mantissa exactly half-way between two fp24 words
    assert stored_tables.fp24_margin([boundary]) == 0.0
    below, above = (math.nextafter(boundary, x) for x in (0.0, 1.0))
    assert fp24.from_float(below) != fp24.from_float(above)
    assert stored_tables.fp24_margin([0.5, -0.75, 0.0]) == 0.5 / 49152.0   # 0.75: mantissa 49152


def test_an_unknown_option_is_one_line_and_exit_2():
    done = subprocess.run([sys.executable, "-m", "controller_fmu.design.stored_tables", "--rewrite"],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert (done.returncode, done.stdout) == (2, "")
    assert done.stderr == ("python -m controller_fmu.design.stored_tables: error: unrecognized arguments: "
                           "--rewrite\n")
