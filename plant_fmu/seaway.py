"""Long-crested irregular seas: a sum of regular deep-water waves drawn from a standard spectrum.

Elevation (m, positive up) at the earth point (north, east) and time t (s):

    zeta = sum_j A_j cos(theta_j),   theta_j = w_j t - k_j s + eps_j,   s = north cos(chi) + east sin(chi),

chi the direction the waves travel toward (the parameter `wave_direction` is where they come FROM,
clockwise from north: chi = wave_direction + pi), A_j = sqrt(2 S(w_j) dw_j), eps_j uniform on [0, 2 pi)
and deep water k_j = w_j^2 / g (linear theory; ../shared/reference/sea-states.md, Fossen 2011 ch. 8).
Below the surface at depth d (m, positive down) the orbital flow of component j is, in linear theory,

    horizontal velocity (along chi)   A_j w_j e^(-k_j d) cos(theta_j)
    downward velocity                 A_j w_j e^(-k_j d) sin(theta_j)

and its time derivatives (A_j w_j^2 e^(-k_j d) times -sin, cos). docs/plant.md "The sea" has the rest.

Frequencies: N_COMPONENTS equal bins on [W_LOW, W_HIGH] x w_p, each w_j uniform at random inside its bin,
so no two differences w_i - w_j share a common period and the record does not repeat (equal spacing dw
would repeat after 2 pi / dw, about 500 s in sea state 4). The random numbers come from SplitMix64
(plant_fmu.splitmix), which the native build draws the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from fmu_common.errors import InputError
from plant_fmu.splitmix import splitmix64

# code: (H_1/3 in m, most probable modal period T_p in s), the open-ocean North Atlantic rows of
# S. L. Bales, W. T. Lee, J. M. Voelker, "Standardized wave and wind environments for NATO operational
# areas", DTNSRDC/SPD-0919-01 (1981), as tabulated in S. L. Bales, "Designing ships to the natural
# environment", Naval Engineers Journal 95(2), 1983 (mean H_1/3 of the WMO band, most probable T_p);
# read from a transcription of the 1983 table, not yet checked against the 1981 report.
# Code 1 (mean 0.05 m) has no period there and code 9 no height: give significant_wave_height and
# peak_period instead.
SEA_STATES: dict[int, tuple[float, float]] = {
    2: (0.3, 7.5),
    3: (0.88, 7.5),
    4: (1.88, 8.8),
    5: (3.25, 9.7),
    6: (5.0, 12.4),
    7: (7.5, 15.0),
    8: (11.5, 16.4),
}

N_COMPONENTS = 200   # regular waves in the sum: enough for a Gaussian record (docs/plant.md)
W_LOW = 0.5          # x w_p: the PM spectrum below 0.5 w_p holds exp(-20) of m0
W_HIGH = 4.0         # x w_p: above 4 w_p lies 1 - exp(-5/4 / 4^4) = 0.49 % of the PM m0 (rescaled below)
JONSWAP_SIGMA = (0.07, 0.09)   # peak width below / above w_p (Hasselmann et al. 1973)


class Spectrum(Enum):
    PIERSON_MOSKOWITZ = "pierson-moskowitz"
    JONSWAP = "jonswap"


@dataclass(frozen=True)
class SeaSpec:
    """A sea: H_1/3 (m), modal period (s), direction the waves come from (rad, from north), seed, spectrum."""

    significant_wave_height: float
    peak_period: float
    wave_direction: float
    seed: int
    spectrum: Spectrum = Spectrum.PIERSON_MOSKOWITZ
    jonswap_gamma: float = 3.3


def sea_spec(sea_state: int, significant_wave_height: float, peak_period: float, wave_direction: float,
             seed: int, spectrum: str = "pierson-moskowitz", jonswap_gamma: float = 3.3) -> SeaSpec | None:
    """The sea the plant parameters ask for, or None for a flat calm (sea_state 0 and no height given).

    A positive significant_wave_height (with peak_period) overrides the code's table values.
    """
    try:
        kind = Spectrum(spectrum)
    except ValueError:
        raise InputError(f"spectrum {spectrum!r} unknown: use one of "
                         f"{', '.join(s.value for s in Spectrum)}") from None
    if significant_wave_height > 0.0:
        if not (math.isfinite(significant_wave_height) and math.isfinite(peak_period) and peak_period > 0.0):
            raise InputError(f"significant_wave_height = {significant_wave_height!r} m needs a finite "
                             f"positive peak_period (got {peak_period!r} s)")
        hs, tp = significant_wave_height, peak_period
    elif sea_state == 0:
        return None
    elif sea_state in SEA_STATES:
        hs, tp = SEA_STATES[sea_state]
    else:
        raise InputError(f"sea_state = {sea_state}: the table (Bales 1983) has codes 0 and "
                         f"{min(SEA_STATES)}-{max(SEA_STATES)}; for others give significant_wave_height "
                         f"and peak_period")
    if kind is Spectrum.JONSWAP and not (1.0 <= jonswap_gamma <= 10.0):
        raise InputError(f"jonswap_gamma = {jonswap_gamma!r} must lie in [1, 10] (3.3 is typical)")
    if not math.isfinite(wave_direction):
        raise InputError(f"wave_direction = {wave_direction!r} rad must be finite")
    return SeaSpec(hs, tp, wave_direction, seed, kind, jonswap_gamma)


def spectral_density(w, hs: float, tp: float, spectrum: Spectrum = Spectrum.PIERSON_MOSKOWITZ,
                     gamma: float = 3.3):
    """S(w) in m^2 s/rad at w (rad/s, > 0).

    Pierson-Moskowitz in its modal (Bretschneider / ITTC two-parameter) form
    S = 5/16 H_1/3^2 w_p^4 w^-5 exp(-5/4 (w_p / w)^4), w_p = 2 pi / T_p, whose m0 is H_1/3^2 / 16 exactly
    (Fossen 2011, sec. 8.2.1; the reference's T_1 form is the same with T_p = 1.30 T_1). JONSWAP multiplies
    it by gamma^r, r = exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)) (Hasselmann et al. 1973); the plant rescales the
    components to the requested H_1/3, so the spectrum's own normalisation does not matter.
    """
    w = np.asarray(w, dtype=float)
    wp = 2.0 * math.pi / tp
    s = 5.0 / 16.0 * hs * hs * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (wp / w) ** 4)
    if spectrum is Spectrum.JONSWAP:
        sigma = np.where(w <= wp, JONSWAP_SIGMA[0], JONSWAP_SIGMA[1])
        s = s * gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma ** 2 * wp ** 2))
    return s


@dataclass(frozen=True)
class Seaway:
    """One realisation: per component amplitude A (m), frequency w (rad/s), wave number k (rad/m), phase
    eps (rad); chi (rad) the direction of travel, clockwise from north."""

    amplitude: np.ndarray
    omega: np.ndarray
    wavenumber: np.ndarray
    phase: np.ndarray
    chi: float

    @classmethod
    def from_spec(cls, spec: SeaSpec, g: float, n: int = N_COMPONENTS) -> "Seaway":
        wp = 2.0 * math.pi / spec.peak_period
        edges = wp * np.linspace(W_LOW, W_HIGH, n + 1)
        rng = splitmix64(spec.seed)
        draws = np.array([next(rng) for _ in range(2 * n)])
        dw = np.diff(edges)
        w = edges[:-1] + draws[:n] * dw          # random within each bin: no common period
        eps = 2.0 * math.pi * draws[n:]
        a2 = 2.0 * spectral_density(w, spec.significant_wave_height, spec.peak_period, spec.spectrum,
                                    spec.jonswap_gamma) * dw
        # scale to the requested H_1/3 = 4 sqrt(m0), m0 = sum A_j^2 / 2 (the cut tails and JONSWAP's gamma)
        a2 *= (spec.significant_wave_height ** 2 / 16.0) / (0.5 * a2.sum())
        return cls(np.sqrt(a2), w, w * w / g, eps, spec.wave_direction + math.pi)

    @classmethod
    def regular(cls, amplitude: float, period: float, wave_direction: float, g: float,
                phase: float = 0.0) -> "Seaway":
        """A single regular wave (for tests and closed-form checks)."""
        w = 2.0 * math.pi / period
        return cls(np.array([amplitude]), np.array([w]), np.array([w * w / g]), np.array([phase]),
                   wave_direction + math.pi)

    def phases(self, t: float, north, east):
        """theta_j at the points (north, east) (arrays of shape (m,)): shape (m, n)."""
        s = np.asarray(north)[:, None] * math.cos(self.chi) + np.asarray(east)[:, None] * math.sin(self.chi)
        return self.omega * t - self.wavenumber * s + self.phase

    def elevation(self, t: float, north: float, east: float) -> float:
        """zeta (m, positive up) at one earth point."""
        return float(np.dot(self.amplitude, np.cos(self.phases(t, [north], [east])[0])))

    def kinematics(self, t: float, north, east, depth):
        """Orbital flow at m points: NED velocity (m/s), NED acceleration (m/s^2) and the downward
        component of grad(|u|^2 / 2) (m/s^2), each of shape (3, m) resp. (m,)."""
        theta = self.phases(t, north, east)
        decay = np.exp(-self.wavenumber * np.asarray(depth)[:, None])
        c, s = np.cos(theta) * decay, np.sin(theta) * decay
        # per component A w, A w^2, A w k: the sums are matrix-vector products (one pass each)
        aw, aww, awk = self._weights
        uh, wd = c @ aw, s @ aw
        ah, ad = -(s @ aww), c @ aww
        # d/d(depth) of each component is -k times it: d(|u|^2/2)/d(depth) = uh duh/dd + wd dwd/dd
        grad_down = -(uh * (c @ awk) + wd * (s @ awk))
        cx, sx = math.cos(self.chi), math.sin(self.chi)
        vel = np.array([uh * cx, uh * sx, wd])
        acc = np.array([ah * cx, ah * sx, ad])
        return vel, acc, grad_down

    @property
    def _weights(self):
        aw = self.amplitude * self.omega
        return aw, aw * self.omega, aw * self.wavenumber
