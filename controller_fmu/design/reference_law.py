"""The control law in float64 on the same A/D words as the firmware: what the 8080 pass should compute.

The integer decisions (IU, iw clamps, c clamps, the limiter on counts) follow the firmware's documented rules
exactly (docs/controller.md); everything after them is float64 with the float64 gain table (no fp24 rounding,
no D/A rounding), so firmware minus reference is the arithmetic error the thesis's section III.B.2 bounds
(plus half a D/A LSB of output rounding):

    delta_J = (1 / c_J) * sum_I F(I, J) * y_I,   y = [z - z_ord (ft), dz/dt (ft/s), theta - theta_ord (rad),
                                                      dtheta/dt (rad/s)]

saturated to the D/A range. Rates: the 5-point least-squares quadratic derivative at the newest sample,
dy/dt = sum_k w_k y_k / (70 h), w = (26, -27, -40, -13, 54), y_0 oldest; or, for the Kalman ROMs, the
rates `kalman_update` gives (the filter of design/kalman.py in float64, passed in as `rates`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from controller_fmu import channels as ch
from controller_fmu.channels import AdcWords, ClampFlag
from controller_fmu.gain_table import GainTable, HeadingTable
from fmu_common.units import FT


@dataclass(frozen=True)
class LawResult:
    stern: float            # rad, float64, saturated to the D/A range
    bow: float              # rad
    iu: int
    iw1: int
    iw2: int
    flags: ClampFlag        # the clamp/limit flags the firmware should report (saturation from dac words)
    y: tuple[float, float, float, float]   # ft, ft/s, rad, rad/s (after the limiter)

    @property
    def dac_words(self) -> tuple[int, int]:
        return ch.STERN.word(self.stern), ch.BOW.word(self.bow)


def signed(word: int) -> int:
    return word - ch.ZERO_WORD


def table_index(speed_word: int) -> tuple[int, ClampFlag]:
    """IU = clamp(floor(u / fmu_common.thesis.SPEED_STEP_FTPS), 1, 18) on the quantised speed (1000 counts per table step)."""
    counts = signed(speed_word)
    raw = counts // ch.SPEED_COUNTS_PER_IU if counts >= 0 else 0
    if raw < ch.IU_MIN:
        return ch.IU_MIN, ClampFlag.SPEED_LOW
    if raw > ch.IU_MAX:
        return ch.IU_MAX, ClampFlag.SPEED_HIGH
    return raw, ClampFlag(0)


def clamp_counts(word: int, low: int, high: int, flag: ClampFlag) -> tuple[int, ClampFlag]:
    """A signed A/D value clamped to low..high; `flag` reported when it had to be clamped."""
    value = signed(word)
    if value < low:
        return low, flag
    if value > high:
        return high, flag
    return value, ClampFlag(0)


def limit(error_counts: int, limit_counts: int, on: bool, flag: ClampFlag) -> tuple[int, ClampFlag]:
    """The error-channel limiter: cut to +-limit_counts when on (a value exactly at the limit is not cut)."""
    if on and error_counts > limit_counts:
        return limit_counts, flag
    if on and error_counts < -limit_counts:
        return -limit_counts, flag
    return error_counts, ClampFlag(0)


def rate(history_words: Sequence[int], sample_period: float) -> float:
    """Derivative at the newest of five samples (oldest first), in counts per second."""
    if len(history_words) != ch.HISTORY:
        raise ValueError(f"the derivative needs {ch.HISTORY} samples, got {len(history_words)}")
    total = sum(w * signed(y) for w, y in zip(ch.DERIVATIVE_WEIGHTS, history_words))
    return total / (ch.DERIVATIVE_DIVISOR * sample_period)


@dataclass(frozen=True)
class KalmanState:
    """One channel of the Kalman ROM's filter (kalman.asm): R = filtered value - newest sample (counts) and
    P = h * filtered rate (counts). Reset: R = P = 0."""

    r: float = 0.0
    p: float = 0.0

    def rate(self, sample_period: float) -> float:
        """counts/s: P / h."""
        return self.p / sample_period


def kalman_update(state: KalmanState, d_counts: int, alpha_minus_1: float, beta: float) -> KalmanState:
    """One pass of kalman.asm in float64, d = newest minus previous sample (counts; 0 for the first sample,
    whose history repeats it): e = (d - P) - R, R <- (alpha - 1) e, P <- P + beta e."""
    e = (d_counts - state.p) - state.r
    return KalmanState(alpha_minus_1 * e, state.p + beta * e)


def control_law(words: AdcWords, depth_history: Sequence[int], pitch_history: Sequence[int],
                sample_period: float, table: GainTable, rates: tuple[float, float] | None = None,
                values: tuple[float, float] | None = None) -> LawResult:
    """delta (rad) from the A/D words and the 5-sample histories (oldest first, the last = this sample);
    `rates` (depth, pitch in counts/s) replaces the 5-point derivative (the Kalman ROMs); `values` (depth,
    pitch in counts, e.g. a wave filter's low-frequency values) replaces the sampled depth and pitch in the
    errors (no ROM does: design/wave_filter.py's study)."""
    if depth_history[-1] != words.depth or pitch_history[-1] != words.pitch:
        raise ValueError("the newest history sample must be this sample's depth and pitch words")
    iu, flags = table_index(words.speed)
    iw1, f = clamp_counts(words.iw1, ch.IW_MIN, ch.IW_MAX, ClampFlag.IW1)
    flags |= f
    iw2, f = clamp_counts(words.iw2, ch.IW_MIN, ch.IW_MAX, ClampFlag.IW2)
    flags |= f
    c1, f = clamp_counts(words.c1, ch.C_MIN_COUNTS, ch.C_MAX_COUNTS, ClampFlag.C1)
    flags |= f
    c2, f = clamp_counts(words.c2, ch.C_MIN_COUNTS, ch.C_MAX_COUNTS, ClampFlag.C2)
    flags |= f
    depth, pitch = values if values is not None else (signed(words.depth), signed(words.pitch))
    ez, f = limit(depth - signed(words.ordered_depth), ch.DEPTH_LIMIT_COUNTS, words.limiter,
                  ClampFlag.DEPTH_LIMITED)
    flags |= f
    et, f = limit(pitch - signed(words.ordered_pitch), ch.PITCH_LIMIT_COUNTS, words.limiter,
                  ClampFlag.PITCH_LIMITED)
    flags |= f
    depth_ft = ch.DEPTH_LSB / FT
    if rates is None:
        rates = rate(depth_history, sample_period), rate(pitch_history, sample_period)
    y = (ez * depth_ft, rates[0] * depth_ft, et * ch.PITCH_LSB, rates[1] * ch.PITCH_LSB)
    f_ij = table.measured_gains()[iu - 1, iw1 - 1, iw2 - 1]
    deltas = []
    for j, (c_counts, channel) in enumerate(((c1, ch.STERN), (c2, ch.BOW))):
        raw = sum(float(f_ij[i, j]) * y[i] for i in range(4)) / (c_counts * ch.WEIGHT_LSB)
        low, high = channel.range
        deltas.append(min(max(raw, low), high))
    result = LawResult(deltas[0], deltas[1], iu, iw1, iw2, flags, y)
    stern_word, bow_word = result.dac_words
    if stern_word in (0, 0xFFFF):
        flags |= ClampFlag.STERN_SATURATED
    if bow_word in (0, 0xFFFF):
        flags |= ClampFlag.BOW_SATURATED
    return LawResult(deltas[0], deltas[1], iu, iw1, iw2, flags, y)


# ----------------------------------------------------------------------------------------- the heading law

def wrapped_counts(word: int) -> int:
    """A 16-bit difference of binary-angle words as signed counts, -32768..32767 (-180..+180 deg)."""
    return ((word + 0x8000) & 0xFFFF) - 0x8000


@dataclass(frozen=True)
class HeadingResult:
    rudder: float           # rad, float64, saturated to the D/A range
    error_counts: int       # psi - psi_ordered wrapped and limited (heading counts)
    rate: float             # counts/s
    flags: ClampFlag        # HEADING_LIMITED, RUDDER_SATURATED

    @property
    def dac_word(self) -> int:
        return ch.RUDDER.word(self.rudder)


def heading_law(heading_history: Sequence[int], ordered_word: int, speed_word: int, sample_period: float,
                table: HeadingTable) -> HeadingResult:
    """The rudder order (rad) of heading.asm in float64: E = psi - psi_ordered wrapped to +-180 deg and cut to
    +-HEADING_LIMIT_COUNTS, R = the 5-point derivative of the heading history (oldest first, the last this
    sample's word; differences taken modulo a turn), dr = (F(psi) E + F(r) R) LSB / c_r with F of the row IU
    of `speed_word`; F(v) is not applied (v is not measured)."""
    if len(heading_history) != ch.HISTORY:
        raise ValueError(f"the derivative needs {ch.HISTORY} samples, got {len(heading_history)}")
    newest = heading_history[-1]
    error, flags = limit(wrapped_counts(newest - ordered_word), ch.HEADING_LIMIT_COUNTS, True,
                         ClampFlag.HEADING_LIMITED)
    total = sum(w * wrapped_counts(y - newest) for w, y in zip(ch.DERIVATIVE_WEIGHTS, heading_history))
    rate_counts = total / (ch.DERIVATIVE_DIVISOR * sample_period)
    iu, _ = table_index(speed_word)
    f = table.ff[iu - 1]
    raw = (float(f[2]) * error + float(f[1]) * rate_counts) * ch.HEADING_LSB / table.c_r
    low, high = ch.RUDDER.range
    rudder = min(max(raw, low), high)
    if ch.RUDDER.word(rudder) in (0, 0xFFFF):
        flags |= ClampFlag.RUDDER_SATURATED
    return HeadingResult(rudder, error, rate_counts, flags)


# -------------------------------------------------------------------------------------------- the trim loop

@dataclass(frozen=True)
class TrimResult:
    m_force: float          # filtered force mL after the pass (stern/bow D/A counts)
    m_moment: float         # filtered moment mM after the pass
    ballast_pump: float     # auxiliary tank pump order (fraction of rated flow), saturated to -1..1
    trim_pump: float        # trim pump order

    @property
    def dac_words(self) -> tuple[int, int]:
        """(ballast pump, trim pump) D/A words."""
        return ch.BALLAST_PUMP.word(self.ballast_pump), ch.TRIM_PUMP.word(self.trim_pump)


def trim_update(m_force: float, m_moment: float, stern_word: int, bow_word: int, speed_word: int,
                constants: dict[str, list[float]]) -> TrimResult:
    """One pass of trim.asm in float64 from the filter state (mL, mM), this pass's plane D/A words and the
    speed word (its IU picks K_IU); `constants` as design.trim.rom_constants gives them."""
    ds, db = signed(stern_word), signed(bow_word)
    (a,), (dead,) = constants["TALPHA"], constants["TDEAD"]
    k = constants["TKIU"][table_index(speed_word)[0] - 1]
    out = []
    for m, (cs, cb) in ((m_force, constants["TCL"]), (m_moment, constants["TCM"])):
        m = m + a * ((cs * ds + cb * db) - m)
        beyond = abs(m) - dead
        counts = k * math.copysign(beyond, m) if beyond > 0.0 else 0.0
        low, high = ch.BALLAST_PUMP.range
        out.append((m, min(max(counts * ch.PUMP_LSB, low), high)))
    return TrimResult(out[0][0], out[1][0], out[0][1], out[1][1])
