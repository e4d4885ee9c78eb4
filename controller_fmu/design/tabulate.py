"""The whole gain table FF(IU, IW1, IW2, I, J) of a vehicle: the linear model per speed, all 450 Riccati
equations at once, and the settle times of the backward integration."""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import numpy as np

from controller_fmu.design.linear_model import check_controllable, lateral_model, linear_model
from controller_fmu.design.riccati import (C_NOMINAL, _solve_are, batched_are, batched_settle_times,
                                           closed_loop, gains_from_k, integration_step, weights)
from controller_fmu.gain_table import (SETTLE_TOLERANCE, T_FINAL, THESIS_SCHEDULE, GainsError, GainTable,
                                       HeadingTable, Schedule, Variant, positive)
from plant_fmu.vehicle import VEHICLE_DIR, Vehicle


def _vehicle_file(vehicle: Vehicle) -> tuple[str, str | None]:
    """How the table names its vehicle file (bundled: the file name, else the path) and its SHA-256."""
    path = Path(vehicle.path)
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        digest = None
    bundled = path.parent.resolve() == VEHICLE_DIR.resolve()
    return (path.name if bundled else str(path)), digest


def gain_table(vehicle: Vehicle, variant: Variant | str = Variant.THESIS, *, c1: float = C_NOMINAL,
               c2: float = C_NOMINAL, schedule: Schedule = THESIS_SCHEDULE, t_final: float = T_FINAL,
               integrate: bool = True) -> GainTable:
    """The whole table FF for a vehicle: ARE gains per (speed, w1, w2) and, if `integrate`, the settle
    times from the backward Riccati integration (all entries integrated together)."""
    variant = Variant.parse(variant)
    t_final = positive("t_final", t_final, "s")
    _, s = weights(schedule.w1[0], schedule.w2[0], c1, c2)  # checks c1, c2 before any work
    s_inv = np.linalg.inv(s)
    ns, n1, n2 = schedule.shape
    gs, bs = zip(*(linear_model(vehicle, u, variant) for u in schedule.speeds_ftps))
    gs, bs = np.array(gs), np.array(bs)

    t0 = time.perf_counter()
    for iu, u in enumerate(schedule.speeds_ftps):
        check_controllable(gs[iu], bs[iu], f"vehicle {vehicle.name!r}, {variant.value} model, u_a = {u} ft/s")
    reps = n1 * n2
    g_all = np.repeat(gs, reps, axis=0)   # entry m = (iu * n1 + i1) * n2 + i2
    b_all = np.repeat(bs, reps, axis=0)
    r_all = b_all @ s_inv @ np.swapaxes(b_all, 1, 2)
    w1s, w2s = np.meshgrid(schedule.w1, schedule.w2, indexing="ij")
    q_all = np.zeros((ns * reps, 4, 4))
    q_all[:, 0, 0] = np.tile(w1s.ravel(), ns)
    q_all[:, 2, 2] = np.tile(w2s.ravel(), ns)

    def describe(m):
        iu, rest = divmod(int(m), reps)
        i1, i2 = divmod(rest, n2)
        return (f"vehicle {vehicle.name!r}, {variant.value} model, u_a = {schedule.speeds_ftps[iu]} ft/s, "
                f"w1 = {schedule.w1[i1]}, w2 = {schedule.w2[i2]}")

    k_all = batched_are(g_all, b_all, q_all, r_all, s, describe)
    ff = gains_from_k(k_all, b_all).reshape(ns, n1, n2, 4, 2)
    acl = closed_loop(gs[:, None, None], bs[:, None, None], ff, c1, c2)
    worst = np.max(np.linalg.eigvals(acl).real, axis=-1)
    if not np.all(worst < 0.0):
        iu, i1, i2 = np.argwhere(~(worst < 0.0))[0]
        raise GainsError(f"vehicle {vehicle.name!r}, u_a = {schedule.speeds_ftps[iu]} ft/s, "
                         f"w1 = {schedule.w1[i1]}, w2 = {schedule.w2[i2]}: closed loop not stable "
                         f"(largest real part {worst[iu, i1, i2]:.3e} 1/s)")
    t_are = time.perf_counter() - t0

    settle = end_diff = step = None
    t_ric = 0.0
    if integrate:
        t0 = time.perf_counter()
        f_ss = ff.reshape(-1, 4, 2)
        acl = closed_loop(g_all, b_all, f_ss, c1, c2)
        step, n = integration_step(t_final, np.concatenate([gs, acl]))
        settle, f_end = batched_settle_times(g_all, b_all, q_all, r_all, f_ss, step, n, SETTLE_TOLERANCE)
        end_diff = np.max(np.abs(f_end - f_ss) / np.abs(f_ss), axis=(1, 2)).reshape(ns, n1, n2)
        settle = settle.reshape(ns, n1, n2)
        t_ric = time.perf_counter() - t0

    name, digest = _vehicle_file(vehicle)
    return GainTable(ff=ff, k=k_all.reshape(ns, n1, n2, 4, 4), schedule=schedule, variant=variant,
                     vehicle_name=vehicle.name, vehicle_file=name, vehicle_sha256=digest, c1=float(c1),
                     c2=float(c2), g=gs, b=bs, settle_times=settle, end_rel_diff=end_diff, t_final=t_final,
                     step=step, timings={"are_s": t_are, "riccati_s": t_ric})


# The heading autopilot's design weights (docs/gains.md section 8): Q = diag(0, W_R, W_PSI), S = C_R. W_PSI sets
# F(psi) / c_r = sqrt(W_PSI / C_R) = 2 rad of rudder per rad of heading error at every speed, so the error
# limit (channels.HEADING_LIMIT_COUNTS, 15 deg) orders 30 deg of rudder, inside the 36 deg stop; chosen from
# linear runs of the 90 deg turn with the rudder's 5 deg/s rate (W_PSI = 10: 131 s to +-1 deg at 15 kn,
# 40: 92 s, 100: 74 s but 36 deg on the stop).
HEADING_W_R = 0.0          # (s/rad)^2: no weight on the yaw rate itself
HEADING_W_PSI = 40.0       # 1/rad^2
HEADING_C_R = C_NOMINAL    # the rudder's control weight, fixed (no operator input)


def heading_table(vehicle: Vehicle, *, w_r: float = HEADING_W_R, w_psi: float = HEADING_W_PSI,
                  c_r: float = HEADING_C_R, speeds_ftps=THESIS_SCHEDULE.speeds_ftps) -> HeadingTable:
    """The heading autopilot's gains per speed: the LQR F = -K B of the lateral model (v, r, psi; rudder),
    and the closed-loop poles of the law as applied (F(v) left out: the firmware does not measure v).
    GainsError if a speed's model is not controllable or the applied law is not stable there."""
    w_psi = positive("w_psi", w_psi, "1/rad^2")
    c_r = positive("c_r", c_r)
    if not (w_r >= 0.0 and np.isfinite(w_r)):
        raise GainsError(f"w_r = {w_r!r} must be >= 0 and finite")
    q, s = np.diag([0.0, float(w_r), w_psi]), np.array([[c_r]])
    ff, gs, bs, poles = [], [], [], []
    for u in speeds_ftps:
        what = f"vehicle {vehicle.name!r}, lateral model, u_a = {u} ft/s"
        g, b = lateral_model(vehicle, u)
        check_controllable(g, b, what)
        f = gains_from_k(_solve_are(g, b, q, s, what), b)[:, 0]
        applied = np.array([0.0, f[1], f[2]])
        lam = np.linalg.eigvals(g + np.outer(b[:, 0], applied) / c_r)
        if not np.max(lam.real) < 0.0:
            raise GainsError(f"{what}: the heading law without the sway term is not stable (largest real part "
                             f"{np.max(lam.real):.3e} 1/s)")
        ff.append(f)
        gs.append(g)
        bs.append(b)
        poles.append(np.sort_complex(lam))
    name, digest = _vehicle_file(vehicle)
    return HeadingTable(ff=np.array(ff), speeds_ftps=tuple(speeds_ftps), w_r=float(w_r), w_psi=w_psi, c_r=c_r,
                        vehicle_name=vehicle.name, vehicle_file=name, vehicle_sha256=digest, g=np.array(gs),
                        b=np.array(bs), poles=np.array(poles))
