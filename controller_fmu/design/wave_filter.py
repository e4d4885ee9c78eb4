"""A wave-filtering Kalman filter for depth and pitch (the chatter goal in sea state 4, docs/controller.md): design and float64 filter.

A feasibility study only: no ROM runs it (docs/controller.md, "Wave filter"). The classic wave filter of ship
autopilots (Fossen, "Handbook of Marine Craft Hydrodynamics and Motion Control", Wiley 2011, sec. 11.3;
Balchen, Jenssen & Saelid 1976): the measurement is low-frequency (LF) motion plus wave-frequency motion,
and the law gets the LF part. Per channel, in A/D counts, the continuous model

    x' = v,  v' = a              LF value and rate, a white acceleration of intensity sigma_a^2
    xi' = p, p' = -w0^2 xi - 2 zeta w0 p + n    the wave motion p: a second-order oscillator (Fossen eq. 11.31)
    y = x + p + rounding         R = 1/12 count^2 (the A/D's uniform rounding error)

with n white of intensity 4 zeta w0 wave_rms^2, which gives the oscillator's output the variance wave_rms^2.
Discretised exactly for the sample period h (Van Loan 1978, IEEE Trans. AC-23: Ad = e^(A h) and
Qd = int_0^h e^(A s) Qc e^(A' s) ds from one matrix exponential); the steady-state prediction covariance from
the DARE (scipy.linalg.solve_discrete_are) and K = P H' (H P H' + R)^-1. One pass: predict x- = Ad x,
update x = x- + K (y - H x-); the law takes x[0] (LF value) and x[1] (LF rate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from controller_fmu import channels as ch
from fmu_common import thesis
from fmu_common.units import FT

DESIGN_PERIOD = thesis.SAMPLE_PERIOD   # s
H = np.array([[1.0, 0.0, 0.0, 1.0]])   # y = LF value + wave motion
R_COUNTS = 1.0 / 12.0                  # counts^2: uniform rounding over one count


@dataclass(frozen=True)
class WaveChannel:
    """One channel's design in SI units: LF acceleration, wave motion RMS, wave frequency and damping."""

    name: str
    lsb: float          # SI units per count
    sigma_a: float      # SI units / s^2 / sqrt(Hz): the LF white acceleration's intensity is sigma_a^2
    wave_rms: float     # SI units: RMS of the wave-frequency motion
    omega0: float       # rad/s: the wave model's natural (encounter) frequency
    zeta: float         # relative damping of the wave model

    def continuous(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, Qc) of the state [x, v, xi, p] in counts."""
        w0, z = self.omega0, self.zeta
        a = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -w0 * w0, -2.0 * z * w0]])
        q_wave = 4.0 * z * w0 * (self.wave_rms / self.lsb) ** 2      # var(p) = q / (4 zeta w0)
        return a, np.diag([0.0, (self.sigma_a / self.lsb) ** 2, 0.0, q_wave])

    def discrete(self, h: float = DESIGN_PERIOD) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, Qd) for the sample period h (Van Loan's matrix exponential)."""
        a, qc = self.continuous()
        n = a.shape[0]
        m = np.zeros((2 * n, 2 * n))
        m[:n, :n], m[:n, n:], m[n:, n:] = -a, qc, a.T
        e = scipy.linalg.expm(m * h)
        ad = e[n:, n:].T
        return ad, ad @ e[:n, n:]

    def gain(self, h: float = DESIGN_PERIOD) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, K): the transition and the steady-state Kalman gain (4,) from the DARE."""
        ad, qd = self.discrete(h)
        p = scipy.linalg.solve_discrete_are(ad.T, H.T, qd, np.array([[R_COUNTS]]))
        return ad, (p @ H.T / (H @ p @ H.T + R_COUNTS)[0, 0])[:, 0]


class WaveFilter:
    """The float64 filter of one channel: update(y) -> (LF value, LF rate) in counts and counts/s."""

    def __init__(self, design: WaveChannel, h: float = DESIGN_PERIOD):
        self.ad, self.k = design.gain(h)
        self.x: np.ndarray | None = None

    def update(self, y_counts: float) -> tuple[float, float]:
        if self.x is None:   # the first sample: at rest there, no wave motion
            self.x = np.array([float(y_counts), 0.0, 0.0, 0.0])
        else:
            xp = self.ad @ self.x
            self.x = xp + self.k * (y_counts - (xp[0] + xp[3]))
        return float(self.x[0]), float(self.x[1])


# Sea state 4, head sea, 25.34 ft/s (thesis-depth-60ft): the pitch record's peak at 0.90 rad/s encounter
# (benchmarks/plane_chatter.py runs); the noise levels are the best of a sweep (docs/controller.md): depth
# sigma_a 3x, pitch 10x the "kalman" ROM's, wave RMS 0.5 count (depth), 8 counts (pitch). A larger pitch
# wave RMS (16 counts) lets the boat's own motion into the wave states and the loop limit-cycles.
SS4_OMEGA0 = 0.9    # rad/s
SS4_ZETA = 0.1
SS4_DEPTH = WaveChannel("depth", ch.DEPTH_LSB, sigma_a=0.006 * FT, wave_rms=0.5 * ch.DEPTH_LSB,
                        omega0=SS4_OMEGA0, zeta=SS4_ZETA)
SS4_PITCH = WaveChannel("pitch", ch.PITCH_LSB, sigma_a=1.0e-3, wave_rms=8.0 * ch.PITCH_LSB,
                        omega0=SS4_OMEGA0, zeta=SS4_ZETA)
