"""The hull's per-vehicle constants that both the calm equations (plant_fmu.equations) and the sea
(plant_fmu.wave_forces) use: the cross-flow strips and the rows of A^-1. Computed once per vehicle; every
back end multiplies these very numbers, so none of them computes them again (and all get the same bits).
"""

from __future__ import annotations

from plant_fmu.linear_solve import inverse
from plant_fmu.terms import EQUATIONS
from plant_fmu.vehicle import Vehicle

# m/s: a station whose local cross-flow speed is not above this has no drag (its direction is undefined
# at zero, and the drag per length vanishes with the speed anyway)
CROSS_FLOW_CUTOFF = 1e-9


def cross_flow_stations(vehicle: Vehicle) -> list[tuple[float, float, float]]:
    """Per cross-flow station (x, cy, cz): drag per station 1/2 rho Cdy h w and 1/2 rho Cdz b w with the
    trapezoidal weight w; empty for a vehicle without cross-flow data."""
    cf = vehicle.cross_flow
    if cf is None:
        return []
    return [(x, 0.5 * vehicle.rho * cf.Cdy * h * weight, 0.5 * vehicle.rho * cf.Cdz * b * weight)
            for x, b, h, weight in zip(cf.x, cf.breadth, cf.height, cf.trapezoid_weights())]


def inverse_mass_rows(vehicle: Vehicle) -> list[list[tuple[float, str]]]:
    """A^-1, inverted once per vehicle in plain floats (linear_solve.inverse, not LAPACK: the same bits on
    every machine): per acceleration its non-zero (entry, equation) pairs. Back ends multiply these numbers,
    so none of them solves A * DOT = Z again (and all get the same bits)."""
    return [[(c, n) for c, n in zip(row, EQUATIONS) if c != 0.0]
            for row in inverse(vehicle.mass_matrix().tolist())]
