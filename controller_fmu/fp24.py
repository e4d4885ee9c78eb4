"""Reference model of the 8080 firmware's 3-byte floating point (controller_fmu/firmware/fp24.asm), bit for bit.

Format (CONVENTIONS.md): bytes [mantissa high, mantissa low, exponent]; 16-bit mantissa M normalized (bit 15
set) for every non-zero value; exponent byte bit 7 = sign, bits 0-6 = exponent biased by 64:
value = (-1)^s * (M / 2^16) * 2^(e - 64). Zero is 00 00 00 (an input with mantissa high byte 0 counts as zero).

Rounding: every routine rounds to nearest, ties away from zero, on the magnitude (error <= 1/2 ulp, relative
<= 2^-16). Overflow saturates to +-0xFFFF * 2^(127-64-16) (~9.2234e18); underflow (exponent below 0) flushes
to zero. Each function follows the assembly's steps (24-bit extended mantissas, guard byte, borrow-in sticky
bit) so the two agree bit for bit; the tests check both against exact arithmetic.
"""

from __future__ import annotations

import math

Float24 = bytes  # always 3 bytes

ZERO = bytes(3)
BIAS = 64
MAX_EXP = 127
SIGN = 0x80
ADD_ALIGN_LIMIT = 18  # exponent difference at which the smaller addend cannot change the rounded sum
INT_ZERO = 0x8000     # offset-binary zero of FLOAT/INTEG


def pack(sign: int, mantissa: int, exponent: int) -> Float24:
    """Normalized fields -> bytes, applying the overflow (saturate) and underflow (flush) rules."""
    if mantissa == 0 or exponent < 0:
        return ZERO
    if exponent > MAX_EXP:
        mantissa, exponent = 0xFFFF, MAX_EXP
    return bytes([mantissa >> 8, mantissa & 0xFF, (SIGN if sign else 0) | exponent])


def unpack(x: Float24) -> tuple[int, int, int]:
    """bytes -> (sign 0/1, mantissa, biased exponent); zero gives (0, 0, 0)."""
    if len(x) != 3:
        raise ValueError(f"a float24 has 3 bytes, not {len(x)}")
    if x[0] == 0:
        return 0, 0, 0
    return x[2] >> 7, x[0] << 8 | x[1], x[2] & 0x7F


def is_valid(x: Float24) -> bool:
    return x == ZERO or x[0] & 0x80 != 0


def to_float(x: Float24) -> float:
    sign, mantissa, exponent = unpack(x)
    return (-1.0) ** sign * math.ldexp(mantissa, exponent - BIAS - 16)


def from_float(value: float) -> Float24:
    """Nearest float24 (ties away from zero); saturates and flushes like the arithmetic."""
    if not math.isfinite(value):
        raise ValueError(f"{value} has no float24 representation")
    if value == 0.0:
        return ZERO
    frac, exp2 = math.frexp(abs(value))        # abs(value) = frac * 2^exp2, 0.5 <= frac < 1
    mantissa = math.floor(frac * 65536.0 + 0.5)  # exact in binary64 for the 17 bits involved
    exponent = exp2 + BIAS
    if mantissa == 0x10000:
        mantissa, exponent = 0x8000, exponent + 1
    return pack(value < 0, mantissa, exponent)


def _round24(sign: int, ext: int, exponent: int) -> Float24:
    """Round a 24-bit extended mantissa (bit 23 set) at bit 8, half away from zero."""
    mantissa = (ext >> 8) + (ext >> 7 & 1)
    if mantissa == 0x10000:
        mantissa, exponent = 0x8000, exponent + 1
    return pack(sign, mantissa, exponent)


def fadd(x: Float24, y: Float24) -> Float24:
    sx, mx, ex = unpack(x)
    sy, my, ey = unpack(y)
    if mx == 0:
        return bytes(y) if my else ZERO
    if my == 0:
        return bytes(x)
    if (ey, my) > (ex, mx):                    # X is the operand of larger magnitude
        sx, mx, ex, sy, my, ey = sy, my, ey, sx, mx, ex
    d = ex - ey
    if d >= ADD_ALIGN_LIMIT:
        return pack(sx, mx, ex)
    # Align Y to X's 24-bit grid (mantissa + guard byte), remembering whether bits fell off (sticky).
    full = my << 8
    aligned, sticky = full >> d, int(full & ((1 << d) - 1) != 0)
    big = mx << 8
    if sx == sy:
        ext = big + aligned
        if ext >> 24:                          # carry out: shift right, the dropped bit only floors
            ext >>= 1
            ex += 1
    else:
        ext = big - aligned - sticky           # floor of the exact difference on the 24-bit grid
        if ext == 0:
            return ZERO
        while not ext & 0x800000:
            ext <<= 1
            ex -= 1
    return _round24(sx, ext, ex)


def fneg(x: Float24) -> Float24:
    return ZERO if x[0] == 0 else bytes([x[0], x[1], x[2] ^ SIGN])


def fsub(x: Float24, y: Float24) -> Float24:
    return fadd(x, fneg(y))


def fmul(x: Float24, y: Float24) -> Float24:
    sx, mx, ex = unpack(x)
    sy, my, ey = unpack(y)
    if mx == 0 or my == 0:
        return ZERO
    product = mx * my                          # 2^30 <= product < 2^32
    exponent = ex + ey - BIAS
    if not product >> 31:
        product <<= 1
        exponent -= 1
    return _round24(sx ^ sy, product >> 8 & 0xFFFFFF, exponent)


def fscale(x: Float24, n: int) -> Float24:
    """x * 2^n (n in -128..127) by exponent adjustment, saturating / flushing."""
    if not -128 <= n <= 127:
        raise ValueError(f"scale {n} is not in -128..127")
    sign, mantissa, exponent = unpack(x)
    if mantissa == 0:
        return ZERO
    return pack(sign, mantissa, exponent + n)


def fcmp(x: Float24, y: Float24) -> int:
    """-1, 0 or 1 as x <, =, > y."""
    a, b = to_float(x), to_float(y)
    return (a > b) - (a < b)


def fsgn(x: Float24) -> int:
    """-1, 0 or 1: the sign of x."""
    return 0 if x[0] == 0 else (-1 if x[2] & SIGN else 1)


def ffloat(word: int) -> Float24:
    """FLOAT: 16-bit offset binary (0x8000 = 0) -> float24, exact."""
    if not 0 <= word <= 0xFFFF:
        raise ValueError(f"offset-binary word {word} is not in 0..0xFFFF")
    value = word - INT_ZERO
    if value == 0:
        return ZERO
    magnitude = abs(value)
    shift = 16 - magnitude.bit_length()
    return pack(value < 0, magnitude << shift, BIAS + 16 - shift)


def finteg(x: Float24) -> int:
    """INTEG: float24 -> 16-bit offset binary, rounded to nearest (ties away from zero), saturating to
    0x0000 (-32768) .. 0xFFFF (+32767)."""
    sign, mantissa, exponent = unpack(x)
    if mantissa == 0 or exponent < BIAS:       # |x| < 1/2 rounds to 0
        return INT_ZERO
    if exponent > BIAS + 15:
        return 0x0000 if sign else 0xFFFF
    shift = BIAS + 16 - exponent               # 1..17
    magnitude = (mantissa >> (shift - 1)) + 1 >> 1
    if sign:
        return max(INT_ZERO - magnitude, 0)
    return min(INT_ZERO + magnitude, 0xFFFF)


def fdiv(x: Float24, y: Float24) -> Float24:
    """x / y, the gain computer's FDIV (controller_fmu/firmware/gain_computer.asm): the quotient of the
    mantissas floored to 18 bits (restoring division), kept to 17, then rounded half away from zero (the
    17th bit of a floored quotient is the exact next bit, so this is the correctly rounded quotient).
    x / 0 saturates to +-0xFFFF * 2^47 with the sign of x (0 / 0 is 0)."""
    sx, mx, ex = unpack(x)
    sy, my, ey = unpack(y)
    if mx == 0:
        return ZERO
    if my == 0:
        return pack(sx, 0xFFFF, MAX_EXP + 1)
    q = (mx << 17) // my                       # 2^16 < q < 2^18
    exponent = ex - ey + BIAS
    if q >> 17:
        q >>= 1
        exponent += 1
    mantissa = (q + 1) >> 1
    if mantissa == 0x10000:
        mantissa, exponent = 0x8000, exponent + 1
    return pack(sx ^ sy, mantissa, exponent)


def magnitude_key(x: Float24) -> tuple[int, int, int]:
    """A key that orders float24 values by |x| (zero first): what the gain computer's PIVOT compares."""
    return x[2] & 0x7F, x[0], x[1]
