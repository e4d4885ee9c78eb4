"""The trim loop's constants (firmware trim.asm), from the vehicle file's plane coefficients: plain floats, no
LAPACK, so the ROM is the same on every machine.

The planes' steady load is split into what the auxiliary tank can take (their heave force) and what the trim
pump can take (their pitch moment), each written as an equivalent plane angle in D/A counts:

    L = (Z'ds ds + Z'db db) / (Z'ds + Z'db)     = d for ds = db = d; + = the planes lift (the boat is heavy)
    M = (M'ds ds + M'db db) / (M'db - M'ds)     = d for db = -ds = d; + = the planes pitch bow up (bow heavy)

Both are low-passed with T_f (mL <- mL + a (L - mL), a = h / T_f) so the pumps see the planes' mean, not
their motion in the depth loop, and the pump orders are K_IU sign(m) max(|m| - DB, 0) (K_IU < 0: lifting
planes pump water out of the auxiliary tank, bow-up planes move water aft): full flow at DB + FULL_FLOW_DEG
at REFERENCE_IU (15 kn), K_IU scaled with (IU / REFERENCE_IU)^2 as the planes' lift per degree, so that a
given load makes the same pump order at every speed and the loop's time constant does not change with it.
Why these numbers (the time-scale separation from the depth loop): docs/controller.md "Trim loop".
"""

from __future__ import annotations

import math

from controller_fmu import channels as ch
from fmu_common import thesis
from plant_fmu.vehicle import Vehicle

FILTER_TIME_S = 50.0         # s: T_f, the low-pass of the plane load (10x the depth loop's slowest time
                             # constant at 15 kn, 3.4x at 5 kn: docs/controller.md "Trim loop")
# hypothetical-sub's planes lift 99,000 lb per degree at 15 kn: a load is a small plane angle
DEAD_BAND_DEG = 0.1          # deg: 10,000 lb at 15 kn left to the planes, so the pumps do not hunt
# full flow at 0.25 deg: with the vehicle file's 50 kg/s auxiliary and 20 kg/s trim pumps the tank loops'
# time constants are 225 s and 341 s (1.0 deg made them 900 s and 1362 s: the load was not off in 20 min)
FULL_FLOW_DEG = 0.25         # deg beyond the dead band for the full pump flow (at 15 kn)
REFERENCE_IU = 15           # kn (the table's IU): the speed FULL_FLOW_DEG is meant at
DESIGN_PERIOD = thesis.SAMPLE_PERIOD


def split(vehicle: Vehicle) -> tuple[tuple[float, float], tuple[float, float]]:
    """((CL_s, CL_b), (CM_s, CM_b)): the force and moment parts of (ds, db) as equivalent plane angles."""
    p = vehicle.prime
    zs, zb, ms, mb = p("Zds"), p("Zdb"), p("Mds"), p("Mdb")
    if not (zs + zb) or not (mb - ms):
        raise ValueError(f"vehicle {vehicle.name!r}: Z'ds + Z'db or M'db - M'ds is 0: the planes cannot "
                         "split force and moment")
    return (zs / (zs + zb), zb / (zs + zb)), (ms / (mb - ms), mb / (mb - ms))


def pump_gains() -> list[float]:
    """K_IU for IU = 1..18: pump D/A counts per D/A count of the filtered plane load beyond the dead band
    (negative)."""
    k = -(ch.DAC_LSB / math.radians(FULL_FLOW_DEG)) / ch.PUMP_LSB
    return [k * (iu / REFERENCE_IU) ** 2 for iu in range(ch.IU_MIN, ch.IU_MAX + 1)]


def rom_constants(vehicle: Vehicle, h: float = DESIGN_PERIOD) -> dict[str, list[float]]:
    """trim.asm's constants, label -> values (rounded to fp24 by the ROM build)."""
    (ls, lb), (ms, mb) = split(vehicle)
    return {"TCL": [ls, lb], "TCM": [ms, mb], "TALPHA": [h / FILTER_TIME_S],
            "TDEAD": [math.radians(DEAD_BAND_DEG) / ch.DAC_LSB], "TKIU": pump_gains()}
