"""fp24: the 8080 routines against the Python model bit for bit, the model against exact arithmetic."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller_fmu import fp24
from controller_fmu.cpu import Timing
from tests._cpu_helpers import Fp24Rig, near_partners, random_floats

BULK = 100_000
MAX = bytes([0xFF, 0xFF, 0x7F])
MIN = bytes([0x80, 0x00, 0x00])          # smallest magnitude: 2^-65
ONE = bytes([0x80, 0x00, 0x41])


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> Fp24Rig:
    return Fp24Rig(tmp_path_factory.mktemp("fp24"), timing=Timing.EMULATOR)


def exact(x: bytes) -> Fraction:
    sign, mantissa, exponent = fp24.unpack(x)
    return (-1) ** sign * Fraction(mantissa) * Fraction(2) ** (exponent - 64 - 16)


def round_exact(value: Fraction) -> bytes:
    """Independent reference: nearest float24, ties away from zero, saturate / flush like the library."""
    if value == 0:
        return fp24.ZERO
    magnitude = abs(value)
    e = math.floor(math.log2(magnitude.numerator) - math.log2(magnitude.denominator)) + 1
    while magnitude >= Fraction(2) ** e:
        e += 1
    while magnitude < Fraction(2) ** (e - 1):
        e -= 1
    scaled = magnitude / Fraction(2) ** (e - 16)          # in [2^15, 2^16)
    mantissa = math.floor(scaled + Fraction(1, 2))
    if mantissa == 0x10000:
        mantissa, e = 0x8000, e + 1
    return fp24.pack(int(value < 0), mantissa, e + 64)


def _rows(a: np.ndarray) -> list[bytes]:
    return [bytes(r) for r in a]


# --- the 8080 against the model, bulk ----------------------------------------------------------------------
@pytest.mark.parametrize("name", ["fadd", "fsub", "fmul"])
def test_binary_routines_bulk(rig: Fp24Rig, name: str) -> None:
    rng = np.random.default_rng({"fadd": 1, "fsub": 2, "fmul": 3}[name])
    x = random_floats(rng, BULK)
    y = near_partners(rng, x) if name != "fmul" else random_floats(rng, BULK)
    if name == "fmul":                    # half of the products near the exponent limits
        y[: BULK // 2, 2] = (y[: BULK // 2, 2] & 0x80) | (127 - (x[: BULK // 2, 2] & 0x7F)
                                                           + rng.integers(-3, 68, BULK // 2)).clip(0, 127)
    z, _ = rig.run(name, x, y)
    model = getattr(fp24, name)
    bad = [(a.hex(), b.hex(), c.hex()) for a, b, c in zip(_rows(x), _rows(y), _rows(z)) if model(a, b) != c]
    assert bad == []


@pytest.mark.parametrize("name", ["fneg", "fsgn"])
def test_unary_routines_bulk(rig: Fp24Rig, name: str) -> None:
    x = random_floats(np.random.default_rng(4), BULK, zero_fraction=0.05)
    z, _ = rig.run(name, x)
    if name == "fneg":
        assert [fp24.fneg(a) for a in _rows(x)] == _rows(z)
    else:
        assert [fp24.fsgn(a) & 0xFF for a in _rows(x)] == list(z[:, 0])


def test_fscale_bulk(rig: Fp24Rig) -> None:
    rng = np.random.default_rng(5)
    x = random_floats(rng, BULK)
    y = np.zeros((BULK, 3), np.uint8)
    n = rng.integers(-128, 128, BULK)
    y[:, 0] = n & 0xFF
    z, _ = rig.run("fscale", x, y)
    assert [fp24.fscale(a, int(k)) for a, k in zip(_rows(x), n)] == _rows(z)


def test_fcmp_bulk(rig: Fp24Rig) -> None:
    rng = np.random.default_rng(6)
    x = random_floats(rng, BULK, zero_fraction=0.05)
    y = near_partners(rng, x, spread=2)
    y[::7] = x[::7]                                        # equal operands
    z, _ = rig.run("fcmp", x, y)
    assert [fp24.fcmp(a, b) & 0xFF for a, b in zip(_rows(x), _rows(y))] == list(z[:, 0])


def test_ffloat_and_finteg_every_word(rig: Fp24Rig) -> None:
    words = np.arange(0x10000)
    x = np.zeros((0x10000, 3), np.uint8)
    x[:, 0], x[:, 1] = words & 0xFF, words >> 8
    floats, _ = rig.run("ffloat", x)
    assert _rows(floats) == [fp24.ffloat(int(w)) for w in words]
    assert all(exact(f) == int(w) - 0x8000 for f, w in zip(_rows(floats), words))
    back, _ = rig.run("finteg", floats)
    assert list(back[:, 0].astype(int) | back[:, 1].astype(int) << 8) == list(words)


def test_finteg_bulk(rig: Fp24Rig) -> None:
    rng = np.random.default_rng(7)
    x = random_floats(rng, BULK)
    x[:, 2] = (x[:, 2] & 0x80) | rng.integers(60, 84, BULK)   # around the interesting range
    z, _ = rig.run("finteg", x)
    got = list(z[:, 0].astype(int) | z[:, 1].astype(int) << 8)
    assert got == [fp24.finteg(a) for a in _rows(x)]


EDGES = [
    (ONE, ONE), (ONE, fp24.fneg(ONE)), (fp24.ZERO, ONE), (ONE, fp24.ZERO), (fp24.ZERO, fp24.ZERO),
    (bytes([0, 0x12, 0x80]), ONE),                       # "-0" with junk reads as zero
    (MAX, MAX), (MAX, fp24.fneg(MAX)), (MIN, MIN), (MIN, fp24.fneg(MIN)),
    (bytes([0xFF, 0xFF, 0x41]), bytes([0x80, 0x00, 0x31])),   # carry out of the mantissa, round up
    (bytes([0xFF, 0xFF, 0x41]), bytes([0x80, 0x00, 0x30])),
    (bytes([0x80, 0x00, 0x41]), bytes([0xFF, 0xFF, 0xB0])),   # 1 - tiny, d = 17 with sticky bits
    (bytes([0x80, 0x00, 0x41]), bytes([0x80, 0x01, 0xB0])),
    (bytes([0x80, 0x00, 0x41]), bytes([0xFF, 0xFF, 0xAF])),   # d = 18: no effect
    (bytes([0x80, 0x01, 0x41]), bytes([0x80, 0x00, 0xC1])),   # cancellation to one bit
    (bytes([0xC0, 0x00, 0x05]), bytes([0xBF, 0xFF, 0x85])),   # cancellation below the smallest exponent
    (bytes([0x80, 0x00, 0x00]), bytes([0xC0, 0x00, 0x80])),   # difference underflows
    (MAX, bytes([0x80, 0x00, 0x41])), (MIN, bytes([0x80, 0x00, 0x40])), (MIN, bytes([0xFF, 0xFF, 0x3F])),
    (bytes([0xFF, 0xFF, 0x40]), bytes([0xFF, 0xFF, 0x40])),   # product rounds up into the next binade
]


@pytest.mark.parametrize("x, y", EDGES, ids=[f"{a.hex()}-{b.hex()}" for a, b in EDGES])
def test_edge_cases(rig: Fp24Rig, x: bytes, y: bytes) -> None:
    for name in ("fadd", "fsub", "fmul"):
        z, _ = rig.run(name, np.frombuffer(x, np.uint8).reshape(1, 3), np.frombuffer(y, np.uint8).reshape(1, 3))
        expected = getattr(fp24, name)(x, y)
        assert bytes(z[0]) == expected, name
        if fp24.unpack(x)[1] and fp24.unpack(y)[1] or name != "fmul":
            reference = {"fadd": exact(x) + exact(y), "fsub": exact(x) - exact(y), "fmul": exact(x) * exact(y)}
            assert expected == round_exact(reference[name]), name


def test_edge_case_values() -> None:
    assert fp24.fadd(MAX, MAX) == MAX                      # overflow saturates
    assert fp24.fmul(MAX, bytes([0x80, 0x00, 0xC2])) == bytes([0xFF, 0xFF, 0xFF])
    assert fp24.fmul(MIN, bytes([0x80, 0x00, 0x40])) == fp24.ZERO   # 2^-65 / 2 flushes
    assert fp24.fsub(ONE, ONE) == fp24.ZERO
    assert fp24.to_float(MAX) == pytest.approx(9.2233e18, rel=1e-4)
    assert fp24.finteg(fp24.from_float(-40000.0)) == 0x0000 and fp24.finteg(fp24.from_float(40000.0)) == 0xFFFF
    assert fp24.finteg(fp24.from_float(2.5)) == 0x8003 and fp24.finteg(fp24.from_float(-2.5)) == 0x7FFD
    assert fp24.finteg(fp24.from_float(0.4)) == 0x8000


# --- the model against exact arithmetic --------------------------------------------------------------------
def test_model_is_correctly_rounded() -> None:
    rng = np.random.default_rng(8)
    x = random_floats(rng, 20_000)
    y = near_partners(rng, x)
    for a, b in zip(_rows(x), _rows(y)):
        assert fp24.fadd(a, b) == round_exact(exact(a) + exact(b)), (a.hex(), b.hex())
        assert fp24.fmul(a, b) == round_exact(exact(a) * exact(b)), (a.hex(), b.hex())


floats24 = st.builds(lambda h, l, e: bytes([h, l, e]), st.integers(0x80, 0xFF), st.integers(0, 0xFF),
                     st.integers(0, 0xFF)) | st.just(fp24.ZERO)
# operands whose exact results neither overflow nor underflow
moderate = st.builds(lambda h, l, s, e: bytes([h, l, s | e]), st.integers(0x80, 0xFF), st.integers(0, 0xFF),
                     st.sampled_from([0, 0x80]), st.integers(34, 94))


@settings(derandomize=True, max_examples=2000, deadline=None)
@given(moderate, moderate)
def test_relative_error_within_half_ulp(x: bytes, y: bytes) -> None:
    for result, reference in ((fp24.fadd(x, y), exact(x) + exact(y)), (fp24.fmul(x, y), exact(x) * exact(y))):
        if reference != 0 and result != fp24.ZERO:
            assert abs(exact(result) - reference) <= abs(reference) * Fraction(1, 2 ** 16)


@settings(derandomize=True, max_examples=1000, deadline=None)
@given(floats24, floats24)
def test_algebraic_properties(x: bytes, y: bytes) -> None:
    assert fp24.fadd(x, y) == fp24.fadd(y, x)
    assert fp24.fmul(x, y) == fp24.fmul(y, x)
    assert fp24.fsub(x, x) == fp24.ZERO
    assert fp24.fmul(x, ONE) == x
    assert fp24.fneg(fp24.fneg(x)) == x
    assert fp24.fcmp(x, y) == -fp24.fcmp(y, x)
    assert fp24.is_valid(fp24.fadd(x, y)) and fp24.is_valid(fp24.fmul(x, y))


@settings(derandomize=True, max_examples=1000, deadline=None)
@given(st.floats(min_value=-9e18, max_value=9e18, allow_nan=False))
def test_from_float_rounds_to_nearest(value: float) -> None:
    assert fp24.from_float(value) == round_exact(Fraction(value))
    assert fp24.from_float(fp24.to_float(fp24.from_float(value))) == fp24.from_float(value)


def test_from_float_refuses_nan() -> None:
    with pytest.raises(ValueError, match="nan"):
        fp24.from_float(float("nan"))
