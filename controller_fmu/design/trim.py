"""The trim loop's constants (firmware trim.asm), from the vehicle file's plane coefficients: plain floats, no
LAPACK, so the ROM is the same on every machine.

The planes' steady load is split into what the auxiliary tank can take (their heave force) and what the trim
pump can take (their pitch moment), each written as an equivalent plane angle in D/A counts:

    L = (Z'ds ds + Z'db db) / (Z'ds + Z'db)     = d for ds = db = d; + = the planes lift (the boat is heavy)
    M = (M'ds ds + M'db db) / (M'db - M'ds)     = d for db = -ds = d; + = the planes pitch bow up (bow heavy)

Both are low-passed with T_f (mL <- mL + a (L - mL), a = h / T_f) so the pumps see the planes' mean, not
their motion in the depth loop, and the pump orders are K sign(m) max(|m| - DB, 0) (K < 0: lifting planes
pump water out of the auxiliary tank, bow-up planes move water aft), full flow at DB + FULL_FLOW_DEG.
Why these numbers (the time-scale separation from the depth loop): docs/controller.md "Trim loop".
"""

from __future__ import annotations

import math

from controller_fmu import channels as ch
from fmu_common import thesis
from plant_fmu.vehicle import Vehicle

FILTER_TIME_S = 100.0        # s: T_f, the low-pass of the plane load
DEAD_BAND_DEG = 0.5          # deg: the planes' own dead zone (thesis PLGEN): below it the planes do not move
FULL_FLOW_DEG = 5.0          # deg beyond the dead band for the full pump flow
DESIGN_PERIOD = thesis.SAMPLE_PERIOD


def split(vehicle: Vehicle) -> tuple[tuple[float, float], tuple[float, float]]:
    """((CL_s, CL_b), (CM_s, CM_b)): the force and moment parts of (ds, db) as equivalent plane angles."""
    p = vehicle.prime
    zs, zb, ms, mb = p("Zds"), p("Zdb"), p("Mds"), p("Mdb")
    if not (zs + zb) or not (mb - ms):
        raise ValueError(f"vehicle {vehicle.name!r}: Z'ds + Z'db or M'db - M'ds is 0: the planes cannot "
                         "split force and moment")
    return (zs / (zs + zb), zb / (zs + zb)), (ms / (mb - ms), mb / (mb - ms))


def pump_gain() -> float:
    """K: pump D/A counts per D/A count of the filtered plane load beyond the dead band (negative)."""
    return -(ch.DAC_LSB / math.radians(FULL_FLOW_DEG)) / ch.PUMP_LSB


def rom_constants(vehicle: Vehicle, h: float = DESIGN_PERIOD) -> dict[str, list[float]]:
    """trim.asm's constants, label -> values (rounded to fp24 by the ROM build)."""
    (ls, lb), (ms, mb) = split(vehicle)
    k = pump_gain()
    return {"TCL": [ls, lb, k], "TCM": [ms, mb, k], "TALPHA": [h / FILTER_TIME_S],
            "TDEAD": [math.radians(DEAD_BAND_DEG) / ch.DAC_LSB]}
