"""Long-crested irregular seas: a sum of regular deep-water waves drawn from a standard spectrum.

Elevation (m, positive up) at the earth point (north, east) and time t (s):

    zeta = sum_j A_j cos(theta_j),   theta_j = w_j t - k_j s + eps_j,   s = north cos(chi) + east sin(chi),

chi the direction the waves travel toward (the parameter `wave_direction` is where they come FROM,
clockwise from north: chi = wave_direction + pi), A_j = sqrt(2 S(w_j) dw_j), eps_j uniform on [0, 2 pi)
and deep water k_j = w_j^2 / g (linear theory; Fossen 2011 ch. 8).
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


def spectral_density(w: float, hs: float, tp: float, spectrum: Spectrum = Spectrum.PIERSON_MOSKOWITZ,
                     gamma: float = 3.3) -> float:
    """S(w) in m^2 s/rad at one w (rad/s, > 0).

    Pierson-Moskowitz in its modal (Bretschneider / ITTC two-parameter) form
    S = 5/16 H_1/3^2 w_p^4 w^-5 exp(-5/4 (w_p / w)^4), w_p = 2 pi / T_p, whose m0 is H_1/3^2 / 16 exactly
    (Fossen 2011, sec. 8.2.1; the reference's T_1 form is the same with T_p = 1.30 T_1). JONSWAP multiplies
    it by gamma^r, r = exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)) (Hasselmann et al. 1973); the plant rescales the
    components to the requested H_1/3, so the spectrum's own normalisation does not matter.
    Scalar operations of the C library (math.exp, **: pow), which plant_fmu/native/seaway.c repeats.
    """
    wp = 2.0 * math.pi / tp
    q = wp / w
    q4 = (q * q) * (q * q)
    s = 5.0 / 16.0 * hs * hs * q4 / w * math.exp(-1.25 * q4)
    if spectrum is Spectrum.JONSWAP:
        sigma = JONSWAP_SIGMA[0] if w <= wp else JONSWAP_SIGMA[1]
        d = w - wp
        s = s * gamma ** math.exp(-(d * d) / (2.0 * sigma * sigma * wp * wp))
    return s


def sequential_sum(values) -> float:
    """values[0] + values[1] + ... left to right (the order the C sums in)."""
    total = values[0]
    for v in values[1:]:
        total += v
    return total


class Seaway:
    """One realisation: per component amplitude A (m), frequency w (rad/s), wave number k (rad/m), phase
    eps (rad); chi (rad) the direction of travel, clockwise from north.

    The evaluation is written so that plant_fmu/native/seaway.c can repeat it operation for operation:
    elementwise numpy arithmetic (IEEE, one rounding each), complex exponentials by numpy's exp of a complex
    array (the C library's cexp; tests/test_native_sea.py), and every sum left to right (np.cumsum), never
    a BLAS product or numpy's pairwise sum.
    """

    def __init__(self, amplitude, omega, wavenumber, phase, chi: float):
        self.amplitude = np.array(amplitude, dtype=float)
        self.omega = np.array(omega, dtype=float)
        self.wavenumber = np.array(wavenumber, dtype=float)
        self.phase = np.array(phase, dtype=float)
        self.chi = chi
        self.cos_chi, self.sin_chi = math.cos(chi), math.sin(chi)
        aw = self.amplitude * self.omega
        # per component A w, A w^2, A w k: the weights of the velocity, acceleration and depth-gradient sums
        self.weights = np.stack([aw, aw * self.omega, aw * self.wavenumber])

    @classmethod
    def from_spec(cls, spec: SeaSpec, g: float, n: int = N_COMPONENTS) -> "Seaway":
        wp = 2.0 * math.pi / spec.peak_period
        rng = splitmix64(spec.seed)
        draws = [next(rng) for _ in range(2 * n)]
        span = (W_HIGH - W_LOW) / n
        w, a2 = [], []
        for j in range(n):
            low = wp * (W_LOW + j * span)
            dw = wp * (W_LOW + (j + 1) * span) - low
            wj = low + draws[j] * dw             # random within each bin: no common period
            w.append(wj)
            a2.append(2.0 * spectral_density(wj, spec.significant_wave_height, spec.peak_period, spec.spectrum,
                                             spec.jonswap_gamma) * dw)
        # scale to the requested H_1/3 = 4 sqrt(m0), m0 = sum A_j^2 / 2 (the cut tails and JONSWAP's gamma)
        scale = (spec.significant_wave_height ** 2 / 16.0) / (0.5 * sequential_sum(a2))
        return cls([math.sqrt(a * scale) for a in a2], w, [wj * wj / g for wj in w],
                   [2.0 * math.pi * d for d in draws[n:]], spec.wave_direction + math.pi)

    @classmethod
    def regular(cls, amplitude: float, period: float, wave_direction: float, g: float,
                phase: float = 0.0) -> "Seaway":
        """A single regular wave (for tests and closed-form checks)."""
        w = 2.0 * math.pi / period
        return cls([amplitude], [w], [w * w / g], [phase], wave_direction + math.pi)

    def along(self, north: float, east: float) -> float:
        """s: the distance of an earth point along the direction of travel (m)."""
        return north * self.cos_chi + east * self.sin_chi

    def elevation(self, t: float, north: float, east: float) -> float:
        """zeta (m, positive up) at one earth point."""
        return self.elevation_along(t, self.along(north, east))

    def elevation_along(self, t: float, s: float) -> float:
        """zeta (m, positive up) at along-travel distance s (m)."""
        z = np.empty(len(self.omega), dtype=complex)
        z.real = 0.0
        z.imag = self.omega * t - self.wavenumber * s + self.phase
        return float(np.cumsum(self.amplitude * np.exp(z).real)[-1])

    def elevation_bound(self) -> float:
        """sum_j A_j (m): no elevation the sum can give exceeds it (the free surface's guard)."""
        return sequential_sum(self.amplitude.tolist())

    def line_kinematics(self, t: float, line: "StationLine", s0: float, depth: float, along: float,
                        st: float):
        """The orbital flow at the stations of a straight hull: station i at along-travel distance
        s0 + x_i along (m) and depth max(depth - x_i st, 0) (above the surface the flow is taken as at
        it). Per station (arrays over the stations): horizontal velocity along chi and downward velocity
        (m/s), their time derivatives (m/s^2), and the downward component of grad(|u|^2 / 2) (m/s^2).

        Component j at station i is Re/Im of c_ij = e^(-k_j d_i) e^(i theta_ij), theta_ij = w_j t -
        k_j s_i + eps_j (the sums weight it by A_j w_j, ...). Stations are visited from the shallowest to
        the deepest; a submerged station after a submerged one is c_i-1,j times the ratio
        cexp(k_j g st - i k_j g along), g = x_i - x_i-1 as StationLine gives it (|ratio| <= 1: nothing
        overflows): one cexp per component and distinct spacing instead of one per component and station
        (4x fewer for 11 stations); the others are evaluated directly.
        """
        k, n = self.wavenumber, len(self.omega)
        x = line.x
        c = np.empty((len(x), n), dtype=complex)
        ratios = {}
        arg = np.empty(n, dtype=complex)
        order, gaps = line.descending if st > 0.0 else line.ascending
        previous, previous_wet = -1, False
        for i, gap in zip(order, gaps):
            d = depth - x[i] * st
            wet = d >= 0.0
            if previous >= 0 and wet and previous_wet:
                r = ratios.get(gap)
                if r is None:
                    arg.real = k * (gap * st)
                    arg.imag = -(k * (gap * along))
                    r = ratios[gap] = np.exp(arg)
                p = c[previous]
                pr, pi, rr, ri = p.real, p.imag, r.real, r.imag
                c[i].real = pr * rr - pi * ri
                c[i].imag = pr * ri + pi * rr
            else:
                arg.real = -k * (d if wet else 0.0)
                arg.imag = self.omega * t - k * (s0 + x[i] * along) + self.phase
                c[i] = np.exp(arg)
            previous, previous_wet = i, wet
        # the 6 sums per station over the components, left to right: (re, im) x (A w, A w^2, A w k)
        sums = np.cumsum(np.stack([c.real, c.imag], axis=1)[:, :, None, :] * self.weights, axis=3)[..., -1]
        uh, wd = sums[:, 0, 0], sums[:, 1, 0]
        ah, ad = -sums[:, 1, 1], sums[:, 0, 1]
        # d/d(depth) of each component is -k times it: d(|u|^2/2)/d(depth) = uh duh/dd + wd dwd/dd
        grad_down = -(uh * sums[:, 0, 2] + wd * sums[:, 1, 2])
        return uh, wd, ah, ad, grad_down


# Spacings of the stations that differ by less than this (relative) are taken as one: stations given as
# equally spaced in feet differ by an ulp or two in metres (9.143999999999998, 9.144, 9.144000000000002 m
# for the hypothetical-sub), and each distinct spacing costs one complex exponential per component and
# RK4 stage. The stations the recurrence reaches then sit within 1.5e-14 m of the file's (bundled vehicles).
SAME_SPACING = 1e-9


class StationLine:
    """Stations at body x (m) on a straight hull: the orders the sea visits them in (shallowest first)
    with the signed spacing g = x_i - x_previous of each step (None for the first), spacings equal within
    SAME_SPACING written as the first of them."""

    def __init__(self, x):
        self.x = tuple(float(v) for v in x)
        up = sorted(range(len(self.x)), key=lambda i: self.x[i])
        down = up[::-1]
        self.spacings: list[float] = []   # the distinct signed spacings, in order of appearance
        self.ascending = (up, [None] + [self._spacing(self.x[b] - self.x[a]) for a, b in zip(up, up[1:])])
        self.descending = (down, [None] + [self._spacing(self.x[b] - self.x[a]) for a, b in zip(down, down[1:])])

    def _spacing(self, g: float) -> float:
        for known in self.spacings:
            if abs(g - known) <= SAME_SPACING * abs(known):
                return known
        self.spacings.append(g)
        return g
