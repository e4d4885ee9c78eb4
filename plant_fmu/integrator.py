"""Fixed-step integration of the plant over one communication step: actuators exactly, body by RK4.

Within a communication step the orders and the command speed are constant (FMI co-simulation inputs are
held). The step is cut into n = ceil(step / h) equal substeps (h = the `integration_step` parameter); in
each substep the surfaces move exactly (piecewise linear, plant_fmu.actuators) and the 12 body states
advance by the classical fourth-order Runge-Kutta method with the surface positions evaluated at the RK
stage times. The stores of variable weight (plant_fmu.ballast) move the same way: linearly over a
substep, split where one fills or empties, their weight evaluated at the stage times; a jammed surface
stays where it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fmu_common.errors import InputError
from plant_fmu.actuators import SurfaceMotion, plan_motion
from plant_fmu.ballast import N_STORES, Ballast, Orders
from plant_fmu.dynamics import N_STATES, PlantModel, derivatives

# s: the longest communication step. The orders are held for a whole step, so a step of more than an hour
# of boat time (the bundled runs last 400 s, the longest test 1500 s) is no closed loop at all; the bound
# also keeps a mistyped step (1e9 s: days of CPU) from starting.
MAX_STEP = 3600.0
# RK4 substeps one doStep may take: at about 50 us each (measured 47 us) 5 s of CPU, so a
# master gets control back within seconds. Each substep is at most 4 RK4 steps (split where one of the 3
# surfaces comes to rest).
MAX_SUBSTEPS = 100_000
# the ballast system told nothing: pumps stopped, no flooding, no blow
NO_ORDERS = Orders()


@dataclass(frozen=True)
class ActuatorSettings:
    """Actuator data in SI: rates (rad/s) of stern plane, bow plane and rudder; limit (rad) or None."""

    rates: tuple[float, float, float]
    dead_zone: float
    limit: float | None


@dataclass
class PlantState:
    """Everything that evolves: 12 body states, 3 surface positions (rad) and the ballast's stores (kg,
    plant_fmu.ballast.STORE_NAMES)."""

    body: list[float] = field(default_factory=lambda: [0.0] * N_STATES)
    surfaces: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    stores: list[float] = field(default_factory=lambda: [0.0] * N_STORES)

    def copy(self) -> "PlantState":
        return PlantState(list(self.body), list(self.surfaces), list(self.stores))


def substeps(step: float, h: float) -> int:
    """Number of equal substeps no longer than h (a tiny tolerance avoids 1.0000000001 -> 2)."""
    return max(1, math.ceil(step / h - 1e-9))


def step_problem(step: float, h: float) -> str | None:
    """Why a communication step of `step` s with integration step `h` s is refused, or None."""
    if not (math.isfinite(step) and step > 0.0):
        return f"communication step {step!r} s must be finite and positive"
    if step > MAX_STEP:
        return (f"communication step {step!r} s is longer than the plant's maximum {MAX_STEP:g} s (the "
                f"orders are held for a whole step: a longer step is no closed loop)")
    n = substeps(step, h)
    if n > MAX_SUBSTEPS:
        return (f"communication step {step!r} s needs {n} RK4 substeps of integration_step = {h!r} s, more "
                f"than the {MAX_SUBSTEPS} one doStep may take (about 5 s of CPU); use shorter "
                f"communication steps or a larger integration_step")
    return None


def _rk4(x: list[float], t: float, dt: float, motions, command_speed: float, model: PlantModel,
         ballast: Ballast | None = None, stores=(), flows=None) -> list[float]:
    """One classical RK4 step of the body states, the surfaces moving as `motions` say and the ballast's
    `stores` as `flows` (None: they stay); their weight added only where it is not nil."""
    half = 0.5 * dt
    s_start = (motions[0].start, motions[1].start, motions[2].start, command_speed)
    s_mid = (motions[0].at(half), motions[1].at(half), motions[2].at(half), command_speed)
    s_end = (motions[0].at(dt), motions[1].at(dt), motions[2].at(dt), command_speed)
    if ballast is None:
        w_start = w_mid = w_end = None
    elif flows is None:
        w_start = w_mid = w_end = ballast.load(stores)
    else:
        w_start = ballast.load([f.start for f in flows])
        w_mid = ballast.load([f.at(half) for f in flows])
        w_end = ballast.load([f.at(dt) for f in flows])
    k1 = derivatives(t, x, s_start, model)
    if w_start is not None:
        k1 = ballast.add(w_start, x, k1)
    x2 = [x[i] + half * k1[i] for i in range(N_STATES)]
    k2 = derivatives(t + half, x2, s_mid, model)
    if w_mid is not None:
        k2 = ballast.add(w_mid, x2, k2)
    x3 = [x[i] + half * k2[i] for i in range(N_STATES)]
    k3 = derivatives(t + half, x3, s_mid, model)
    if w_mid is not None:
        k3 = ballast.add(w_mid, x3, k3)
    x4 = [x[i] + dt * k3[i] for i in range(N_STATES)]
    k4 = derivatives(t + dt, x4, s_end, model)
    if w_end is not None:
        k4 = ballast.add(w_end, x4, k4)
    sixth = dt / 6.0
    return [x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]) for i in range(N_STATES)]


def advance(state: PlantState, step: float, orders: tuple[float, float, float], command_speed: float,
            model: PlantModel, actuators: ActuatorSettings, h: float, t0: float = 0.0,
            ballast: Ballast | None = None, ballast_orders: Orders = NO_ORDERS,
            jammed: tuple[bool, bool, bool] = (False, False, False)) -> PlantState:
    """The state after `step` s from `state` with the given orders (rad) and command speed (m/s), the
    ballast system (None: the stores stay as they are and weigh nothing) told `ballast_orders`, and the
    surfaces `jammed` (stern plane, bow plane, rudder) held where they are.

    A substep in which a surface comes to rest, or a store fills or empties, is split at that instant, so
    every RK4 step sees smooth motion (a kink inside a step would cut RK4 to second order: measured 2.7e-5
    relative error at h = 0.1 s over 300 s instead of 1e-10).
    """
    problem = step_problem(step, h)
    if problem is not None:
        raise InputError(problem)
    n = substeps(step, h)
    dt = step / n
    x = list(state.body)
    surf = list(state.surfaces)
    stores = list(state.stores)
    for k in range(n):
        t = t0 + k * dt
        left = dt
        while left > 0.0:
            motions = [SurfaceMotion(surf[i], 0.0, 0.0) if jammed[i] else
                       plan_motion(surf[i], orders[i], actuators.rates[i], actuators.dead_zone,
                                   actuators.limit, left) for i in range(3)]
            flows = None if ballast is None else ballast.plan(stores, ballast_orders, x[8], left)
            stops = [m.duration for m in (*motions, *(flows or ())) if 0.0 < m.duration < left]
            piece = min(stops) if stops and min(stops) > 1e-9 * dt else left
            x = _rk4(x, t, piece, motions, command_speed, model, ballast, stores, flows)
            surf = [m.at(piece) for m in motions]
            if flows is not None:
                stores = [f.at(piece) for f in flows]
            t += piece
            left = left - piece if piece < left else 0.0
    return PlantState(x, surf, stores)
