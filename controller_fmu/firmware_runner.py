"""The controller ROM on a Machine8080, driven one sampling interrupt at a time (used by the FMU and tests).

`ControllerMachine(image)` resets the machine (START runs to its first HLT), writes K = 1/(70 h) for the
sample period into RAM at channels.RAM_RATE_SCALE, and `sample(words, limiter)` presents the nine A/D words
and the limiter switch, raises RST 7 and runs the pass to its HLT within channels.PASS_BUDGET T-states
(`sample(*adc_words.sample())` for an AdcWords); `heading` (the two heading words) and `switches` (the
heading-autopilot and trim bits of the switch byte) go beside them.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.channels import ClampFlag
from controller_fmu.cpu import SAMPLING_RST, CpuError, Machine8080, StopReason, Timing
from fmu_common import thesis
from fmu_common.errors import ProjectError


class FirmwareError(ProjectError):
    """The ROM did not behave as the controller interface requires (no HLT, refused interrupt...)."""


class PassResult(NamedTuple):   # a NamedTuple: one per pass, several times cheaper than a dataclass
    stern_word: int
    bow_word: int
    flags: ClampFlag
    iu: int
    status: int
    t_states: int    # RST acknowledge to HLT, in the machine's Timing
    rudder_word: int
    trim_pump_word: int
    ballast_pump_word: int

    @property
    def stern(self) -> float:
        return ch.STERN.value(self.stern_word)

    @property
    def bow(self) -> float:
        return ch.BOW.value(self.bow_word)


# channels.py puts the nine A/D words at consecutive even ports in AdcWords field order, so one struct write
# presents them all (several times faster than nine Machine8080.set_input_word calls, once per pass).
_FIRST_PORT = ch.INPUTS[0].port
_PACK_WORDS = struct.Struct(f"<{len(ch.INPUTS)}H")
if [c.port for c in ch.INPUTS] != list(range(_FIRST_PORT, _FIRST_PORT + 2 * len(ch.INPUTS), 2)):
    raise FirmwareError("channels.INPUTS must sit at consecutive even ports in AdcWords order")
_HEADING_PORT = ch.HEADING.port
_PACK_HEADING = struct.Struct("<2H")
if ch.ORDERED_HEADING.port != _HEADING_PORT + 2:
    raise FirmwareError("channels.ORDERED_HEADING must follow HEADING at the next even port")
_ZERO_HEADING = (ch.ZERO_WORD, ch.ZERO_WORD)
_AUX_SWITCHES = ch.SWITCH_HEADING | ch.SWITCH_TRIM


class ControllerMachine:
    """A Machine8080 running a controller ROM (bundled or any image keeping the port/RAM interface)."""

    def __init__(self, image: bytes, sample_period: float = thesis.SAMPLE_PERIOD,
                 timing: Timing = Timing.EMULATOR) -> None:
        if not sample_period > 0:
            raise FirmwareError(f"sample period {sample_period!r} s must be positive")
        self.machine = Machine8080(image, timing=timing)
        self.machine.pc = 0
        try:
            result = self.machine.run(ch.INIT_BUDGET)
        except CpuError as exc:
            raise FirmwareError(f"the ROM did not reach its idle HLT after reset: {exc}") from None
        if result.reason is not StopReason.HALT or not self.machine.interrupts_enabled:
            raise FirmwareError(f"the ROM stopped at {result.pc:#06x} after reset without EI / HLT")
        self.machine.write(ch.RAM_RATE_SCALE, fp24.from_float(ch.rate_scale(sample_period)))

    def present_words(self, words: Sequence[int], limiter: bool, heading: Sequence[int] = _ZERO_HEADING,
                      switches: int = 0) -> None:
        """Present the nine A/D words (AdcWords field order, each 0..FFFFH), the limiter switch, the heading
        and ordered-heading words and the other switch bits (channels.SWITCH_HEADING | SWITCH_TRIM)."""
        ports = self.machine.input_ports
        try:
            _PACK_WORDS.pack_into(ports, _FIRST_PORT, *words)
        except struct.error:
            raise ValueError(f"A/D words {list(words)} are not nine words in 0..0xFFFF") from None
        try:
            _PACK_HEADING.pack_into(ports, _HEADING_PORT, *heading)
        except struct.error:
            raise ValueError(f"heading words {list(heading)} are not two words in 0..0xFFFF") from None
        ports[ch.SWITCH_PORT] = (ch.SWITCH_LIMITER if limiter else 0) | (switches & _AUX_SWITCHES)

    def sample(self, words: Sequence[int], limiter: bool, budget: int = ch.PASS_BUDGET,
               heading: Sequence[int] = _ZERO_HEADING, switches: int = 0) -> PassResult:
        """One control pass on the nine A/D words (AdcWords field order), the limiter switch, the heading
        words and switch bits. Raises FirmwareError (machine state then undefined: restore it)."""
        m = self.machine
        self.present_words(words, limiter, heading, switches)
        if not m.interrupt(SAMPLING_RST):
            raise FirmwareError(f"the ROM did not accept the sampling interrupt (PC={m.pc:#06x}, "
                                "interrupts disabled)")
        try:
            result = m.run(budget)
        except CpuError as exc:
            raise FirmwareError(f"control pass failed: {exc}") from None
        if result.reason is not StopReason.HALT:
            raise FirmwareError(f"control pass stopped at {result.pc:#06x} without HLT")
        flags = m.output_word(ch.FLAGS_PORT) & _ALL_FLAGS
        flag = _FLAG_CACHE.get(flags)
        if flag is None:  # ClampFlag(int) is slow; a pass sees only a few distinct flag words
            flag = _FLAG_CACHE.setdefault(flags, ClampFlag(flags))
        out = m.output_ports
        return PassResult(m.output_word(ch.STERN.port), m.output_word(ch.BOW.port), flag,
                          out[ch.IU_PORT], out[ch.STATUS_PORT], result.t_states, m.output_word(ch.RUDDER.port),
                          m.output_word(ch.TRIM_PUMP.port), m.output_word(ch.BALLAST_PUMP.port))

    def save(self) -> bytes:
        return self.machine.save_state()

    def restore(self, state: bytes) -> None:
        self.machine.restore_state(state)

    def snapshot(self) -> tuple:
        """A roll-back point for rollback() (cheaper than save(); not a serialised state)."""
        return self.machine.snapshot()

    def rollback(self, snap: tuple) -> None:
        self.machine.rollback(snap)


_ALL_FLAGS = sum(f.value for f in ClampFlag)
_FLAG_CACHE: dict[int, ClampFlag] = {}
