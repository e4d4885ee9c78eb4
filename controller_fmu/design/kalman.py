"""The steady-state Kalman filter for the depth and pitch rates: design, offline, in float64.

Per channel (depth, pitch) the state is x = [value, rate] in A/D counts and counts/s, with the discrete
white-noise-acceleration model (Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and
Navigation", Wiley 2001, section 6.3.2, eqs. 6.3.2-1..4): the acceleration is constant over a sample and
white from sample to sample, standard deviation sigma_a,

    x[k+1] = F x[k] + G a[k],   F = [[1, h], [0, 1]],   G = [h^2/2, h]^T,   Q = sigma_a^2 G G^T,
    y[k]   = H x[k] + w[k],     H = [1, 0],             R = LSB^2 / 12 + sigma_w^2 (counts^2),

where LSB^2/12 is the variance of a uniform rounding error over one count (the A/D quantisation) and
sigma_w the optional sensor noise. The steady-state prediction covariance P solves the discrete algebraic
Riccati equation P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T + Q (scipy.linalg.solve_discrete_are with
a = F^T, b = H^T), and the gain is K = P H^T (H P H^T + R)^-1 = [alpha, beta / h]: the alpha-beta filter,
whose alpha and beta also follow in closed form from the tracking index lambda = sigma_a h^2 / sqrt(R)
(Kalata 1984, "The tracking index", IEEE Trans. AES-20(2), eqs. 27-28; tests check the DARE against it).
The ROM takes the closed form (rom_constants): plain floats, the same bits on every machine, where the
DARE's LAPACK moves in the last bits with the CPU's BLAS kernel (docs/gains.md "Reproducibility").

The firmware keeps the rate as P = h * rate (counts per sample) and the filtered value relative to the
newest sample, R = x - y (fp24's 16-bit mantissa would hold x itself, up to 2^15 counts, only to 0.5 count).
With d = y[k] - y[k-1] (an exact integer), the predict-update x <- x + h rate + alpha e,
rate <- rate + (beta / h) e becomes

    e = (d - P) - R           innovation y - (x + h rate); d - P is exact in fp24 when the filter tracks
    R <- (alpha - 1) e        x + h rate + alpha e - y
    P <- P + beta e
    rate = (70 P) K           K = 1/(70 h), the 5-point derivative's scale the host writes to RAM

The ROM holds alpha - 1 and beta per channel and 70: dimensionless numbers designed for h = DESIGN_PERIOD;
with another sample_period the filter stays a stable alpha-beta filter (K scales the rate) but is no longer
the optimal one for the same sigma_a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from controller_fmu import channels as ch
from fmu_common import thesis
from fmu_common.units import FT

DESIGN_PERIOD = thesis.SAMPLE_PERIOD   # s


@dataclass(frozen=True)
class ChannelDesign:
    """One channel's noise levels in SI units and the steady-state gains they give."""

    name: str
    lsb: float             # SI units per count
    sigma_a: float         # SI units / s^2: white acceleration, per sample
    sigma_w: float = 0.0   # SI units: sensor noise on top of the quantisation

    def r_counts(self) -> float:
        """R in counts^2: quantisation LSB^2/12 plus the sensor noise."""
        return 1.0 / 12.0 + (self.sigma_w / self.lsb) ** 2

    def gains(self, h: float = DESIGN_PERIOD) -> tuple[float, float]:
        """(alpha, beta) of the steady-state gain K = [alpha, beta / h] from the DARE."""
        a = self.sigma_a / self.lsb                       # counts / s^2
        f = np.array([[1.0, h], [0.0, 1.0]])
        g = np.array([[h * h / 2.0], [h]])
        q = a * a * (g @ g.T)
        r = np.array([[self.r_counts()]])
        hm = np.array([[1.0, 0.0]])
        p = scipy.linalg.solve_discrete_are(f.T, hm.T, q, r)
        k = p @ hm.T / (hm @ p @ hm.T + r)[0, 0]
        return float(k[0, 0]), float(k[1, 0] * h)


def kalata_gains(tracking_index: float) -> tuple[float, float]:
    """alpha, beta of the steady-state alpha-beta filter for lambda = sigma_a h^2 / sigma_w (Kalata 1984)."""
    lam = tracking_index
    root = math.sqrt(lam * lam + 8.0 * lam)
    alpha = -(lam * lam + 8.0 * lam - (lam + 4.0) * root) / 8.0
    beta = (lam * lam + 4.0 * lam - lam * root) / 4.0
    return alpha, beta


# The design noise levels: sigma_a is the acceleration the filter follows without lag; below it the filter
# smooths the 1-count quantisation. Chosen by the plane-activity measurement (benchmarks/plane_chatter.py,
# docs/controller.md): a wider depth filter (0.01 ft/s^2) keeps more of the 1-inch toggles in the depth rate
# and a wider pitch filter (1e-3 rad/s^2, nearly a 2-point difference) makes every pitch count a stern step.
DEPTH = ChannelDesign("depth", ch.DEPTH_LSB, sigma_a=0.002 * FT)
PITCH = ChannelDesign("pitch", ch.PITCH_LSB, sigma_a=1.0e-4)
CHANNELS = (DEPTH, PITCH)


def closed_form_gains(channel: ChannelDesign, h: float = DESIGN_PERIOD) -> tuple[float, float]:
    """(alpha, beta) of `channel` from Kalata's closed form, in plain Python floats: correctly rounded
    operations and math.sqrt give the same bits on every machine, where the DARE (ChannelDesign.gains, on
    LAPACK) moves in its last bits with the BLAS kernel. Tests check both agree."""
    return kalata_gains(channel.sigma_a / channel.lsb * h * h / math.sqrt(channel.r_counts()))


def rom_constants(h: float = DESIGN_PERIOD) -> dict[str, list[float]]:
    """The Kalman ROM's constants, label -> fp24 values: per channel alpha - 1 and beta, and 70 (from the
    closed form, so the ROM is the same on every machine)."""
    d = ch.DERIVATIVE_DIVISOR
    (az, bz), (at, bt) = closed_form_gains(DEPTH, h), closed_form_gains(PITCH, h)
    return {"KGZ": [az - 1.0, bz], "KGT": [at - 1.0, bt], "K70": [float(d)]}
