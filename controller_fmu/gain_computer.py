"""The gain computer: a second emulated 8080 (own ROM, RAM and 2 MHz clock) that solves the Riccati equation.

Firmware controller_fmu/firmware/gain_computer.asm; memory and port map in docs/controller.md ("The gain
computer"). It sees the control CPU's input words for speed, c1, c2, iw1, iw2 on the same port numbers (one
A/D bus) and posts 8 fp24 gains, in the control ROM's row order and scaling, into a shared window (a
dual-port RAM at the same addresses in both CPUs): two banks and a sequence byte SEQ whose low bit names
the bank of the newest set, written after the bank, so a reader never sees half a set.

Time. The two CPUs share nothing but the input latches, read when the gain computer starts a solution,
and the window, written when it ends (then it halts until the next sample). So `GainComputer` runs a
solution through in one go and holds its window back until the emulated clock reaches the solution's
end: exactly what a concurrent run gives, for inputs that change only at sample instants. A solution takes emulated seconds; until it
is posted the control CPU flies on the previous set.
"""

from __future__ import annotations

import struct

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.cpu import CpuError, Machine8080, StopReason, Timing

CLOCK_HZ = 2_000_000
SOLUTION_BUDGET = 200_000_000     # T-states (100 s at 2 MHz): a solution not posted by then is a runaway
# The shared window, at the same addresses in both CPUs: two banks of 8 fp24 gains, SEQ (solutions posted
# modulo 256; its low bit names the bank of the newest set), BUSY (1 while solving) and VALID.
WINDOW = 0xC000
WINDOW_BANKS = (WINDOW, WINDOW + 24)
WINDOW_SEQ = WINDOW + 48
WINDOW_BUSY = WINDOW + 49
WINDOW_VALID = WINDOW + 50        # 1 once a set has been posted
WINDOW_SIZE = 51
INPUTS = (ch.SPEED, ch.C1, ch.C2, ch.IW1, ch.IW2)
# where those words sit in the control CPU's nine A/D words (channels.AdcWords order)
INPUT_INDEX = tuple(ch.INPUTS.index(c) for c in INPUTS)
_STATE = struct.Struct("<qqqqqq")
_MAGIC = b"GC80\x01"
# Where the controller FMU carries the computed-gains ROMs (a folder of their own: resources/*.bin are the
# table ROMs, and these add to them without changing any; built by build/gain_computer_rom.bundle).
BUNDLE_DIR = "gain_computer"


def computed_rom_names(variant: ch.GainVariant, estimator: ch.RateEstimator) -> tuple[str, str, str]:
    """The bundled files of gain_source = "computed", relative to resources/: the control ROM (the table ROM's
    code and constants with gain_window.asm, no gain table; suffixed as channels.rom_name), the gain computer's ROM and its POSTED
    address (JSON); those two are the same for both rate estimators."""
    v = variant.value
    return (f"{BUNDLE_DIR}/controller_computed_{ch.rom_name(variant, estimator)[len('controller_'):]}",
            f"{BUNDLE_DIR}/gain_computer_{v}.bin", f"{BUNDLE_DIR}/gain_computer_{v}.json")


class GainComputer:
    """The second CPU and its schedule: `sample(now, words)` at every sampling instant (T-states of the
    common 2 MHz clock); `gains()` the newest posted set (8 fp24 words) or None before the first."""

    def __init__(self, image: bytes, posted_pc: int, timing: Timing = Timing.DATASHEET) -> None:
        self.machine = Machine8080(image, timing=timing)
        self._posted_pc = posted_pc           # PC after the HLT that follows a post (POSTED + 2)
        self.window = bytes(WINDOW_SIZE)      # what the control CPU sees
        self._pending = bytes(WINDOW_SIZE)    # the window at the end of the solution in flight
        self.clock = 0                        # T-states: how far the gain computer has run
        self.post_due = -1                    # T-state time the solution in flight posts, -1 for none
        self.solutions = 0                    # solutions posted (visible)
        self.last_solution_t_states = 0       # from reading the inputs to posting, of the last one posted
        self._pending_t_states = 0            # the same of the solution in flight
        self._started = False

    # --- the schedule -----------------------------------------------------------------------------------
    def sample(self, now: int, words: dict[str, int]) -> None:
        """Sampling instant `now` (T-states): post what ends by then, latch `words` (channel name -> A/D
        word, as the control CPU reads them) and, unless a solution is still running, wake the gain
        computer: it solves if the clamped inputs differ from its last solution's, else halts again."""
        self.advance(now)
        for channel in INPUTS:
            self.machine.set_input_word(channel.port, words[channel.name])
        if self.post_due >= 0:
            return                                          # busy: it reads them after its next sample
        if now < self.clock:
            raise CpuError(f"gain computer: sample at {now} T-states is before its clock {self.clock}")
        self.clock = now
        if not self._started:
            self._started = True                            # reset: the firmware solves at once
        elif not self.machine.interrupt():
            raise CpuError("gain computer: idle but refuses the sample interrupt")
        result = self.machine.run(SOLUTION_BUDGET)
        if result.reason is not StopReason.HALT:
            raise CpuError(f"gain computer stopped at {result.pc:#06x} without halting")
        if result.pc == self._posted_pc:                    # a solution: its window shows at its end
            self.post_due = now + result.t_states
            self._pending_t_states = result.t_states
            self._pending = self.machine.read(WINDOW, WINDOW_SIZE)
        else:
            self.clock = now + result.t_states              # the same inputs: idle again

    def advance(self, now: int) -> None:
        """Post the solution in flight if it ends by `now`."""
        if 0 <= self.post_due <= now:
            self.window = self._pending
            self.solutions += 1
            self.last_solution_t_states = self._pending_t_states
            self.clock, self.post_due = self.post_due, -1

    # --- what the control CPU sees -------------------------------------------------------------------------
    def busy(self, now: int) -> bool:
        return self.post_due > now

    def gains(self) -> bytes | None:
        """The newest posted set: 8 fp24 gains G(1,1)..G(4,1), G(1,2)..G(4,2) (24 bytes), or None."""
        if not self.solutions:
            return None
        start = WINDOW_BANKS[self.window[WINDOW_SEQ - WINDOW] & 1] - WINDOW
        return self.window[start:start + 24]

    def gain_values(self) -> list[float] | None:
        g = self.gains()
        return None if g is None else [fp24.to_float(g[k:k + 3]) for k in range(0, 24, 3)]

    # --- state ---------------------------------------------------------------------------------------------
    def save_state(self) -> bytes:
        return b"".join((_MAGIC, _STATE.pack(self.clock, self.post_due, self.solutions,
                                             self.last_solution_t_states, self._pending_t_states,
                                             int(self._started)),
                         self.window, self._pending, self.machine.save_state()))

    def restore_state(self, state: bytes) -> None:
        head = len(_MAGIC) + _STATE.size
        if not state.startswith(_MAGIC) or len(state) < head + 2 * WINDOW_SIZE:
            raise CpuError(f"a gain computer state starts with {_MAGIC!r} and has at least "
                           f"{head + 2 * WINDOW_SIZE} bytes")
        (self.clock, self.post_due, self.solutions, self.last_solution_t_states, self._pending_t_states,
         started) = _STATE.unpack(state[len(_MAGIC):head])
        self._started = bool(started)
        self.window = state[head:head + WINDOW_SIZE]
        self._pending = state[head + WINDOW_SIZE:head + 2 * WINDOW_SIZE]
        self.machine.restore_state(state[head + 2 * WINDOW_SIZE:])


class ComputedGainsController:
    """The control CPU (a ControllerMachine on a computed-gains ROM, gain_window.asm) with the gain
    computer beside it: at each sample the gain computer sees the same words, the window it has posted
    by then is put into the control CPU's memory (the dual-port RAM), then the control pass runs."""

    def __init__(self, control, computer: GainComputer, sample_t_states: int) -> None:
        self.control, self.computer = control, computer
        self.sample_t_states = sample_t_states
        self.samples = 0

    def sample(self, words, limiter: bool):
        now = self.samples * self.sample_t_states
        self.computer.sample(now, {c.name: words[i] for c, i in zip(INPUTS, INPUT_INDEX)})
        self.control.machine.write(WINDOW, self.computer.window)
        self.samples += 1
        return self.control.sample(words, limiter)
