"""benchmarks/pass_profile.py's instruction-by-instruction replay: each traced pass gives the outputs and the
T-states of the same pass run at full speed (the tracer's counts come from controller_fmu.i8080's table, the
core's from its own tick counter), and its routine frames add up."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.pass_profile import CLASSES, Profile, instruction_class, routine_entries, trace_pass
from controller_fmu import channels as ch
from controller_fmu.build.roms import build_roms
from controller_fmu.cpu import Timing
from controller_fmu.firmware_runner import ControllerMachine
from controller_fmu.i8080 import OPCODES
from tests.test_controller_firmware import H, random_operating_points


@pytest.mark.parametrize("estimator", list(ch.RateEstimator))
def test_a_traced_pass_is_the_pass(tmp_path, estimator):
    code, images = build_roms(tmp_path, estimator)
    image = images[ch.GainVariant.THESIS]
    traced, plain = ControllerMachine(image, H, Timing.EMULATOR), ControllerMachine(image, H, Timing.EMULATOR)
    routines = routine_entries(code.symbols)
    assert {code.symbols[n] for n in ("FADD", "FMUL", "FRND", "MUL8", "RATE")} <= routines
    profile = Profile()
    for words, _, _ in random_operating_points(np.random.default_rng(11), 4):
        sample = words.sample()
        expected = plain.sample(*sample)
        assert trace_pass(traced, *sample, profile, routines) == (expected.stern_word, expected.bow_word,
                                                                  expected.t_states)
    total = sum(profile.z80.values()) + profile.acknowledge
    assert sum(profile.self_t.values()) + profile.acknowledge == total          # every T-state in one frame
    assert profile.inclusive_t[profile.vector] == total   # the pass frame spans all, from the acknowledge on
    assert all(profile.inclusive_t[e] >= t for e, t in profile.self_t.items())


def test_every_opcode_has_one_of_the_classes():
    assert {instruction_class(c) for c in OPCODES} == set(CLASSES)
    assert instruction_class(0xCD) == "calls/returns" and instruction_class(0xC2) == "jumps"   # CALL, JNZ
    assert instruction_class(0xCE) == "arithmetic/logic" and instruction_class(0x17) == "rotates"  # ACI, RAL
