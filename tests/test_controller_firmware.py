"""The controller firmware in-process (Machine8080 calls, many passes per session) against the float64 law."""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
import pytest

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.channels import ClampFlag
from controller_fmu.cpu import Machine8080, Timing
from controller_fmu.build.roms import build_roms, rom_gains, table_for
from controller_fmu.firmware_runner import ControllerMachine
from controller_fmu.channels import AdcWords
from controller_fmu.design.reference_law import control_law, rate
from fmu_common.thesis import SAMPLE_PERIOD as H, TRIM_DEPTH_FT, TRIM_SPEED_FTPS
from fmu_common.units import FT

THESIS_BOUND = 0.001190  # rad, thesis section III.B.2: max |De| of the 16-bit floating point law


@pytest.fixture(scope="module")
def roms(tmp_path_factory):
    code, images = build_roms(tmp_path_factory.mktemp("rom"))
    return code, images


def fresh(roms, variant=ch.GainVariant.THESIS, timing=Timing.EMULATOR, h=H) -> ControllerMachine:
    return ControllerMachine(roms[1][variant], h, timing)


def words(depth_ft=TRIM_DEPTH_FT, pitch_rad=0.0, speed_fts=TRIM_SPEED_FTPS, zord_ft=TRIM_DEPTH_FT, pord_rad=0.0,
          c1=10.0, c2=10.0, iw1=3, iw2=3, limiter=True) -> AdcWords:
    return AdcWords(ch.DEPTH.word(depth_ft * FT), ch.PITCH.word(pitch_rad), ch.SPEED.word(speed_fts * FT),
                    ch.DEPTH.word(zord_ft * FT), ch.PITCH.word(pord_rad), ch.C1.word(c1), ch.C2.word(c2),
                    iw1 + ch.ZERO_WORD, iw2 + ch.ZERO_WORD, limiter)


def bare(roms) -> Machine8080:
    """The ROM on a machine that has not been reset: for calling single subroutines."""
    return Machine8080(roms[1][ch.GainVariant.THESIS], timing=Timing.EMULATOR)


def set_history(cm: ControllerMachine, symbols, depth_words, pitch_words) -> None:
    """Put the four older samples in the histories so that the next pass appends the fifth."""
    for base, older in ((symbols["HISTZ"], depth_words), (symbols["HISTT"], pitch_words)):
        data = b"".join(((w - ch.ZERO_WORD) & 0xFFFF).to_bytes(2, "little") for w in [0x8000, *older])
        cm.machine.write(base, data)
    cm.machine.write(symbols["NSAMP"], b"\x01")


# ---------------------------------------------------------------------------------------------------------
def test_derivative_weights_are_the_least_squares_quadratic_slope_at_the_newest_point():
    # Fit a quadratic to x = 0..4 in exact arithmetic and differentiate at x = 4: weights * 70.
    x = [Fraction(i) for i in range(5)]
    a = [[xi ** p for p in range(3)] for xi in x]
    ata = [[sum(a[k][i] * a[k][j] for k in range(5)) for j in range(3)] for i in range(3)]
    # solve (A^T A) c = A^T e_m for each unit vector (Gauss-Jordan in Fractions): slope at 4 = c1 + 8 c2
    weights = []
    for m in range(5):
        aug = [row[:] + [a[m][i]] for i, row in enumerate(ata)]
        for col in range(3):
            pivot = aug[col][col]
            aug[col] = [v / pivot for v in aug[col]]
            for r in range(3):
                if r != col:
                    factor = aug[r][col]
                    aug[r] = [vr - factor * vc for vr, vc in zip(aug[r], aug[col])]
        c = [aug[i][3] for i in range(3)]
        weights.append((c[1] + 8 * c[2]) * ch.DERIVATIVE_DIVISOR)
    assert [int(w) for w in weights] == list(ch.DERIVATIVE_WEIGHTS)
    assert all(w == int(w) for w in weights)
    # exact for quadratics, in Python (h = 0.5 s)
    for c0, c1, c2 in [(3, -2, 0.5), (0, 0, 1), (-7, 4, -3)]:
        samples = [c0 + c1 * (k * H) + c2 * (k * H) ** 2 for k in range(5)]
        slope = sum(w * y for w, y in zip(ch.DERIVATIVE_WEIGHTS, samples)) / (70 * H)
        assert slope == pytest.approx(c1 + 2 * c2 * 4 * H, abs=1e-12)


@pytest.mark.parametrize("h", [0.5, 0.25, 1.0])
def test_derivative_is_exact_for_quadratics_on_the_8080(roms, h):
    """Integer-valued quadratics sampled by the A/D: the rate the 8080 feeds the law equals the exact slope."""
    code = roms[0]
    cm = fresh(roms, h=h)
    rng = np.random.default_rng(7)
    for _ in range(40):
        c0, c1, c2 = int(rng.integers(-3000, 3000)), int(rng.integers(-400, 400)), int(rng.integers(-60, 60))
        counts = [c0 + c1 * k + c2 * k * k for k in range(5)]   # depth counts (inches) at k = 0..4
        exact = (c1 + 2 * c2 * 4) / h                            # counts/s at the newest sample
        dw = [ch.ZERO_WORD + c for c in counts]
        pw = [ch.ZERO_WORD - c for c in counts]
        set_history(cm, code.symbols, dw[:4], pw[:4])
        w = words()
        cm.sample(*AdcWords(dw[4], pw[4], w.speed, w.ordered_depth, w.ordered_pitch, w.c1, w.c2, w.iw1, w.iw2).sample())
        y = cm.machine.read(code.symbols["YV"], 12)
        depth_rate, pitch_rate = fp24.to_float(y[3:6]), fp24.to_float(y[9:12])
        assert rate(dw, h) == pytest.approx(exact, rel=1e-12)
        # fp24: S exact in 24-bit integers, float(S) and S*K each rounded once (<= 2^-16 relative)
        assert depth_rate == pytest.approx(exact, rel=3 * 2.0 ** -16, abs=1e-9)
        assert pitch_rate == pytest.approx(-exact, rel=3 * 2.0 ** -16, abs=1e-9)


def test_first_sample_fills_the_history_so_the_first_rates_are_zero(roms):
    code = roms[0]
    cm = fresh(roms)
    cm.sample(*words(depth_ft=250.0, pitch_rad=0.2).sample())
    y = cm.machine.read(code.symbols["YV"], 12)
    assert y[3:6] == fp24.ZERO and y[9:12] == fp24.ZERO
    hist = cm.machine.read(code.symbols["HISTZ"], 10)
    assert len(set(hist[i:i + 2] for i in range(0, 10, 2))) == 1


def test_flt24_and_imac_are_exact_integer_conversions(roms):
    """FLT24 (24-bit integer -> fp24, round to nearest) and IMAC (ACC += DE * A) against Python."""
    m, s = bare(roms), roms[0].symbols
    rng = np.random.default_rng(3)
    values = [0, 1, -1, 0x7FFFFF, -0x800000, 65535, 65536, -65536, 0x1FFFF, 12345678 - 2 ** 23]
    values += [int(v) for v in rng.integers(-2 ** 23, 2 ** 23, 300)]
    values += [int(v) for v in rng.integers(-300, 300, 100)]
    for v in values:
        m.write(s["ACC"], (v & 0xFFFFFF).to_bytes(3, "little"))
        m.bc = s["TMP1"]
        m.call(s["FLT24"], 10_000)
        assert m.read(s["TMP1"], 3) == fp24.from_float(float(v)), v
    for _ in range(300):
        acc, de, a = int(rng.integers(-2 ** 22, 2 ** 22)), int(rng.integers(-32768, 32768)), int(
            rng.integers(-127, 128))
        m.write(s["ACC"], (acc & 0xFFFFFF).to_bytes(3, "little"))
        m.de, m.a = de & 0xFFFF, a & 0xFF
        m.call(s["IMAC"], 10_000)
        got = int.from_bytes(m.read(s["ACC"], 3), "little")
        assert got == (acc + de * a) & 0xFFFFFF


def test_reciprocal_of_c_is_correctly_rounded(roms):
    m, s = bare(roms), roms[0].symbols
    for counts in [*range(ch.C_MIN_COUNTS, ch.C_MAX_COUNTS + 1, 7), ch.C_MAX_COUNTS]:
        m.hl, m.de, m.bc = counts + ch.ZERO_WORD, 0, s["RECIP1"]
        m.call(s["RECIPC"], 20_000)
        assert m.read(s["RECIP1"], 3) == fp24.from_float(1.0 / counts), counts


def test_gain_table_in_rom_is_the_scaled_float64_table(roms):
    code, images = roms
    for variant in ch.GainVariant:
        g = rom_gains(table_for(variant)).reshape(-1)
        start = code.symbols["GAINS"]
        blob = images[variant][start:start + 3 * len(g)]
        assert len(blob) == 10_800
        idx = np.random.default_rng(1).integers(0, len(g), 200)
        for i in idx:
            assert blob[3 * i:3 * i + 3] == fp24.from_float(float(g[i]))
        assert images[variant][start + 3 * len(g):] == b""  # the table ends the ROM: nothing read beyond


# ---------------------------------------------------------------------------------------------------------
def random_operating_points(rng: np.random.Generator, n: int):
    """Across the envelope: speed 0-35 ft/s, errors across and beyond the limiter, pitch +-30 deg,
    c 8-12, iw 1..5, both limiter settings; histories: smooth trajectories (rates, curvature) of a boat."""
    for _ in range(n):
        depth = rng.uniform(20.0, 1500.0)                                   # ft
        pitch = math.radians(rng.uniform(-30.0, 30.0))
        ez = rng.choice([rng.uniform(-6.0, 6.0), rng.uniform(-60.0, 60.0)])  # ft
        et = math.radians(rng.choice([rng.uniform(-15.0, 15.0), rng.uniform(-40.0, 40.0)]))
        zdot, zddot = rng.uniform(-5.0, 5.0), rng.uniform(-1.0, 1.0)        # ft/s, ft/s^2
        qdot, qddot = math.radians(rng.uniform(-3.0, 3.0)), math.radians(rng.uniform(-1.0, 1.0))
        t = (np.arange(5) - 4) * H
        zs = depth + zdot * t + zddot * t * t / 2 + rng.normal(0, 0.05, 5)
        ts = pitch + qdot * t + qddot * t * t / 2 + rng.normal(0, 2e-4, 5)
        dw = [ch.DEPTH.word(z * FT) for z in zs]
        pw = [ch.PITCH.word(x) for x in ts]
        w = AdcWords(dw[4], pw[4], ch.SPEED.word(rng.uniform(0.0, 35.0) * FT),
                     ch.DEPTH.word((zs[4] - ez) * FT), ch.PITCH.word(ts[4] - et),
                     ch.C1.word(rng.uniform(8.0, 12.0)), ch.C2.word(rng.uniform(8.0, 12.0)),
                     int(rng.integers(1, 6)) + ch.ZERO_WORD, int(rng.integers(1, 6)) + ch.ZERO_WORD,
                     bool(rng.integers(0, 2)))
        yield w, dw, pw


@pytest.mark.parametrize("variant", list(ch.GainVariant))
def test_firmware_matches_the_float64_law_within_the_thesis_bound(roms, variant, record_property):
    code = roms[0]
    cm = fresh(roms, variant)
    table = table_for(variant)
    rng = np.random.default_rng(20240 + len(variant.value))
    n, worst, unsaturated, worst_point = 6000, 0.0, 0, None
    for w, dw, pw in random_operating_points(rng, n):
        set_history(cm, code.symbols, dw[:4], pw[:4])
        got = cm.sample(*w.sample())
        ref = control_law(w, dw, pw, H, table)
        diff = max(abs(got.stern - ref.stern), abs(got.bow - ref.bow))
        if diff > worst:
            worst, worst_point = diff, (w, ref)
        assert got.iu == ref.iu
        assert got.flags & ~(ClampFlag.STERN_SATURATED | ClampFlag.BOW_SATURATED) == \
            ref.flags & ~(ClampFlag.STERN_SATURATED | ClampFlag.BOW_SATURATED)
        unsaturated += not (ref.flags & (ClampFlag.STERN_SATURATED | ClampFlag.BOW_SATURATED))
    record_property("max_abs_De_rad", worst)
    print(f"\n{variant.value}: {n} points ({unsaturated} with neither plane saturated), "
          f"max |De| = {worst:.6f} rad (thesis bound {THESIS_BOUND} rad)")
    assert unsaturated > n // 3, "the envelope should exercise the unsaturated law"
    assert worst <= THESIS_BOUND, worst_point


def test_pass_timing_fits_well_inside_the_sample_period(roms):
    """Data-sheet T-states per pass over random points: min, mean, max, and the shortest sample period."""
    code = roms[0]
    cm = fresh(roms, timing=Timing.DATASHEET)
    emu = fresh(roms, timing=Timing.EMULATOR)
    costs, emu_costs = [], []
    for w, dw, pw in random_operating_points(np.random.default_rng(5), 300):
        for machine, sink in ((cm, costs), (emu, emu_costs)):
            set_history(machine, code.symbols, dw[:4], pw[:4])
            sink.append(machine.sample(*w.sample()).t_states)
    costs = np.array(costs)
    shortest = costs.max() / 2e6
    print(f"\nT-states per pass (data sheet): min {costs.min()}, mean {costs.mean():.0f}, max {costs.max()}; "
          f"z80 counts mean {np.mean(emu_costs):.0f}; shortest sample period at 2 MHz {shortest * 1e3:.1f} ms")
    assert costs.max() < 48_000
    assert np.all(np.array(emu_costs) >= costs)  # the z80 counts only add T-states
    assert shortest < H


ANALOGUE = (ch.DEPTH, ch.PITCH, ch.SPEED, ch.ORDERED_DEPTH, ch.ORDERED_PITCH, ch.C1, ch.C2)


def convention_cases(channel):
    """(value, word) pairs from CONVENTIONS.md: word = 8000H + counts, counts = the nearest integer to
    value / LSB (halves away from zero), saturated to 0000H..FFFFH. Exact halves only where the LSB is a
    power of two, so that value / LSB is exactly k + 0.5."""
    exact_halves = math.frexp(channel.lsb)[0] == 0.5
    cases = [(0.0, 0x8000), (-0.0, 0x8000), (1e300, 0xFFFF), (-1e300, 0x0000)]
    for k in (0, 1, -1, 2, -2, 100, -100, 12345, -12345, 32767, -32768, 32768, -32769, 40000, -40000):
        for frac, counts in ((0.0, k), (0.3, k), (-0.3, k), (0.7, k + 1), (-0.7, k - 1),
                             *([(0.5, k + 1 if k >= 0 else k)] if exact_halves else [])):
            cases.append(((k + frac) * channel.lsb, min(max(0x8000 + counts, 0), 0xFFFF)))
    return cases


@pytest.mark.parametrize("channel", ANALOGUE, ids=lambda c: c.name)
def test_quantisation_follows_the_convention(channel):
    """Channel.word and the FMU's own quantisation (controller8080_fmu.adc_words), each against the rule."""
    from controller_fmu.controller8080_fmu import adc_words
    slot = ANALOGUE.index(channel)
    for value, word in convention_cases(channel):
        assert channel.word(value) == word, (value, word)
        values = [0.0] * len(ANALOGUE)
        values[slot] = value
        assert adc_words(*values, 0, 0)[slot] == word, (value, word)


def test_weight_selectors_are_offset_binary_integers():
    from controller_fmu.controller8080_fmu import adc_words
    for iw, word in ((3, 0x8003), (0, 0x8000), (-2, 0x7FFE), (40000, 0xFFFF), (-40000, 0x0000)):
        assert adc_words(*[0.0] * len(ANALOGUE), iw, iw)[-2:] == [word, word]


def test_words_go_to_the_ports_of_the_channel_table(roms):
    """Each A/D word at its channel's port (low byte) and port + 1 (high byte), the limiter at bit 0 of
    the switch port; AdcWords lists the words in the channel table's order."""
    assert tuple(f.name for f in dataclasses.fields(AdcWords))[:len(ch.INPUTS)] == tuple(c.name for c in ch.INPUTS)
    cm = fresh(roms)
    rng = np.random.default_rng(8)
    for limiter in (True, False, True):
        words = [int(w) for w in rng.integers(0, 0x10000, len(ch.INPUTS))]
        cm.present_words(words, limiter)
        ports = cm.machine.input_ports
        for channel, word in zip(ch.INPUTS, words):
            assert (ports[channel.port], ports[channel.port + 1]) == (word & 0xFF, word >> 8), channel.name
        assert ports[ch.SWITCH_PORT] & 1 == limiter
    for bad in ([0x10000] + [0x8000] * 8, [0x8000] * 8, [-1] + [0x8000] * 8):
        with pytest.raises(ValueError, match="nine words"):
            cm.present_words(bad, True)


def test_a_pass_reports_the_words_the_rom_wrote_at_the_output_ports(roms):
    cm = fresh(roms)
    for w, _dw, _pw in random_operating_points(np.random.default_rng(9), 30):
        got = cm.sample(*w.sample())
        out = cm.machine.output_ports
        assert got.stern_word == out[ch.STERN.port] | out[ch.STERN.port + 1] << 8
        assert got.bow_word == out[ch.BOW.port] | out[ch.BOW.port + 1] << 8
        assert got.flags == out[ch.FLAGS_PORT] | out[ch.FLAGS_PORT + 1] << 8 and isinstance(got.flags, ClampFlag)
        assert (got.iu, got.status) == (out[ch.IU_PORT], out[ch.STATUS_PORT])


# ---------------------------------------------------------------------------------------------------------
def test_rom_build_cli_writes_the_fmus_roms_bit_for_bit(fmu_dir, tmp_path):
    import subprocess
    import sys
    import zipfile
    out = tmp_path / "roms"
    cmd = [sys.executable, "-m", "controller_fmu.build.roms", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    fmu = zipfile.ZipFile(fmu_dir / "Controller8080.fmu")
    for name in ("controller_thesis.bin", "controller_full.bin", "controller.lst", "controller.sym.json"):
        assert (out / name).read_bytes() == fmu.read(f"resources/{name}"), name
    listing = (out / "controller.lst").read_text().splitlines()
    assert listing[0].split()[:4] == ["LINE", "ADDR", "BYTES", "T"]
    assert any(row[25:31].strip() == "11/5" for row in listing)          # T-states, taken/not taken
    # an output folder that cannot be made: exit 2, one line, no traceback
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    bad = subprocess.run(cmd[:-1] + [str(blocker)], capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.splitlines() == [f"roms: error: --out {blocker}: is a file, not a folder"]
