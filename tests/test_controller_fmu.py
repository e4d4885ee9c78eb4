"""Controller8080.fmu through fmpy: limiter, table index, clamps, saturation, derivative, state, refusals, archive."""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from controller_fmu import channels as ch
from controller_fmu.channels import ClampFlag
from controller_fmu.build.roms import table_for
from controller_fmu.channels import AdcWords
from controller_fmu.design.reference_law import control_law
from orchestrator.fmu_instance import FmuCallError, FmuInstance

from fmu_common.thesis import SAMPLE_PERIOD as H, TRIM_DEPTH_FT, TRIM_SPEED_FTPS
from fmu_common.units import FT
THESIS_BOUND = 0.001190  # rad


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir) -> Path:
    return fmu_dir / "Controller8080.fmu"


@pytest.fixture
def ctl(controller_fmu):
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize()
        yield fmu


def step(fmu: FmuInstance, n: int = 1, **inputs) -> None:
    for name, value in inputs.items():
        fmu.set(name, value)
    for _ in range(n):
        fmu.do_step(fmu.time, H)


def level(fmu, depth_ft=TRIM_DEPTH_FT, speed_fts=TRIM_SPEED_FTPS, **more):
    """Inputs for a level boat at depth_ft with the given speed; extra inputs override."""
    base = dict(depth=depth_ft * FT, ordered_depth=depth_ft * FT, pitch=0.0, ordered_pitch=0.0,
                speed=speed_fts * FT)
    base.update(more)
    for name, value in base.items():
        fmu.set(name, value)


# ---------------------------------------------------------------------------------------------------------
def test_validates_and_simulates_alone_with_zero_orders(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []
    result = simulate_fmu(str(controller_fmu))
    assert result["time"][-1] == pytest.approx(60.0)
    assert np.all(result["stern_plane_order"] == 0.0) and np.all(result["bow_plane_order"] == 0.0)
    assert np.all(result["overrun"] == 0)
    assert result["table_index"][-1] == 15  # 25.34 ft/s / 1.689 ft/s = 15.003


def test_archive_holds_roms_listing_symbols_and_gain_tables(controller_fmu):
    with zipfile.ZipFile(controller_fmu) as z:
        names = set(z.namelist())
        for variant in ch.GainVariant:
            assert f"resources/controller_{variant.value}.bin" in names
            gains = json.loads(z.read(f"resources/gains_{variant.value}.json"))
            assert gains["variant"] == variant.value
        symbols = json.loads(z.read("resources/controller.sym.json"))
        assert {"START", "PASS", "GAINS", "RECIPC", "FLT24"} <= set(symbols)
        assert b"PASS:" in z.read("resources/controller.lst")
        rom = z.read("resources/controller_thesis.bin")
        assert len(rom) == symbols["GEND"] <= 0x4000
        assert z.read("resources/controller_full.bin")[:symbols["GAINS"]] == rom[:symbols["GAINS"]]


def test_outputs_follow_the_float64_law_through_the_fmu(controller_fmu):
    """A manoeuvring boat (smooth random trajectory), 200 steps, each checked against the reference law."""
    rng = np.random.default_rng(11)
    table = table_for(ch.GainVariant.THESIS)
    worst = 0.0
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"error_limiter": False})
        z, th, zdot, q = 100.0, 0.0, 0.0, 0.0
        dh, ph = [], []
        for k in range(200):
            zdot = float(np.clip(zdot + rng.normal(0, 0.3), -4, 4))
            q = float(np.clip(q + rng.normal(0, 0.004), -0.05, 0.05))
            z, th = z + zdot * H, th + q * H
            inputs = dict(depth=z * FT, pitch=th, speed=rng.uniform(3, 32) * FT, ordered_depth=(z + rng.uniform(-8, 8)) * FT,
                          ordered_pitch=th + rng.uniform(-0.1, 0.1), c1=rng.uniform(8, 12), c2=rng.uniform(8, 12),
                          iw1=int(rng.integers(1, 6)), iw2=int(rng.integers(1, 6)))
            step(fmu, **inputs)
            w = AdcWords(ch.DEPTH.word(inputs["depth"]), ch.PITCH.word(th), ch.SPEED.word(inputs["speed"]),
                         ch.DEPTH.word(inputs["ordered_depth"]), ch.PITCH.word(inputs["ordered_pitch"]),
                         ch.C1.word(inputs["c1"]), ch.C2.word(inputs["c2"]), inputs["iw1"] + 0x8000,
                         inputs["iw2"] + 0x8000, False)
            assert fmu.get("adc_depth") == w.depth and fmu.get("adc_pitch") == w.pitch
            dh = (dh or [w.depth] * 5)[-4:] + [w.depth] if k else [w.depth] * 5
            ph = (ph or [w.pitch] * 5)[-4:] + [w.pitch] if k else [w.pitch] * 5
            ref = control_law(w, dh, ph, H, table)
            worst = max(worst, abs(fmu.get("stern_plane_order") - ref.stern),
                        abs(fmu.get("bow_plane_order") - ref.bow))
            assert fmu.get("dac_stern") == round(fmu.get("stern_plane_order") / ch.DAC_LSB) + 0x8000
    assert worst <= THESIS_BOUND


def test_limiter_cuts_depth_and_pitch_errors(controller_fmu):
    for limiter in (True, False):
        with FmuInstance(controller_fmu) as fmu:
            fmu.initialize(parameters={"error_limiter": limiter})
            orders = {}
            for err_ft in (3.9, 4.0, 4.1, 20.0):
                level(fmu, depth_ft=100.0 + err_ft, ordered_depth=100.0 * FT)
                step(fmu, 6)  # history full of the same depth: rate 0
                orders[err_ft] = fmu.get("stern_plane_order")
                flagged = bool(fmu.get("clamp_flags") & ClampFlag.DEPTH_LIMITED)
                assert flagged == (limiter and err_ft > 4.0)
            if limiter:
                assert orders[4.1] == orders[4.0] == orders[20.0] != orders[3.9]
            else:
                assert orders[20.0] / orders[4.0] == pytest.approx(5.0, rel=1e-3)
            level(fmu, pitch=math.radians(25.0))
            step(fmu, 6)
            assert bool(fmu.get("clamp_flags") & ClampFlag.PITCH_LIMITED) == limiter


@pytest.mark.parametrize("speed_fts, iu, flag", [
    (0.0, 1, ClampFlag.SPEED_LOW), (1.6880, 1, ClampFlag.SPEED_LOW), (1.6891, 1, 0), (3.377, 1, 0),
    (3.3785, 2, 0), (25.34, 15, 0), (30.40, 17, 0), (30.405, 18, 0), (32.09, 18, 0),
    (32.095, 18, ClampFlag.SPEED_HIGH), (50.0, 18, ClampFlag.SPEED_HIGH), (-3.0, 1, ClampFlag.SPEED_LOW)])
def test_table_index_boundaries_and_clamping(ctl, speed_fts, iu, flag):
    level(ctl, speed_fts=speed_fts)
    step(ctl)
    assert ctl.get("table_index") == iu
    assert ctl.get("clamp_flags") & (ClampFlag.SPEED_LOW | ClampFlag.SPEED_HIGH) == flag


def test_weight_selectors_and_control_weights_are_clamped_and_flagged(ctl):
    level(ctl, depth_ft=102.0, ordered_depth=100.0 * FT)
    ref = {}
    for iw1, iw2, c1, c2 in [(1, 5, 8.0, 12.0), (0, 9, 5.0, 40.0), (-7, 600, -3.0, 12.5)]:
        step(ctl, iw1=iw1, iw2=iw2, c1=c1, c2=c2)
        flags = ctl.get("clamp_flags")
        ref.setdefault("orders", (ctl.get("stern_plane_order"), ctl.get("bow_plane_order")))
        assert (ctl.get("stern_plane_order"), ctl.get("bow_plane_order")) == ref["orders"]
        expected = (ClampFlag.IW1 if not 1 <= iw1 <= 5 else 0) | (ClampFlag.IW2 if not 1 <= iw2 <= 5 else 0) \
            | (ClampFlag.C1 if not 8 <= c1 <= 12 else 0) | (ClampFlag.C2 if not 8 <= c2 <= 12 else 0)
        assert flags & 0x3C == expected


def test_orders_saturate_at_the_dac_range(ctl):
    ctl.set("error_limiter", False)
    level(ctl, depth_ft=400.0, ordered_depth=100.0 * FT)
    step(ctl, 6)
    stern, bow = ctl.get("dac_stern"), ctl.get("dac_bow")
    assert {stern, bow} <= {0, 0xFFFF}
    assert ctl.get("clamp_flags") & (ClampFlag.STERN_SATURATED | ClampFlag.BOW_SATURATED) == \
        ClampFlag.STERN_SATURATED | ClampFlag.BOW_SATURATED
    assert abs(ctl.get("stern_plane_order")) >= 7.9997


def test_rate_of_a_constant_descent_drives_the_planes(ctl):
    """1 ft/s descent at the ordered depth: only the rate term acts once 5 samples exist."""
    table = table_for(ch.GainVariant.THESIS)
    z = 100.0
    for _ in range(8):
        level(ctl, depth_ft=z, ordered_depth=z * FT)
        step(ctl)
        z += 1.0 * H
    f = table.ff[15 - 1, 3 - 1, 3 - 1]
    expected = f[1, 0] * 1.0 / 10.0   # F(2,1) * 1 ft/s / c1 (the inch quantisation is below 0.1 %)
    assert ctl.get("stern_plane_order") == pytest.approx(expected, rel=2e-3, abs=5e-4)


def test_state_rollback_replays_bit_for_bit(ctl):
    level(ctl, depth_ft=103.0, ordered_depth=100.0 * FT)
    step(ctl, 3)
    state = ctl.get_state()
    seen = []
    for _ in range(4):
        step(ctl, depth=(104.0 + len(seen)) * FT)
        seen.append((ctl.get("dac_stern"), ctl.get("dac_bow"), ctl.get("cycles")))
    ctl.set_state(state)
    ctl.time -= 4 * H
    assert ctl.get("cycles") != 0
    replay = []
    for _ in range(4):
        step(ctl, depth=(104.0 + len(replay)) * FT)
        replay.append((ctl.get("dac_stern"), ctl.get("dac_bow"), ctl.get("cycles")))
    assert replay == seen
    ctl.free_state(state)


def test_wrong_step_size_and_bad_parameters_are_refused(controller_fmu):
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize()
        with pytest.raises(FmuCallError, match="differs from sample_period"):
            fmu.do_step(0.0, 0.25)
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"gains": "optimal"})
        with pytest.raises(FmuCallError, match="'gains' = 'optimal' is unknown"):
            fmu.do_step(0.0, H)
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"rate_estimator": "ekf"})
        with pytest.raises(FmuCallError, match="'rate_estimator' = 'ekf' is unknown; use one of 'lsq5', 'kalman'"):
            fmu.do_step(0.0, H)
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"firmware": "/nonexistent/rom.bin"})
        with pytest.raises(FmuCallError, match="no such ROM image"):
            fmu.do_step(0.0, H)


def test_runaway_firmware_is_refused_and_the_machine_restored(controller_fmu, tmp_path):
    # RST 7 spins at 0050H while the depth word's high byte is not 80H (depth outside 0..255 in), else
    # EI / HLT; reset does EI / HLT at 0040H.
    rom = bytearray(0x5C)
    rom[0:3] = bytes([0xC3, 0x40, 0x00])                                     # JMP 0040
    rom[0x38:0x3B] = bytes([0xC3, 0x50, 0x00])                               # JMP 0050
    rom[0x40:0x45] = bytes([0xFB, 0x76, 0xC3, 0x40, 0x00])                   # EI, HLT, JMP 0040
    rom[0x50:0x5C] = bytes([0xDB, 0x01, 0xFE, 0x80, 0xC2, 0x50, 0x00,       # IN 01, CPI 80, JNZ 0050
                            0xFB, 0x76, 0xC3, 0x40, 0x00])                   # EI, HLT, JMP 0040
    path = tmp_path / "runaway.bin"
    path.write_bytes(bytes(rom))
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"firmware": str(path)})
        step(fmu, depth=0.0)                    # halts: the run is under way
        for _ in range(2):  # refused twice in a row: the machine was restored, not left spinning
            with pytest.raises(FmuCallError, match="doStep.*discard.*exceeded its budget"):
                step(fmu, depth=100 * FT)
        step(fmu, depth=0.0)                    # and it serves the next good sample
        assert fmu.get("cycles") > 0
    with FmuInstance(controller_fmu) as fmu:    # a run whose first pass runs away cannot start: fatal
        fmu.initialize(parameters={"firmware": str(path)})
        with pytest.raises(FmuCallError, match="doStep.*fatal.*exceeded its budget"):
            step(fmu, depth=100 * FT)


def test_overrun_and_compute_time_follow_the_clock(controller_fmu):
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"clock_frequency": 50e3, "exact_timing": True})
        step(fmu)
        cycles = fmu.get("cycles")
        assert fmu.get("compute_time") == pytest.approx(cycles / 50e3)
        assert fmu.get("overrun") == (cycles / 50e3 > H)
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize(parameters={"clock_frequency": 2e6})
        step(fmu)
        assert not fmu.get("overrun") and fmu.get("compute_time") < 0.03


def test_reader_and_writer_keep_the_order_of_names_across_types(controller_fmu):
    """FmuInstance.reader/writer (the master's loop) agree with get/set one by one, in the order asked."""
    with FmuInstance(controller_fmu) as fmu:
        fmu.initialize()
        fmu.writer(["iw1", "depth", "c1", "iw2"])([4, 101.0 * FT, 9.5, 2])
        assert [fmu.get(n) for n in ("iw1", "depth", "c1", "iw2")] == [4, 101.0 * FT, 9.5, 2]
        step(fmu)
        names = ["overrun", "stern_plane_order", "cycles", "compute_time", "table_index"]
        read = fmu.reader(names)
        assert read() == [int(fmu.get(n)) if n == "overrun" else fmu.get(n) for n in names]
        assert read()[2] > 0
        with pytest.raises(FmuCallError, match="Controller8080: no variable named 'nope'"):
            fmu.reader(["depth", "nope"])
        with pytest.raises(FmuCallError, match="firmware is a String"):
            fmu.writer(["firmware"])
