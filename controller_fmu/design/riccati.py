"""The matrix Riccati equation of the thesis's tracking regulator (eq. 12): steady state and backward run.

Q = diag(w1, 0, w2, 0), S = diag(c1, c2), R = B S^-1 B^T; the gains are F = -K B (eq. 13). Two ways to the
steady state: scipy.linalg.solve_continuous_are for one case, and `batched_are` for the 450 cases of a table
at once (the Hamiltonian's stable subspace for a whole stack plus Newton steps: ~120x faster than 450
scipy calls; scipy takes over for any entry whose residual is not at round-off). The backward integration
from K(t_f) = 0 (fixed-step RK4, one case or a whole stack) gives the settle times and the plots.
Every function works in the thesis units of design.linear_model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from controller_fmu.design.linear_model import check_controllable
from controller_fmu.gain_table import SETTLE_TOLERANCE, T_FINAL, GainsError, positive
from fmu_common.thesis import NOMINAL_CONTROL_WEIGHT

C_NOMINAL = NOMINAL_CONTROL_WEIGHT  # c1 = c2 of the design (dimensionless), the middle of the operator's 8..12
_MAX_STEP = 0.2        # s, largest RK4 step of the backward integration


def weights(w1: float, w2: float, c1: float = C_NOMINAL, c2: float = C_NOMINAL
            ) -> tuple[np.ndarray, np.ndarray]:
    """Q = diag(w1, 0, w2, 0) and S = diag(c1, c2), checked (Q >= 0 with w1, w2 > 0; S positive definite)."""
    w1, w2 = positive("w1", w1), positive("w2", w2)
    try:
        c1 = positive("c1", c1)
        c2 = positive("c2", c2)
    except GainsError as exc:
        raise GainsError(f"{exc} (S = diag(c1, c2) must be positive definite)") from None
    return np.diag([w1, 0.0, w2, 0.0]), np.diag([c1, c2])


# ---------------------------------------------------------------------------------------- the steady state

def steady_riccati(g, b, w1, w2, c1=C_NOMINAL, c2=C_NOMINAL, what: str = "model") -> np.ndarray:
    """K of 0 = -KG - G^T K - Q + K B S^-1 B^T K (stabilising solution), symmetric 4x4."""
    q, s = weights(w1, w2, c1, c2)
    check_controllable(g, b, what)
    return _solve_are(g, b, q, s, what)


def _solve_are(g, b, q, s, what: str) -> np.ndarray:
    try:
        k = scipy.linalg.solve_continuous_are(g, b, q, s)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise GainsError(f"{what}: the algebraic Riccati equation has no stabilising solution ({exc})") from None
    k = 0.5 * (k + k.T)
    if not np.all(np.isfinite(k)):
        raise GainsError(f"{what}: the Riccati solution is not finite")
    return k


def gains_from_k(k: np.ndarray, b: np.ndarray) -> np.ndarray:
    """F = -K B (eq. 13), 4x2; works on stacks of matrices too."""
    return -(k @ b)


def steady_gains(g, b, w1, w2, c1=C_NOMINAL, c2=C_NOMINAL, what: str = "model") -> np.ndarray:
    """Steady-state F = -K B (4x2) for Q = diag(w1, 0, w2, 0), S = diag(c1, c2); delta = S^-1 F^T y."""
    k = steady_riccati(g, b, w1, w2, c1, c2, what)
    f = gains_from_k(k, b)
    acl = closed_loop(g, b, f, c1, c2)
    worst = float(np.max(np.linalg.eigvals(acl).real))
    if not worst < 0.0:
        raise GainsError(f"{what}: the closed loop is not stable (largest real part {worst:.3e} 1/s)")
    return f


def closed_loop(g, b, f, c1=C_NOMINAL, c2=C_NOMINAL) -> np.ndarray:
    """G + B S^-1 F^T: the closed-loop matrix of ydot = G y + B u with u = S^-1 F^T y."""
    return g + b @ np.diag([1.0 / c1, 1.0 / c2]) @ np.swapaxes(f, -1, -2)


def _are_residual(k, g, r, q):
    """|0 = KG + G^T K - K R K + Q| relative to the size of its terms, per matrix of a stack."""
    res = riccati_rhs(k, g, r, q)
    kg = np.abs(k @ g).max(axis=(-2, -1))
    size = 2.0 * kg + np.abs(k @ r @ k).max(axis=(-2, -1)) + np.abs(q).max(axis=(-2, -1))
    return np.abs(res).max(axis=(-2, -1)) / size


def batched_are(g, b, q, r, s, describe) -> np.ndarray:
    """Stabilising ARE solutions for stacks of (G, R = B S^-1 B^T, Q) at once.

    The stable invariant subspace [U1; U2] of the Hamiltonian [[G, -R], [-Q, -G^T]] gives K = U2 U1^-1
    (batched numpy eig: ~100x faster than one scipy call per entry), two Newton-Kleinman steps
    (A^T K' + K' A = -(Q + K R K), A = G - R K) polish it to round-off; an entry whose residual stays
    above 1e-10 is solved again by scipy.linalg.solve_continuous_are (`describe(m)` names entry m in its
    error). Tests compare every entry to scipy."""
    n = g.shape[-1]
    ham = np.block([[g, -r], [-q, -np.swapaxes(g, -1, -2)]])
    lam, vec = np.linalg.eig(ham)
    order = np.argsort(lam.real, axis=-1)
    split_ok = (np.take_along_axis(lam.real, order[:, n - 1:n], -1)[:, 0] < 0) & \
               (np.take_along_axis(lam.real, order[:, n:n + 1], -1)[:, 0] > 0)
    u = np.take_along_axis(vec, order[:, None, :n], axis=-1)
    with np.errstate(all="ignore"):
        k = np.where(split_ok[:, None, None],
                     np.real(u[:, n:] @ np.linalg.pinv(u[:, :n])), 0.0)
        eye = np.eye(n)
        for _ in range(2):
            at = np.swapaxes(g - r @ k, -1, -2)
            lyap = (np.einsum("mij,kl->mikjl", at, eye) + np.einsum("ij,mkl->mikjl", eye, at)).reshape(-1, n * n,
                                                                                                      n * n)
            rhs = -(q + k @ r @ k).reshape(-1, n * n)
            k = np.linalg.solve(lyap, rhs[..., None])[..., 0].reshape(-1, n, n)
            k = 0.5 * (k + np.swapaxes(k, -1, -2))
        bad = ~(split_ok & np.all(np.isfinite(k), axis=(-2, -1)) & (_are_residual(k, g, r, q) < 1e-10))
    for m in np.nonzero(bad)[0]:
        k[m] = _solve_are(g[m], b[m], q[m], s, describe(m))
    return k


# ------------------------------------------------------------------------------- the backward integration

def riccati_rhs(k, g, r, q):
    """d K / d tau for tau = t_f - t (eq. 12 times -1): K G + G^T K - K R K + Q, R = B S^-1 B^T; stacks ok."""
    kg = k @ g
    return kg + np.swapaxes(kg, -1, -2) - k @ r @ k + q


def integration_step(t_final: float, mats) -> tuple[float, int]:
    """A fixed RK4 step and the number of steps: at most 0.2 s and dt * 2 |lambda|max <= 0.5, lambda over
    the open and closed loops (2 lambda: the Riccati flow near K linearises to A^T dK + dK A)."""
    lam = float(np.max(np.abs(np.linalg.eigvals(np.asarray(mats)))))
    dt = min(_MAX_STEP, 0.25 / max(lam, 1e-12))
    n = max(1, math.ceil(t_final / dt - 1e-9))
    return t_final / n, n


def _rk4(k, g, r, q, dt):
    k1 = riccati_rhs(k, g, r, q)
    k2 = riccati_rhs(k + 0.5 * dt * k1, g, r, q)
    k3 = riccati_rhs(k + 0.5 * dt * k2, g, r, q)
    k4 = riccati_rhs(k + dt * k3, g, r, q)
    k = k + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return 0.5 * (k + np.swapaxes(k, -1, -2))  # keep it exactly symmetric against round-off


@dataclass(frozen=True)
class RiccatiHistory:
    """K and F = -K B along tau = t_f - t (s), from K(tau = 0) = 0."""

    tau: np.ndarray  # (n+1,) s
    k: np.ndarray    # (n+1, 4, 4)
    f: np.ndarray    # (n+1, 4, 2)


def riccati_history(g, b, w1, w2, c1=C_NOMINAL, c2=C_NOMINAL, t_final: float = T_FINAL
                    ) -> RiccatiHistory:
    """Integrate (12) backwards from K(t_f) = 0 over t_final seconds (fixed-step RK4); every step kept."""
    q, s = weights(w1, w2, c1, c2)
    t_final = positive("t_final", t_final, "s")
    r = b @ np.linalg.inv(s) @ b.T
    f_ss = steady_gains(g, b, w1, w2, c1, c2)
    dt, n = integration_step(t_final, [g, closed_loop(g, b, f_ss, c1, c2)])
    ks = np.empty((n + 1, 4, 4))
    ks[0] = 0.0
    for i in range(n):
        ks[i + 1] = _rk4(ks[i], g, r, q, dt)
    if not np.all(np.isfinite(ks)):
        raise GainsError("the backward Riccati integration diverged")
    return RiccatiHistory(tau=np.linspace(0.0, t_final, n + 1), k=ks, f=gains_from_k(ks, b))


def batched_settle_times(g, b, q, r, f_ss, dt, n, tol=SETTLE_TOLERANCE):
    """RK4 of many Riccati equations at once (stacks of 4x4); keeps only the settle ratio per step.

    Returns settle times (s, nan = still outside at the end) and F at the end of the integration."""
    k = np.zeros_like(g)
    ratio = np.empty((n + 1, g.shape[0]))
    ratio[0] = 1.0 / tol  # F(0) = 0: every entry 100 % off
    for i in range(1, n + 1):
        k = _rk4(k, g, r, q, dt)
        ratio[i] = settle_ratio(gains_from_k(k, b), f_ss, tol)
    if not np.all(np.isfinite(k)):
        raise GainsError("the backward Riccati integration diverged")
    tau = np.linspace(0.0, n * dt, n + 1)
    settle = np.array([settle_from_ratio(tau, ratio[:, m]) for m in range(g.shape[0])])
    return settle, gains_from_k(k, b)


# ---------------------------------------------------------------------------------------- settle times

def settle_ratio(f: np.ndarray, f_ss: np.ndarray, tol: float = SETTLE_TOLERANCE) -> np.ndarray:
    """max over I, J of |F_IJ - F_IJ_ss| / (tol |F_IJ_ss|) per sample: <= 1 means every entry is within tol."""
    return np.max(np.abs(f - f_ss) / (tol * np.abs(f_ss)), axis=(-2, -1))


def settle_from_ratio(tau: np.ndarray, ratio: np.ndarray) -> float:
    """The settle time (s): the last crossing of ratio = 1, linearly interpolated between samples.

    0 if the ratio never exceeds 1, nan if it still does at the last sample (not settled within the run)."""
    out = ratio > 1.0
    if out[-1]:
        return math.nan
    bad = np.nonzero(out)[0]
    if not bad.size:
        return 0.0
    k = bad[-1]
    frac = (ratio[k] - 1.0) / (ratio[k] - ratio[k + 1])
    return float(tau[k] + frac * (tau[k + 1] - tau[k]))


def settle_time(tau: np.ndarray, f: np.ndarray, f_ss: np.ndarray, tol: float = SETTLE_TOLERANCE) -> float:
    """Smallest tau_s (s) with |F_IJ(tau) - F_IJ_ss| <= tol |F_IJ_ss| for every I, J and every tau >= tau_s
    up to the end of the integration (interpolated between samples); nan if never settled."""
    return settle_from_ratio(tau, settle_ratio(f, f_ss, tol))
