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


# The sums over the components run in LANES interleaved partial sums, lane l holding the terms l, l + LANES,
# l + 2 LANES, ... left to right, then lane 0 + lane 1 + ... left to right: one fixed order, which the C
# loops over the components keep while summing LANES terms side by side (vector registers).
LANES = 4


def lane_sums(terms):
    """The sums over the last axis of `terms` (..., n) in the lanes' order (zeros pad n to LANES)."""
    terms = np.asarray(terms, dtype=float)
    n = terms.shape[-1]
    blocks = -(-n // LANES)
    # (blocks, ..., LANES), C-contiguous: numpy reduces a leading axis block by block, elementwise over the
    # rest, i.e. sequentially (tests/test_sea_arithmetic.py checks it against a plain loop)
    padded = np.zeros((blocks,) + terms.shape[:-1] + (LANES,))
    flat = padded.reshape(blocks, -1, LANES)
    rows = terms.reshape(-1, n)
    for b in range(blocks):
        part = rows[:, b * LANES:(b + 1) * LANES]
        flat[b, :, :part.shape[1]] = part
    return _across_lanes(np.add.reduce(padded, axis=0))


def lane_products_sums(a, b):
    """lane_sums(a * b) for a (..., n) and b broadcast against it, n a multiple of LANES: the products
    written straight into the lanes' layout."""
    shape = np.broadcast_shapes(a.shape, b.shape)
    n = shape[-1]
    blocks = n // LANES

    def lanes_first(v):   # (..., n) -> (blocks, ..., LANES), a view
        v = v.reshape((1,) * (len(shape) - v.ndim) + v.shape[:-1] + (blocks, LANES))
        return np.moveaxis(v, -2, 0)

    out = np.empty((blocks,) + shape[:-1] + (LANES,))
    np.multiply(lanes_first(a), lanes_first(b), out=out)
    return _across_lanes(np.add.reduce(out, axis=0))


def _across_lanes(lanes):
    """lane 0 + lane 1 + ... left to right (the last axis)."""
    total = lanes[..., 0]
    for lane in range(1, LANES):
        total = total + lanes[..., lane]
    return total


# exp and cos/sin by IEEE arithmetic alone, elementwise, so that numpy and plant_fmu/native/seaway.c give the
# same bits without a libm (whose vectorised numpy versions round otherwise) and the C loops vectorise:
# fdlibm's kernels (Sun Microsystems 1993: e_exp.c; k_sin.c and k_cos.c without their tail term; the
# medium case of e_rem_pio2.c, three 33-bit parts of pi/2, whose products with n are exact for |n| < 2^20).
# Measured against math.exp/sin/cos: tests/test_sea_arithmetic.py.
ROUND = 6755399441055744.0     # 1.5 * 2^52: (v + ROUND) - ROUND is v rounded to an integer (|v| < 2^51)
INV_LN2 = 1.44269504088896338700e+00
LN2_HI, LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
EXP_P = (1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05,
         -1.65339022054652515390e-06, 4.13813679705723846039e-08)
EXP_LOWEST = -708.0            # exp(x) of x below is taken as exp(-708) = 3e-308 (2^k stays normal)
TWO_OVER_PI = 6.36619772367581382433e-01
PIO2 = (1.57079632673412561417e+00, 6.07710050630396597660e-11, 2.02226624879595063154e-21)
SIN_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
         2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
COS_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
         -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)
ANGLE_LIMIT = 1.0e6            # rad: |y| above (|n| near 2^20) is left to math.sin and math.cos


def exp_of(x):
    """exp(x) elementwise for an array x <= 0 (fdlibm e_exp.c; constants above). In place where it can be
    (numpy's cost here is per call), each operation the one the C does."""
    x = np.maximum(x, EXP_LOWEST)
    kr = x * INV_LN2
    kr += ROUND
    k = kr - ROUND
    hi = k * LN2_HI
    np.subtract(x, hi, out=hi)
    lo = k * LN2_LO
    r = hi - lo
    t = r * r
    c = _horner(t, EXP_P)
    c *= t
    np.subtract(r, c, out=c)                  # c = r - t (P1 + t (P2 + ...))
    q = r * c
    q /= 2.0 - c
    np.subtract(lo, q, out=q)
    q -= hi
    e = np.subtract(1.0, q, out=q)            # 1 - ((lo - r c / (2 - c)) - hi)
    # times 2^k, k from the low bits of kr (ROUND's exponent leaves k there in two's complement)
    bits = kr.view(np.int64)
    bits -= _ROUND_BITS
    bits <<= 52
    e *= bits.view(np.float64)
    return e


_ROUND_BITS = int(np.float64(ROUND).view(np.int64)) - 1023   # minus the exponent bias: + 1023 after


def _horner(z, coefficients):
    """c0 + z (c1 + z (c2 + ...)), innermost first (coefficients of shape (2, 1, ...): two at once)."""
    p = z * coefficients[-1]
    for c in coefficients[-2:0:-1]:
        p += c
        p *= z
    p += coefficients[0]
    return p


_QUADRANT_COS, _QUADRANT_SIN = np.array([1.0, 0.0, -1.0, 0.0]), np.array([0.0, 1.0, 0.0, -1.0])
# SIN_S and COS_C side by side, shaped to multiply z of 1 or 2 dimensions into (2, ...)
_SIN_COS = {ndim: tuple(np.array([a, b]).reshape((2,) + (1,) * ndim) for a, b in zip(SIN_S, COS_C))
            for ndim in (1, 2)}


def cos_sin(y):
    """(cos(y), sin(y)) elementwise for an array y (rad) (fdlibm k_cos.c, k_sin.c, e_rem_pio2.c)."""
    n = y * TWO_OVER_PI
    n += ROUND
    n -= ROUND
    r = y - n * PIO2[0]
    r -= n * PIO2[1]
    r -= n * PIO2[2]
    z = r * r
    s, c = _horner(z, _SIN_COS[z.ndim])       # both polynomials in one pass (numpy's cost is per call)
    s *= z * r
    s += r                                    # r + z r (S1 + z (S2 + ...))
    c *= z
    c *= z
    np.subtract(0.5 * z, c, out=c)
    np.subtract(1.0, c, out=c)                # 1 - (z / 2 - z (z (C1 + z (C2 + ...))))
    # the quadrant q = n mod 4, and y's cos, sin from r's: (a, b) = (cos, sin)(q pi / 2), the very values the
    # C's arithmetic q = n - 4 rint((n - 1.5) / 4), a = |q - 2| - 1, b = 1 - |q - 1| gives (fewer numpy calls)
    q = n.astype(np.int64) & 3
    a, b = _QUADRANT_COS[q], _QUADRANT_SIN[q]
    cos_y = a * c
    cos_y -= b * s
    sin_y = a * s
    sin_y += b * c
    big = np.abs(y) > ANGLE_LIMIT
    if big.any():
        for i in zip(*np.nonzero(big)):
            cos_y[i], sin_y[i] = math.cos(float(y[i])), math.sin(float(y[i]))
    return cos_y, sin_y


class Seaway:
    """One realisation: per component amplitude A (m), frequency w (rad/s), wave number k (rad/m), phase
    eps (rad); chi (rad) the direction of travel, clockwise from north.

    The evaluation is written so that plant_fmu/native/seaway.c can repeat it operation for operation:
    elementwise numpy arithmetic (IEEE, one rounding each), the exponentials and cos/sin by exp_of and
    cos_sin (IEEE arithmetic alone, no libm), and every sum over the components in the lanes' order
    (lane_sums), never a BLAS product or numpy's pairwise sum.
    """

    def __init__(self, amplitude, omega, wavenumber, phase, chi: float, cutoff: float = 0.0):
        self.amplitude = np.array(amplitude, dtype=float)
        self.omega = np.array(omega, dtype=float)
        self.wavenumber = np.array(wavenumber, dtype=float)
        self.phase = np.array(phase, dtype=float)
        self.chi = chi
        self.cos_chi, self.sin_chi = math.cos(chi), math.sin(chi)
        aw = self.amplitude * self.omega
        # per component A w, A w^2, A w k: the weights of the velocity, acceleration and depth-gradient sums
        self.weights = np.stack([aw, aw * self.omega, aw * self.wavenumber])
        self.negative_k = -self.wavenumber
        self._kept = {}   # line_kinematics' buffers (_buffers)
        # the sea_cutoff approximation (kept_components; 0: every component), -ln(cutoff), the first
        # components as seas of their own (prefix)
        self.cutoff = cutoff
        self.cutoff_exponent = -math.log(cutoff) if cutoff > 0.0 else 0.0
        self._prefixes: dict[int, Seaway] = {}
        if len(self.omega) % LANES == 0:   # (blocks, LANES, 3, 1): the weights of _weighted_sums
            self.weights_by_lane = np.ascontiguousarray(self.weights.T).reshape(-1, LANES, 3, 1)

    @classmethod
    def from_spec(cls, spec: SeaSpec, g: float, n: int = N_COMPONENTS, cutoff: float = 0.0) -> "Seaway":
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
                   [2.0 * math.pi * d for d in draws[n:]], spec.wave_direction + math.pi, cutoff)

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
        cos_theta, _ = cos_sin(self.omega * t - self.wavenumber * s + self.phase)
        return float(self._lane_sums(self.amplitude, cos_theta))

    def _buffers(self, kinds: int, stations: int):
        """line_kinematics' values c (kinds, stations, re/im, n) and a step's product, kept from call to call
        with the views a step reads (c[:, i, :, None]) and writes (c[:, i]) (numpy's cost is per call)."""
        key = (kinds, stations)
        if key not in self._kept:
            c = np.empty((kinds, stations, 2, len(self.omega)))
            self._kept[key] = (c, np.empty((kinds, 2, 2, len(self.omega))),
                               [c[:, i, :, None] for i in range(stations)], [c[:, i] for i in range(stations)])
        return self._kept[key]

    def _weighted_sums(self, c):
        """lane_sums of the weights (3, n) times c (stations, 2, n), as (3, stations, 2)."""
        n = len(self.omega)
        if n % LANES:
            return np.moveaxis(lane_sums(c[:, :, None, :] * self.weights), 2, 0)
        # components first (a view: the product reads c across), so that the reduction runs over whole
        # blocks of contiguous rows; then lane 0 + lane 1 + ... (the leading axis)
        rows = c.reshape(-1, n).T.reshape(n // LANES, LANES, 1, -1)
        out = np.empty((n // LANES, LANES, 3, rows.shape[-1]))
        np.multiply(self.weights_by_lane, rows, out=out)
        lanes = np.add.reduce(out, axis=0)
        total = lanes[0] + lanes[1]
        for lane in range(2, LANES):
            total += lanes[lane]
        return total.reshape(3, c.shape[0], 2)

    def _lane_sums(self, a, b):
        """lane_sums(a * b), n components."""
        return lane_products_sums(a, b) if len(self.omega) % LANES == 0 else lane_sums(a * b)

    def kept_components(self, depth_top: float) -> int:
        """How many components the flow sums with sea_cutoff: the first ones (k grows with the index) whose
        attenuation e^(-k depth_top) at the hull's shallowest section, depth_top (m), is at least the
        cutoff, i.e. k depth_top <= -ln(cutoff), rounded up to whole lanes; all of them if depth_top is
        not below the surface. The C decides by the same operations (plant_fmu/native/seaway.c)."""
        n = len(self.omega)
        if not depth_top > 0.0:
            return n
        kept = self.wavenumber * depth_top <= self.cutoff_exponent
        j = n if kept.all() else int(np.argmin(kept))
        return min(n, max(LANES, -(-j // LANES) * LANES))

    def prefix(self, count: int) -> "Seaway":
        """The sea of the first `count` components alone (kept from call to call; count = all: this one).
        Its lane sums are this sea's with the later terms left out (count a multiple of LANES)."""
        if count == len(self.omega):
            return self
        if count not in self._prefixes:
            self._prefixes[count] = Seaway(self.amplitude[:count], self.omega[:count], self.wavenumber[:count],
                                           self.phase[:count], self.chi)
        return self._prefixes[count]

    def elevation_bound(self) -> float:
        """sum_j A_j (m): no elevation the sum can give exceeds it (the free surface's guard)."""
        return sequential_sum(self.amplitude.tolist())

    def line_kinematics(self, t: float, line: "StationLine", s0: float, depth: float, along: float,
                        st: float, phasors: bool = False):
        """The orbital flow at the stations of a straight hull: station i at along-travel distance
        s0 + x_i along (m) and depth max(depth - x_i st, 0) (above the surface the flow is taken as at
        it). Per station (arrays over the stations): horizontal velocity along chi and downward velocity
        (m/s), their time derivatives (m/s^2), the downward component of grad(|u|^2 / 2) (m/s^2), and
        with `phasors` the elevation (m, up) of the surface above each station (else None).

        Component j at station i is Re/Im of c_ij = e^(-k_j d_i) e^(i theta_ij), theta_ij = w_j t -
        k_j s_i + eps_j (the sums weight it by A_j w_j, ...). Stations are visited from the shallowest to
        the deepest; a submerged station after a submerged one is c_i-1,j times the ratio
        e^(k_j g st - i k_j g along), g = x_i - x_i-1 as StationLine gives it (|ratio| <= 1: nothing
        overflows): one exponential per component and distinct spacing instead of one per component and
        station; the others are evaluated directly. The phase factors e^(i theta_ij) of the elevation
        follow the same steps with the ratios' phases (shared with the flow: no more exponentials).
        """
        k, n = self.wavenumber, len(self.omega)
        x = line.x
        order, gaps = line.descending if st > 0.0 else line.ascending
        # which stations are evaluated directly and which step from the previous, with which row of
        # exponentials: then all the rows' exponentials at once
        plan, real, imag, gap_row = [], [], [], {}
        previous_wet = False
        for step, (i, gap) in enumerate(zip(order, gaps)):
            d = depth - x[i] * st
            wet = d >= 0.0
            if step > 0 and wet and previous_wet:
                if gap not in gap_row:
                    gap_row[gap] = len(real)
                    real.append(k * (gap * st))
                    imag.append(-(k * (gap * along)))
                plan.append((i, False, gap_row[gap]))
            else:
                plan.append((i, True, len(real)))
                real.append(self.negative_k * (d if wet else 0.0))
                imag.append(self.omega * t - k * (s0 + x[i] * along) + self.phase)
            previous_wet = wet
        # per row the factors (kind, re/im of the previous value, re/im of the new, n): kind 0 the flow's
        # e^(-kd) e^(i theta) = rr + i ri, kind 1 (with `phasors`) the surface's e^(i theta), as the rows
        # (rr, ri) and (-ri, rr), so that a step is one product and one sum for both kinds:
        # (pr rr + pi (-ri), pr ri + pi rr), the bits of (pr rr - pi ri, pr ri + pi rr)
        kinds = 2 if phasors else 1
        factors = np.empty((len(real), kinds, 2, 2, n))
        cos_row, sin_row = cos_sin(np.array(imag))
        magnitude = exp_of(np.array(real))
        np.multiply(magnitude, cos_row, out=factors[:, 0, 0, 0])
        np.multiply(magnitude, sin_row, out=factors[:, 0, 0, 1])
        if phasors:
            factors[:, 1, 0, 0], factors[:, 1, 0, 1] = cos_row, sin_row
        np.negative(factors[:, :, 0, 1], out=factors[:, :, 1, 0])
        factors[:, :, 1, 1] = factors[:, :, 0, 0]
        c, product, before, after = self._buffers(kinds, len(x))
        previous = -1
        for i, direct, row in plan:
            if direct:
                after[i][...] = factors[row, :, 0]
            else:
                np.multiply(before[previous], factors[row], out=product)
                np.add(product[:, 0], product[:, 1], out=after[i])
            previous = i
        # the 6 sums per station over the components: (A w, A w^2, A w k) x (re, im)
        sums = self._weighted_sums(c[0])
        uh, wd = sums[0, :, 0], sums[0, :, 1]
        ah, ad = -sums[1, :, 1], sums[1, :, 0]
        # d/d(depth) of each component is -k times it: d(|u|^2/2)/d(depth) = uh duh/dd + wd dwd/dd
        grad_down = -(uh * sums[2, :, 0] + wd * sums[2, :, 1])
        elevation = self._lane_sums(c[1, :, 0], self.amplitude) if phasors else None
        return uh, wd, ah, ad, grad_down, elevation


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
