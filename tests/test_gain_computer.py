"""The gain computer, the second 8080 (controller_fmu/gain_computer.py, firmware gain_computer.asm): its
FDIV and whole solutions bit for bit against the fp24 model, its schedule in emulated time, its state."""

from __future__ import annotations

import random
import tempfile
from pathlib import Path

import pytest

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.build.gain_computer_rom import clamped_inputs, gain_computer, program_for, rom
from controller_fmu.cpu import Machine8080
from controller_fmu.design import fp24_riccati as fr
from controller_fmu.gain_computer import CLOCK_HZ
from controller_fmu.gain_table import Variant

Z = ch.ZERO_WORD
SAMPLE = CLOCK_HZ // 2          # T-states per 0.5 s sample


def words(speed, c1, c2, iw1, iw2):
    return {"speed": Z + speed, "c1": Z + c1, "c2": Z + c2, "iw1": Z + iw1, "iw2": Z + iw2}


def random_words(rng: random.Random) -> dict[str, int]:
    """Input words across and beyond the clamps (speed 0-20 kn and negative, c 6-14, iw 0-6)."""
    return words(rng.choice([rng.randint(-500, 20000), rng.randint(1000, 18000)]),
                 rng.randint(6 * 1024, 14 * 1024), rng.randint(6 * 1024, 14 * 1024),
                 rng.randint(0, 6), rng.randint(0, 6))


def model_solution(program, memory, w):
    for k, v in enumerate(clamped_inputs(w)):
        memory[program.inputs + 3 * k:program.inputs + 3 * k + 3] = fp24.from_float(v)
    fr.run_program(program, memory)
    return bytes(memory[program.post:program.post + 24])


def test_fdiv_on_the_8080_is_the_model():
    image, sym = rom(Variant.THESIS)
    m = Machine8080(image)
    rng = random.Random(5)
    cases = [(fp24.pack(rng.randint(0, 1), rng.randint(0x8000, 0xFFFF), rng.randint(0, 127)),
              fp24.pack(rng.randint(0, 1), rng.randint(0x8000, 0xFFFF), rng.randint(0, 127)))
             for _ in range(400)]
    big, tiny, one = fp24.pack(0, 0xFFFF, 127), fp24.pack(1, 0x8000, 0), fp24.from_float(1.0)
    cases += [(big, tiny), (tiny, big), (one, fp24.ZERO), (tiny, fp24.ZERO), (fp24.ZERO, one),
              (fp24.ZERO, fp24.ZERO), (fp24.pack(0, 0xFFFF, 64), fp24.pack(0, 0x8000, 64)),
              (fp24.pack(0, 0x8000, 0), fp24.pack(0, 0x8001, 64)), (fp24.pack(0, 0x8001, 0), fp24.pack(0, 0x8000, 65))]
    for x, y in cases:
        m.write(0x9000, x + y)
        m.hl, m.de, m.bc = 0x9000, 0x9003, 0x9006
        m.call(sym["FDIV"], 10_000)
        assert m.read(0x9006, 3) == fp24.fdiv(x, y), (x.hex(), y.hex())


@pytest.mark.parametrize("variant", list(Variant))
def test_solutions_are_the_fp24_model_bit_for_bit(variant):
    """Reset (cold start) and two more input changes; each posted set and K^ equal the model's bytes."""
    program, gc = program_for(variant), gain_computer(variant)
    memory = fr.fresh_memory(program)
    rng = random.Random(len(variant.value))
    now = 0
    for _ in range(3):
        w = random_words(rng)
        gc.sample(now, w)
        assert gc.busy(now)
        now = gc.post_due
        gc.advance(now)
        assert gc.gains() == model_solution(program, memory, w)
        k = program.k_hat()
        assert gc.machine.read(k[0], 3 * len(k)) == bytes(memory[k[0]:k[0] + 3 * len(k)])


def test_schedule_previous_gains_until_the_solution_is_posted():
    gc = gain_computer(Variant.THESIS)
    first = words(15000, 10240, 10240, 3, 3)
    gc.sample(0, first)
    assert gc.gains() is None and gc.busy(0) and gc.post_due > SAMPLE     # seconds, not one sample
    t = 0
    while gc.busy(t):
        t += SAMPLE
        gc.sample(t, first)
    assert gc.solutions == 1 and gc.last_solution_t_states > SAMPLE
    old = gc.gains()
    t += SAMPLE
    gc.sample(t, first)                       # the same inputs: no new solution, a short look
    assert not gc.busy(t) and gc.solutions == 1 and gc.clock - t < 2_000
    t += SAMPLE
    gc.sample(t, words(4000, 10240, 10240, 3, 3))    # a speed change: K^ of the thesis model does not
    assert gc.post_due - t < SAMPLE                  # depend on speed, one Newton step (< 0.5 s) suffices
    t += SAMPLE
    gc.sample(t, words(4000, 10240, 10240, 1, 3))            # a weight change takes seconds
    due = gc.post_due
    assert due > t + SAMPLE
    old = gc.gains()
    gc.sample(t + SAMPLE, words(4000, 9000, 10240, 1, 3))    # and a c1 change while it solves
    assert gc.gains() == old                                 # still the previous set
    gc.advance(due)
    assert gc.solutions == 3 and gc.gains() != old and gc.last_solution_t_states == due - t
    second = gc.gains()
    t2 = (due // SAMPLE + 1) * SAMPLE                        # the next sample after the post sees c1
    gc.sample(t2, words(4000, 9000, 10240, 1, 3))
    assert gc.busy(t2)
    gc.advance(gc.post_due)
    assert gc.solutions == 4 and gc.gains() != second


def test_state_restores_mid_solution_and_replays_bit_for_bit():
    a, b = gain_computer(Variant.FULL), gain_computer(Variant.FULL)
    a.sample(0, words(9000, 10240, 10240, 3, 3))
    a.sample(SAMPLE, words(9000, 10240, 10240, 3, 3))
    saved = a.save_state()
    b.restore_state(saved)
    for gc in (a, b):
        gc.advance(gc.post_due)
        t = (gc.clock // SAMPLE + 1) * SAMPLE
        gc.sample(t, words(2500, 11000, 9000, 5, 1))
        gc.advance(gc.post_due)
    assert a.save_state() == b.save_state() and a.solutions == 2
    with pytest.raises(Exception, match="gain computer state"):
        b.restore_state(b"nonsense")


@pytest.fixture(scope="module", params=list(ch.RateEstimator), ids=lambda e: e.value)
def control_roms(request, tmp_path_factory):
    """(table ROM, computed-gains ROM, the computed ROM's symbols, the table ROM's symbols) of the thesis
    gains for one rate estimator."""
    import json
    from controller_fmu.build.gain_computer_rom import computed_control_rom
    from controller_fmu.build.roms import build_roms
    out = tmp_path_factory.mktemp("roms")
    code, table_images = build_roms(out, request.param)
    computed = computed_control_rom(Variant.THESIS, out / "computed", request.param)
    stem = "controller_computed" + ("_kalman" if request.param is ch.RateEstimator.KALMAN else "")
    return (table_images[ch.GainVariant.THESIS], computed,
            json.loads((out / "computed" / f"{stem}.sym.json").read_text()), code.symbols)


def test_the_computed_gains_rom_is_the_table_rom_without_its_table_and_with_the_window_code(control_roms):
    """Byte for byte: the table ROM up to its table (code, kalman.asm for the Kalman one, constants), but for
    the 3 bytes at GSET (JMP GWIN); then gain_window.asm's code where the table began, then GZERO, 24 zero
    bytes (8 fp24 zeros), and the image ends: no gain table, for either gain variant."""
    from controller_fmu.build.gain_computer_rom import computed_control_rom
    table_rom, computed_rom, sym, table_sym = control_roms
    gset, gwin, gzero = sym["GSET"], sym["GWIN"], sym["GZERO"]
    assert gwin == sym["GAINS"] == table_sym["GAINS"] and len(table_rom) == table_sym["GEND"]
    assert "GEND" not in sym
    assert computed_rom[gset:gset + 3] == bytes((0xC3, gwin & 0xFF, gwin >> 8))       # JMP GWIN
    assert table_rom[gset] == 0x22                                                     # was SHLD GPTR
    assert computed_rom[:gset] + computed_rom[gset + 3:gwin] == table_rom[:gset] + table_rom[gset + 3:gwin]
    assert computed_rom[gzero:] == bytes(24) and gzero - gwin == 30
    assert len(computed_rom) == len(table_rom) - 24 * 450 + 30 + 24
    with tempfile.TemporaryDirectory() as tmp:            # no table: the full variant's image is the same
        assert computed_control_rom(Variant.FULL, Path(tmp), ch.RateEstimator(
            "kalman" if "KRATE" in sym else "lsq5")) == computed_rom


def test_the_control_cpu_gives_zero_orders_until_the_first_set_then_flies_on_the_window(control_roms):
    from controller_fmu.firmware_runner import ControllerMachine
    from controller_fmu.gain_computer import ComputedGainsController
    table_rom, computed_rom, _, table_sym = control_roms
    pair = ComputedGainsController(ControllerMachine(computed_rom), gain_computer(Variant.THESIS), SAMPLE)
    table = ControllerMachine(table_rom)
    # 150 ft deep, 10 ft above the order, pitch 2 deg, 12.3 kn (table row IU 12), c1 = 8.8 (the table
    # scales its c = 10 gains; the gain computer solves for c1 = 8.8: other orders)
    adc = [Z + 1800, Z + 572, Z + 12345, Z + 1920, Z, Z + 9000, Z + 10240, Z + 3, Z + 3]
    zero = ControllerMachine(table_rom)                  # the table ROM with zeros over the selected row
    row = (12 - 1) * 25 + 2 * 5 + 2
    gains_at = table_sym["GAINS"] + 24 * row
    zero.machine.write(gains_at, bytes(24))
    first = pair.sample(adc, True)
    assert not pair.computer.solutions
    assert first[:2] == zero.sample(adc, True)[:2] != table.sample(adc, True)[:2]   # zero gains: zero orders
    assert first[:2] == (Z, Z)                                        # the D/A words of a zero order
    while pair.computer.solutions == 0:
        last = pair.sample(adc, True)
    # the same pass on the table ROM with the posted set written over the row it selects
    table.machine.write(gains_at, pair.computer.gains())
    assert last[:2] == table.sample(adc, True)[:2] != first[:2]


def test_a_warm_start_that_does_not_converge_restarts_from_reset():
    """K^ negated (not stabilising) before a solution: after 16 steps without convergence the program
    starts again from the reset K^ and posts what a solution from reset gives."""
    program, gc = program_for(Variant.THESIS), gain_computer(Variant.THESIS)
    gc.sample(0, words(9000, 10240, 10240, 3, 3))
    gc.advance(gc.post_due)
    for a in program.k_hat():
        gc.machine.write(a, fp24.fneg(gc.machine.read(a, 3)))
    w = words(9000, 10240, 10240, 1, 3)
    t = (gc.clock // SAMPLE + 1) * SAMPLE
    gc.sample(t, w)
    gc.advance(gc.post_due)
    assert gc.machine.read(program.cells["retry"], 1) == b"\x01"           # one restart
    assert gc.gains() == model_solution(program, fr.fresh_memory(program), w)
    assert gc.last_solution_t_states > 16 * 400_000                       # the 16 failed steps took time


def _k_matrix(gc, program):
    import numpy as np
    k = np.zeros((4, 4))
    for (i, j), a in zip(fr.PAIRS, program.k_hat()):
        k[i, j] = k[j, i] = fp24.to_float(gc.machine.read(a, 3))
    return k


def test_a_warm_start_that_converges_to_a_wrong_fixed_point_is_not_accepted():
    """Full model, 1.0 kn -> 4.9 kn (points 462, 463 of the benchmark's sequence): Newton-Kleinman from the
    1 kn solution converges to an indefinite K^ with a positive diagonal (another ARE solution, not
    stabilising); the positive-definiteness test sends it back to reset, and what is posted is right."""
    import numpy as np
    from controller_fmu.build.gain_computer_rom import reference_gains
    from controller_fmu.gain_table import THESIS_SCHEDULE
    program, gc = program_for(Variant.FULL), gain_computer(Variant.FULL)
    gc.sample(0, words(1022, 12037, 8627, 4, 2))
    gc.advance(gc.post_due)
    assert np.linalg.eigvalsh(_k_matrix(gc, program)).min() > 0
    t = (gc.clock // SAMPLE + 1) * SAMPLE
    gc.sample(t, words(4951, 11890, 11621, 4, 2))
    gc.advance(gc.post_due)
    assert gc.machine.read(program.cells["retry"], 1) == b"\x01"           # restarted once
    assert gc.machine.read(program.cells["rejected"], 1) == b"\x00"
    assert np.linalg.eigvalsh(_k_matrix(gc, program)).min() > 0
    want = reference_gains(Variant.FULL, 4951, 11890, 11621, THESIS_SCHEDULE.w1[3], THESIS_SCHEDULE.w2[1])
    err = fr.order_error_bound(gc.gain_values(), want)
    corner = fr.order_error_bound(want, [0.0] * 8)
    assert max(e / c for e, c in zip(err, corner)) < 3e-4


def test_a_solution_that_fails_twice_is_rejected_and_the_previous_set_stays():
    """The reset K^ negated too: both attempts end on a K^ that is not positive definite; nothing new is
    posted (the previous set again, REJECTED = 1) and K^ goes back to the (here negated) reset value."""
    program, gc = program_for(Variant.THESIS), gain_computer(Variant.THESIS)
    gc.sample(0, words(9000, 10240, 10240, 3, 3))
    gc.advance(gc.post_due)
    before = gc.gains()
    for a in program.k_hat() + [program.cells[f"kreset{i}{j}"] for i, j in fr.PAIRS]:
        gc.machine.write(a, fp24.fneg(gc.machine.read(a, 3)))
    t = (gc.clock // SAMPLE + 1) * SAMPLE
    gc.sample(t, words(9000, 10240, 10240, 1, 3))
    gc.advance(gc.post_due)
    assert gc.machine.read(program.cells["rejected"], 1) == b"\x01"
    assert gc.gains() == before and gc.solutions == 2
    assert [gc.machine.read(a, 3) for a in program.k_hat()] == \
        [gc.machine.read(program.cells[f"kreset{i}{j}"], 3) for i, j in fr.PAIRS]
