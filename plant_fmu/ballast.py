"""Variable weight: trim tanks, the auxiliary tank, flooding, the main ballast tanks and their blow.

One mechanism for everything that changes the boat's weight (docs/plant.md, "Variable weight"). Each store
of water is a weight at a fixed point of the body (the vehicle file's [ballast] section, plant_fmu.vehicle):
its deviation from the content the vehicle's mass includes (the trimmed level) is a weight g (m - m_trim) at
that point, which enters the equations of motion as the Gertler-Hagen weight terms do. Buoyancy does not
change: every tank is inside the displaced volume (the main ballast tanks are free-flooding: water blown out
is weight lost, which is the buoyancy gained). The initial out-of-trim condition is a weight at the centre
of buoyancy (initial_excess_weight) and a longitudinal couple (initial_excess_moment).

The stores (kg): the five waters of WATER_NAMES and the air left in the high-pressure banks. Over a
substep each moves linearly at a rate fixed at the substep's start, until a tank is full or empty or the
air runs out (the integrator splits the substep there, as at a surface's stop), so the RK4 stages see the
contents at their own times exactly, like the surfaces (plant_fmu.actuators). The blow's rate depends on
the sea pressure at the boat's depth and on the banks' pressure, both taken at the substep's start.

Blow model (ideal gas, isothermal at the air temperature): bank pressure p_b = m_air R T / V_bank; sea
pressure p_s = p_atm + rho g max(depth, 0) (the CG's depth: the tanks' own height is left out; the
hypothetical-sub's main ballast centroid 3.45 ft above the CG is 2.6 % of p_s at 100 ft, 1.0 % at 300 ft); water expelled at ṁ_w = blow_rate sqrt((p_b - p_s) / (p_full - p_atm)) while
p_b > p_s (an orifice law on the pressure difference across the blow valves and flood ports, rated at the
surface with full banks); the air that fills the expelled volume at sea pressure leaves the banks at
ṁ_air = ṁ_w p_s / (rho R T). The tanks vent at sea pressure through their flood ports (no vent valve: a
blown tank stays dry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from plant_fmu.actuators import SurfaceMotion
from plant_fmu.hull import inverse_mass_rows
from plant_fmu.terms import EQUATIONS
from plant_fmu.vehicle import Vehicle

# the stores' names (plant outputs, kg), in the state's order: five waters, then the banks' air
WATER_NAMES = ("forward_trim_tank", "after_trim_tank", "auxiliary_tank", "flooded_water", "main_ballast_water")
STORE_NAMES = WATER_NAMES + ("blow_air_remaining",)
N_STORES = len(STORE_NAMES)
FORWARD, AFTER, AUXILIARY, FLOODED, MAIN, AIR = range(N_STORES)

P_ATMOSPHERE = 101325.0   # Pa: the standard atmosphere at the sea surface
R_AIR = 287.05            # J/(kg K): the specific gas constant of dry air


@dataclass(frozen=True)
class Orders:
    """What the ballast system is told during a communication step: trim pump and auxiliary pump orders
    (fractions of the rated flows, -1 .. 1), the flooding rate (kg/s) and whether the blow valves are open."""

    trim_pump: float = 0.0
    ballast_pump: float = 0.0
    flooding_rate: float = 0.0
    blow: bool = False


@dataclass(frozen=True)
class Load:
    """The variable weight at one instant: total weight (N, positive down) and its first moments about
    the CG (N m): sum of w x, w y, w z over the weights (a couple adds to the x moment alone)."""

    weight: float
    sx: float
    sy: float
    sz: float

    def force(self, st: float, ct: float, sp: float, cp: float) -> list[float]:
        """(X, Y, Z, K, M, N) in body axes about the CG: weights along the earth's down direction
        (-st, ct sp, ct cp) at their points, r x F summed (the thesis's W and x_G, z_G terms)."""
        ctcp, ctsp = ct * cp, ct * sp
        return [-st * self.weight, ctsp * self.weight, ctcp * self.weight,
                ctcp * self.sy - ctsp * self.sz,
                -st * self.sz - ctcp * self.sx,
                ctsp * self.sx + st * self.sy]


class Ballast:
    """A vehicle's ballast system with the run's initial out-of-trim condition: built once per run."""

    def __init__(self, vehicle: Vehicle, initial_excess_weight: float = 0.0, initial_excess_moment: float = 0.0):
        data = vehicle.ballast
        self.g = vehicle.g
        self.xb, self.yb, self.zb = vehicle.r_b
        self.excess_weight0 = initial_excess_weight    # N at the CB
        self.excess_moment0 = initial_excess_moment    # N m, a couple, positive bow heavy
        # the vehicle's own out-of-trim: W at the CG, B at r_B
        self.own_weight = vehicle.weight - vehicle.buoyancy
        self.own_moment = -vehicle.weight * self.xb
        self.inverse_mass = inverse_mass_rows(vehicle)
        if data is None:   # no tanks: every store empty and fixed
            self.tanks = ()
            self.start = (0.0,) * N_STORES
            self.rates = (0.0, 0.0, 0.0)
            return
        self.tanks = data.tanks
        self.rates = (data.trim_pump_rate, data.auxiliary_pump_rate, data.blow_rate)
        rt = R_AIR * data.air_temperature
        self.bank_pressure_per_kg = rt / data.air_bank_volume            # Pa per kg of air in the banks
        self.rated_drive = data.air_bank_pressure - P_ATMOSPHERE          # Pa: full banks against the surface
        self.air_per_water_pascal = 1.0 / (vehicle.rho * rt)              # kg of air per kg of water per Pa
        self.sea_pressure_per_m = vehicle.rho * vehicle.g                 # Pa/m
        air = data.air_bank_pressure / self.bank_pressure_per_kg
        self.start = tuple(t.trimmed for t in data.tanks) + (air,)

    def initial_stores(self) -> list[float]:
        """The stores at the start: tanks at their trimmed level (main ballast full), banks charged."""
        return list(self.start)

    def plan(self, stores, orders: Orders, depth: float, dt: float) -> list[SurfaceMotion] | None:
        """How each store moves during `dt` s from `stores` (kg) at `depth` (m): linearly until a limit;
        None when none moves (the common case, so the integrator weighs the stores once)."""
        if not self.tanks or not (orders.trim_pump or orders.ballast_pump or orders.flooding_rate or orders.blow):
            return None
        trim_rate, aux_rate, blow_rate = self.rates
        cap = [t.capacity for t in self.tanks]
        flows = [SurfaceMotion(s, 0.0, 0.0) for s in stores]
        # trim pump: after -> forward at a positive order, forward -> after at a negative one
        flow = orders.trim_pump * trim_rate
        if flow > 0.0:
            time = min((cap[FORWARD] - stores[FORWARD]) / flow, stores[AFTER] / flow)
            if time > 0.0:
                d = min(time, dt)
                flows[FORWARD] = SurfaceMotion(stores[FORWARD], flow, d)
                flows[AFTER] = SurfaceMotion(stores[AFTER], -flow, d)
        elif flow < 0.0:
            time = min(stores[FORWARD] / -flow, (cap[AFTER] - stores[AFTER]) / -flow)
            if time > 0.0:
                d = min(time, dt)
                flows[FORWARD] = SurfaceMotion(stores[FORWARD], flow, d)
                flows[AFTER] = SurfaceMotion(stores[AFTER], -flow, d)
        # auxiliary pump: floods in from the sea at a positive order, pumps out at a negative one
        flow = orders.ballast_pump * aux_rate
        if flow > 0.0 and stores[AUXILIARY] < cap[AUXILIARY]:
            flows[AUXILIARY] = SurfaceMotion(stores[AUXILIARY], flow,
                                             min((cap[AUXILIARY] - stores[AUXILIARY]) / flow, dt))
        elif flow < 0.0 and stores[AUXILIARY] > 0.0:
            flows[AUXILIARY] = SurfaceMotion(stores[AUXILIARY], flow, min(stores[AUXILIARY] / -flow, dt))
        # flooding: up to the compartment's volume
        flow = orders.flooding_rate
        if flow > 0.0 and stores[FLOODED] < cap[FLOODED]:
            flows[FLOODED] = SurfaceMotion(stores[FLOODED], flow, min((cap[FLOODED] - stores[FLOODED]) / flow, dt))
        # the blow: while there is water to expel and the banks are above the sea's pressure
        if orders.blow and stores[MAIN] > 0.0 and stores[AIR] > 0.0:
            sea = P_ATMOSPHERE + self.sea_pressure_per_m * (depth if depth > 0.0 else 0.0)
            drive = stores[AIR] * self.bank_pressure_per_kg - sea
            if drive > 0.0:
                water = blow_rate * math.sqrt(drive / self.rated_drive)
                air = water * (sea * self.air_per_water_pascal)
                d = min(stores[MAIN] / water, stores[AIR] / air, dt)
                flows[MAIN] = SurfaceMotion(stores[MAIN], -water, d)
                flows[AIR] = SurfaceMotion(stores[AIR], -air, d)
        return flows if any(m.duration > 0.0 for m in flows) else None

    def load(self, stores) -> Load | None:
        """The variable weight of these stores (kg) and the initial condition, or None when it is nil (so
        a boat in trim computes exactly what it did before the ballast existed)."""
        weight = self.excess_weight0
        sx = self.excess_weight0 * self.xb + self.excess_moment0
        sy = self.excess_weight0 * self.yb
        sz = self.excess_weight0 * self.zb
        for tank, content in zip(self.tanks, stores):
            w = self.g * (content - tank.trimmed)
            weight += w
            sx += w * tank.x
            sy += w * tank.y
            sz += w * tank.z
        if weight == 0.0 and sx == 0.0 and sy == 0.0 and sz == 0.0:
            return None
        return Load(weight, sx, sy, sz)

    def add(self, load: Load, state, d: list[float]) -> list[float]:
        """d plus A^-1 times the load's generalised force at the state's attitude (the same A^-1 as the
        calm equations': the water's mass is not added to the inertia, docs/plant.md)."""
        phi, theta = state[9], state[10]
        force = dict(zip(EQUATIONS, load.force(math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi))))
        out = list(d)
        for i, row in enumerate(self.inverse_mass):
            total = 0.0   # a plain loop, as the C (sum() of floats is compensated from Python 3.12 on)
            for c, n in row:
                total += c * force[n]
            out[i] += total
        return out

    def excess(self, stores) -> tuple[float, float]:
        """(excess weight N, positive heavy; excess moment about the CB N m, positive bow heavy), level."""
        load = self.load(stores) or Load(0.0, 0.0, 0.0, 0.0)
        return (self.own_weight + load.weight,
                self.own_moment + (load.sx - self.xb * load.weight))
