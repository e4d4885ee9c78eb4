"""Controller8080: the Dockhorn (1976) autopilot as 8080 firmware on an emulated Intel 8080, as a pythonfmu slave.

This file is the FMU's slave script (unique module name). Each doStep(t, h) is one sampling interrupt: the
inputs at t are quantised into the A/D words (channels.py), RST 7 runs one control pass to its HLT, and the
D/A words become the plane orders. Those orders are computed from the sample at t and hold from t (with the
master's controller-first Gauss-Seidel order the plant integrates [t, t+h] with them): the controller's only
delay is the sampling itself, as on the real machine where the pass takes cycles / clock_frequency.
Error handling (refused values, fmi2Discard or fmi2Fatal with the reason, no crash of the host):
fmu_common.slave_base and docs/fmi-behaviour.md. State: the whole machine (registers, 64 KiB memory,
ports) travels in the FMU state, with gain_source = "computed" the gain computer's too (the second 8080 of
gain_computer.py: before each pass it sees the same A/D words and its shared window is written into the
control CPU's memory; docs/controller.md "The gain computer").
"""

from __future__ import annotations

import base64
import json
import math
import os
import struct
from pathlib import Path

from pythonfmu.default_experiment import DefaultExperiment

from controller_fmu import channels as ch
from controller_fmu.cpu import CpuError, Timing
from controller_fmu.firmware_runner import ControllerMachine, FirmwareError
from controller_fmu.gain_computer import INPUTS as GC_CHANNELS
from controller_fmu.gain_computer import INPUT_INDEX, WINDOW, GainComputer, computed_rom_names
from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common import thesis
from fmu_common.errors import InputError, ProjectError
from fmu_common.files import read_bounded
from fmu_common.slave_base import GuardedSlave

_STATE_KEY = "_machine_state"
_GC_STATE_KEY = "_gain_computer_state"
_GAIN_SOURCES = ("table", "computed")
_GC_INPUTS = tuple((c.name, k) for c, k in zip(GC_CHANNELS, INPUT_INDEX))   # channel, index in the A/D words
_SAMPLES = struct.Struct("<q")
_OUTPUT_NAMES = tuple(v.name for v in CONTROLLER_VARIABLES if v.causality.value == "output")


class Controller8080(GuardedSlave):
    """The thesis's depth-and-pitch control law in 8080 firmware, sampled once per communication step."""

    author = "submarine-autopilot-fmus"
    description = ("Dockhorn (1976) submarine depth-and-pitch autopilot: eq. 13 with the full gain table, "
                   "as Intel 8080 firmware (3-byte floating point) on an emulated 8080")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=thesis.SAMPLE_PERIOD)
    variables_table = CONTROLLER_VARIABLES

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._cpu: ControllerMachine | None = None
        self._gc: GainComputer | None = None     # gain_source = "computed": the second 8080
        self._samples = 0                        # samples taken: the common clock is samples * sample T-states

    # ----- GuardedSlave -----
    def initialize(self) -> None:
        if self.gain_source not in _GAIN_SOURCES:
            raise InputError(f"parameter 'gain_source' = {self.gain_source!r} is unknown; use 'table' or "
                             f"'computed'")
        computed = self.gain_source == "computed"
        image = self._computed_images() if computed else self._rom_image()
        timing = Timing.DATASHEET if self.exact_timing else Timing.EMULATOR
        try:
            self._cpu = ControllerMachine(image[0] if computed else image, self.sample_period, timing)
        except FirmwareError as exc:
            rom = f"parameter 'firmware' = {self.firmware!r}" if self.firmware else \
                f"bundled ROM {ch.rom_name(ch.GainVariant(self.gains), ch.RateEstimator(self.rate_estimator))!r}"
            raise InputError(f"{rom}: {exc}") from None
        if computed:
            self._gc = GainComputer(image[1], image[2])
            self._sample_t_states = round(self.sample_period * self.clock_frequency)

    def _computed_images(self) -> tuple[bytes, bytes, int]:
        """gain_source = "computed": the control ROM reading the shared window, the gain computer's ROM
        and the PC after its post's HLT (resources/gain_computer/, build/gain_computer_rom.py)."""
        self._rom_image()                        # the same checks of gains and rate_estimator
        if self.firmware:
            raise InputError("parameter 'gain_source' = 'computed' needs the bundled ROMs; parameter "
                             f"'firmware' = {self.firmware!r} must be empty")
        base = Path(self.resources)
        control, computer, symbols = computed_rom_names(ch.GainVariant(self.gains),
                                                        ch.RateEstimator(self.rate_estimator))
        return ((base / control).read_bytes(), (base / computer).read_bytes(),
                json.loads((base / symbols).read_text())["posted_pc"])

    def _rom_image(self) -> bytes:
        try:
            estimator = ch.RateEstimator(self.rate_estimator)
        except ValueError:
            names = ", ".join(repr(v.value) for v in ch.RateEstimator)
            raise InputError(f"parameter 'rate_estimator' = {self.rate_estimator!r} is unknown; use one of "
                             f"{names}") from None
        if self.firmware:
            return _read_rom_image(self.firmware)
        try:
            variant = ch.GainVariant(self.gains)
        except ValueError:
            names = ", ".join(repr(v.value) for v in ch.GainVariant)
            raise InputError(f"parameter 'gains' = {self.gains!r} is unknown; use one of {names}") from None
        return (Path(self.resources) / ch.rom_name(variant, estimator)).read_bytes()

    def check_step(self, step_size: float) -> str | None:
        # the work needs no bound from h: a doStep is one control pass, cut off at PASS_BUDGET T-states
        if not math.isclose(step_size, self.sample_period, rel_tol=1e-9, abs_tol=1e-12):
            return (f"communication step {step_size!r} s differs from sample_period {self.sample_period!r} "
                    f"s; the firmware samples once per step and its rate weights assume h = sample_period "
                    f"(set sample_period, or step by it)")
        return None

    def step(self, current_time: float, step_size: float) -> None:
        words = adc_words(self.depth, self.pitch, self.speed, self.ordered_depth, self.ordered_pitch,
                          self.c1, self.c2, self.iw1, self.iw2)
        heading = (ch.HEADING.word(self.heading), ch.ORDERED_HEADING.word(self.ordered_heading))
        switches = (ch.SWITCH_HEADING if self.heading_autopilot else 0) | (ch.SWITCH_TRIM if self.trim_control else 0)
        before = self._cpu.snapshot()
        gc_before = self._gc.save_state() if self._gc is not None else None
        try:
            if self._gc is not None:             # the gain computer sees the same A/D words, then the window
                self._gc.sample(self._samples * self._sample_t_states,
                                {name: words[k] for name, k in _GC_INPUTS})
                self._cpu.machine.write(WINDOW, self._gc.window)
            result = self._cpu.sample(words, bool(self.error_limiter), heading=heading, switches=switches)
        except (FirmwareError, CpuError) as exc:
            self._cpu.rollback(before)
            if gc_before is not None:
                self._gc.restore_state(gc_before)
            raise ProjectError(f"{exc}; the step is refused and the machine restored") from None
        if self._gc is not None:
            now = self._samples * self._sample_t_states
            self._samples += 1
            self.gain_computer_busy = self._gc.busy(now)
            self.gain_solutions = self._gc.solutions
            self.gain_solution_cycles = self._gc.last_solution_t_states
            gains = self._gc.gain_values()
            if gains is not None:
                (self.gain_stern_1, self.gain_stern_2, self.gain_stern_3, self.gain_stern_4,
                 self.gain_bow_1, self.gain_bow_2, self.gain_bow_3, self.gain_bow_4) = gains
        self.adc_depth, self.adc_pitch, self.adc_speed = words[0], words[1], words[2]
        self.dac_stern, self.dac_bow = result.stern_word, result.bow_word
        self.stern_plane_order, self.bow_plane_order = result.stern, result.bow
        self.adc_heading = heading[0]
        self.dac_rudder, self.dac_trim_pump = result.rudder_word, result.trim_pump_word
        self.dac_ballast_pump = result.ballast_pump_word
        self.rudder_order = ch.RUDDER.value(result.rudder_word)
        self.trim_pump_order = ch.TRIM_PUMP.value(result.trim_pump_word)
        self.ballast_pump_order = ch.BALLAST_PUMP.value(result.ballast_pump_word)
        self.clamp_flags = int(result.flags)
        self.table_index = result.iu
        self.cycles = result.t_states
        self.compute_time = result.t_states / self.clock_frequency
        self.overrun = self.compute_time > step_size

    # ----- state get/set: the machine and the outputs travel with the variables -----
    def _save_state(self):
        state = super()._save_state()
        if self._cpu is not None:
            state[_STATE_KEY] = base64.b64encode(self._cpu.save()).decode("ascii")
        if self._gc is not None:
            state[_GC_STATE_KEY] = base64.b64encode(_SAMPLES.pack(self._samples) + self._gc.save_state()
                                                    ).decode("ascii")
        return state

    def _restore_state(self, state):
        state = dict(state)
        machine = state.pop(_STATE_KEY, None)
        computer = state.pop(_GC_STATE_KEY, None)
        outputs = {name: state[name] for name in _OUTPUT_NAMES if name in state}
        super()._restore_state(state)
        for name, value in outputs.items():  # outputs have no setter: restore them directly
            setattr(self, name, value)
        if machine is not None and self._cpu is not None:
            try:
                self._cpu.restore(base64.b64decode(machine))
            except (CpuError, ValueError) as exc:  # a state made by something else, or damaged
                raise ProjectError(f"the 8080 machine state is unusable: {exc}") from None
        if (computer is None) != (self._gc is None) and self._cpu is not None:
            raise ProjectError("the FMU state's gain_source differs from this instance's "
                               f"({self.gain_source!r}): no gain computer state to restore, or one too many")
        if computer is not None and self._gc is not None:
            try:
                raw = base64.b64decode(computer)
                (self._samples,) = _SAMPLES.unpack_from(raw)
                self._gc.restore_state(raw[_SAMPLES.size:])
            except (CpuError, ValueError, struct.error) as exc:
                raise ProjectError(f"the gain computer's state is unusable: {exc}") from None


MAX_ROM_IMAGE = 0x8000   # bytes: the ROM window of the memory map (channels.py), 0000H-7FFFH


def _read_rom_image(name: str) -> bytes:
    """The ROM image file `name`: a regular file of 1..MAX_ROM_IMAGE bytes, else InputError naming it (read
    bounded: a FIFO would block the FMU's host forever, a device such as /dev/zero never ends)."""
    where = f"parameter 'firmware' = {name!r}"
    if not os.path.lexists(name):
        raise InputError(f"{where}: no such ROM image file")
    image = read_bounded(name, MAX_ROM_IMAGE, where)
    if not image:
        raise InputError(f"ROM image {name!r} is 0 bytes; expected 1..{MAX_ROM_IMAGE}")
    return image


_LSBS = (ch.DEPTH.lsb, ch.PITCH.lsb, ch.SPEED.lsb, ch.ORDERED_DEPTH.lsb, ch.ORDERED_PITCH.lsb, ch.C1.lsb,
         ch.C2.lsb)


def adc_words(depth: float, pitch: float, speed: float, ordered_depth: float, ordered_pitch: float, c1: float,
              c2: float, iw1: int, iw2: int) -> list[int]:
    """The nine A/D words in AdcWords order: Channel.word's quantisation (nearest count, half away from
    zero, saturated) inlined over the seven analogue inputs (tests check it against Channel.word), then
    the two selectors."""
    words = []
    for value, lsb in zip((depth, pitch, speed, ordered_depth, ordered_pitch, c1, c2), _LSBS):
        scaled = value / lsb
        w = (int(scaled + 0.5) if scaled >= 0.0 else -int(0.5 - scaled)) + ch.ZERO_WORD
        words.append(0 if w < 0 else (0xFFFF if w > 0xFFFF else w))
    words.append(_index_word(iw1))
    words.append(_index_word(iw2))
    return words


def _index_word(value: int) -> int:
    """An Integer selector as an A/D word (8000H + value), saturated to the word range."""
    return min(max(int(value) + ch.ZERO_WORD, 0), 0xFFFF)
