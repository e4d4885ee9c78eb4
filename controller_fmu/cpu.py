"""The emulated Intel 8080 microcomputer: the z80 package's i8080 core wrapped as a budgeted machine.

`Machine8080` owns the 64 KiB memory, latches I/O ports in two 256-byte arrays (16-bit words low byte at the
even port N, high byte at N+1), delivers the RST n interrupt the 8080 core lacks, counts T-states, stops a runaway
program after a cycle budget and saves/restores its complete state as bytes. Memory and port maps: docs/8080.md.

Timing: the z80 1.2.0 i8080 core charges MOV r,M / MOV M,r 8 T-states (data sheet 7) and XCHG 5 (data sheet 4).
With `Timing.DATASHEET` (the default) the wrapper puts a breakpoint on every byte that holds one of those opcodes
in loaded code, counts the executed instances and subtracts one T-state each, so reported counts are the data
sheet's. `Timing.EMULATOR` skips that (faster) and reports the core's raw counts.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import NamedTuple
from enum import Enum

import numpy as np
import z80

from controller_fmu.i8080 import EMULATOR_EXTRA_T_STATE
from fmu_common.errors import ProjectError

# Memory map (proposal, see docs/8080.md).
ROM_START = 0x0000       # RST vectors 0x00..0x3F, then firmware
ROM_END = 0x3FFF
RAM_START = 0x8000
RAM_END = 0xFEFF
STACK_TOP = 0xFF00       # initial SP; the stack grows down from 0xFEFF
HOST_TRAP = 0xFFFF       # return address call() pushes; never executed (a breakpoint stops there)
SAMPLING_RST = 7         # the sampling interrupt is RST 7 (vector 0x0038)

MEMORY_SIZE = 0x10000
HLT = 0x76
RST_T_STATES = 11

# Byte offsets inside the z80 package's I8080 state image (z80 1.2.0 machine.inc `object_state`) of the
# flags its I8080Machine has no properties for (registers and memory it does expose).
_OFF_IFF = 24
_OFF_INT_DISABLED = 25
_OFF_HALTED = 26
_EVENT_BREAKPOINT = z80.I8080Machine._BREAKPOINT_HIT
_EVENT_TICKS_LIMIT = z80.I8080Machine._TICKS_LIMIT_HIT
_BREAKPOINT_MARK = z80.I8080Machine._BREAKPOINT_MARK
# Largest budget one run() may take: ticks_to_stop is a u32 and 0 would mean "no limit".
_MAX_BUDGET = 0xFFFF_FFFF

_STATE_MAGIC = b"M80\x01"


class CpuError(ProjectError):
    """Base of every error the emulated machine raises."""


class CycleBudgetExceeded(CpuError):
    """The program did not stop (HLT or stop address) within its T-state budget."""


class StateError(CpuError):
    """A saved state image that does not fit this machine."""


class UnexpectedHalt(CpuError):
    """The CPU halted at a HLT the wrapper did not see coming (code written by the program itself)."""


class Timing(Enum):
    DATASHEET = "datasheet"  # Intel data-sheet T-states (corrects the core's MOV r,M / MOV M,r / XCHG)
    EMULATOR = "emulator"    # the z80 core's raw counts, no correction, fastest


class StopReason(Enum):
    HALT = "halt"            # a HLT was executed; PC points past it
    STOP_ADDRESS = "stop"    # PC reached a requested stop address (not executed)


class RunResult(NamedTuple):   # a NamedTuple: built once per run, several times cheaper than a dataclass
    reason: StopReason
    t_states: int
    pc: int


class Machine8080(z80.I8080Machine):
    """An Intel 8080 with 64 KiB RAM, 256 input and 256 output port latches, and a T-state budget.

    Typical use: `m = Machine8080(rom)`, set `m.input_ports` / `set_input_word`, `m.interrupt(7)`,
    `m.run(budget)`, read `output_word`. `call(addr, budget)` runs one subroutine from Python.
    Registers (a, b, ..., hl, pc, sp) and `memory` (the 64 KiB, a writable memoryview) are the z80 package's;
    write code with load() so that HLTs and timing marks are seen.
    """

    def __init__(self, image: bytes = b"", origin: int = ROM_START, timing: Timing = Timing.DATASHEET,
                 on_output: Callable[[int, int], None] | None = None) -> None:
        if not isinstance(timing, Timing):
            raise TypeError(f"timing must be a Timing, not {timing!r}")
        super().__init__()
        self._state = self.get_state_view()
        self.timing = timing
        self._input_ports = bytearray(256)
        self._output_ports = bytearray(256)
        self._on_output = on_output
        self.total_t_states = 0
        self._pending_t_states = 0   # an interrupt acknowledge, charged to the next run()
        self._auto_codes = {HLT} | (set(EMULATOR_EXTRA_T_STATE) if timing is Timing.DATASHEET else set())
        # The i8080 core passes 8-bit port numbers, so the latches' own (C) item methods serve as the port
        # callbacks: no Python frame per IN / OUT. A user's on_output hook needs the Python writer.
        self.set_input_callback(self._input_ports.__getitem__)
        self.set_output_callback(self._output_ports.__setitem__ if on_output is None else self._write_port)
        self.sp = STACK_TOP
        if image:
            self.load(image, origin)

    # --- memory -------------------------------------------------------------------------------------------
    def load(self, data: bytes, address: int) -> None:
        """Copy `data` into memory at `address` and mark the HLT (and timing-quirk) opcodes in it."""
        if address < 0 or address + len(data) > MEMORY_SIZE:
            raise CpuError(f"block of {len(data)} bytes at {address:#06x} does not fit in 64 KiB")
        self.memory[address:address + len(data)] = data
        self._mark(address, data)

    def _mark(self, address: int, data: bytes) -> None:
        # A mark on a byte that is never fetched as an opcode (data, operands) costs nothing; _run_step
        # re-checks the byte when a mark fires.
        arr = np.frombuffer(bytes(data), dtype=np.uint8)
        for offset in np.flatnonzero(np.isin(arr, list(self._auto_codes))):
            self.set_breakpoint(address + int(offset))

    def read(self, address: int, length: int) -> bytes:
        return bytes(self.memory[address:address + length])

    def write(self, address: int, data: bytes) -> None:
        """Write data (not code) into memory; use load() for code."""
        self.memory[address:address + len(data)] = data

    # --- interrupt and halt flags (the package has no properties for them) ----------------------------------
    @property
    def interrupts_enabled(self) -> bool:
        return bool(self._state[_OFF_IFF])

    @interrupts_enabled.setter
    def interrupts_enabled(self, value: bool) -> None:
        self._state[_OFF_IFF] = int(bool(value))

    @property
    def halted(self) -> bool:
        return bool(self._state[_OFF_HALTED])

    # --- ports --------------------------------------------------------------------------------------------
    @property
    def input_ports(self) -> bytearray:
        """The 256 input latches (writable in place; assigning copies into them, the core reads these)."""
        return self._input_ports

    @input_ports.setter
    def input_ports(self, value: bytes) -> None:
        self._input_ports[:] = _port_bytes(value)

    @property
    def output_ports(self) -> bytearray:
        """The 256 output latches (what the program last wrote to each port)."""
        return self._output_ports

    @output_ports.setter
    def output_ports(self, value: bytes) -> None:
        self._output_ports[:] = _port_bytes(value)

    def _write_port(self, port: int, value: int) -> None:
        self.output_ports[port & 0xFF] = value
        if self._on_output is not None:
            self._on_output(port & 0xFF, value)

    def set_input_word(self, port: int, value: int) -> None:
        """Present a 16-bit word: low byte at `port`, high byte at `port + 1`."""
        if not 0 <= value <= 0xFFFF:
            raise ValueError(f"input word {value} for port {port:#04x} is not in 0..0xFFFF")
        self.input_ports[port] = value & 0xFF
        self.input_ports[port + 1] = value >> 8

    def output_word(self, port: int) -> int:
        """The 16-bit word last written to `port` (low) and `port + 1` (high)."""
        return self.output_ports[port] | self.output_ports[port + 1] << 8

    # --- execution ----------------------------------------------------------------------------------------
    def interrupt(self, n: int = SAMPLING_RST) -> bool:
        """Request RST n. Accepted only with interrupts enabled and not right after EI; returns whether it was.

        The z80 package has no 8080 interrupt entry, so this performs the acknowledge: push PC, jump to 8·n,
        disable interrupts, leave the halt state. Its 11 T-states are charged to the next run().
        """
        if not 0 <= n <= 7:
            raise ValueError(f"RST number {n} is not in 0..7")
        state = self._state
        if not state[_OFF_IFF] or state[_OFF_INT_DISABLED]:
            return False
        sp = (self.sp - 2) & 0xFFFF
        pc = self.pc
        self.memory[sp] = pc & 0xFF
        self.memory[(sp + 1) & 0xFFFF] = pc >> 8
        self.sp = sp
        self.pc = 8 * n
        state[_OFF_IFF] = 0
        state[_OFF_HALTED] = 0
        self._pending_t_states += RST_T_STATES
        return True

    def run(self, budget: int, stop_at: int | None = None) -> RunResult:
        """Run until a HLT executes or PC reaches `stop_at`; raise CycleBudgetExceeded after `budget` T-states."""
        if not 1 <= budget <= _MAX_BUDGET:
            raise ValueError(f"budget {budget} is not in 1..{_MAX_BUDGET}")
        state = self._state
        if state[_OFF_HALTED]:
            raise CpuError(f"CPU is halted at {self.pc:#06x}; deliver an interrupt() first")
        temporary_mark = stop_at is not None and self.memory[stop_at] not in self._auto_codes
        if stop_at is not None:
            self.set_breakpoint(stop_at)
        self.ticks_to_stop = budget
        quirks = 0
        memory, run_core, step = self.memory, super().run, self.step_over_breakpoint  # hot loop: locals
        correct = self.timing is Timing.DATASHEET
        try:
            while True:
                events = run_core()
                if events & _EVENT_TICKS_LIMIT:
                    raise CycleBudgetExceeded(
                        f"program exceeded its budget of {budget} T-states (PC={self.pc:#06x})")
                if events & _EVENT_BREAKPOINT:
                    pc = self.pc
                    if pc == stop_at:
                        reason = StopReason.STOP_ADDRESS
                        break
                    opcode = memory[pc]
                    if step() & _EVENT_TICKS_LIMIT:
                        raise CycleBudgetExceeded(
                            f"program exceeded its budget of {budget} T-states (PC={pc:#06x})")
                    if opcode == HLT:
                        reason = StopReason.HALT
                        break
                    if correct and opcode in EMULATOR_EXTRA_T_STATE:
                        quirks += 1
                elif state[_OFF_HALTED]:
                    raise UnexpectedHalt(f"CPU halted at an unmarked HLT before {self.pc:#06x}")
        finally:
            if temporary_mark:
                self.clear_breakpoint(stop_at)
        t_states = budget - self.ticks_to_stop - quirks + self._pending_t_states
        self._pending_t_states = 0
        self.total_t_states += t_states
        return RunResult(reason, t_states, self.pc)

    def call(self, address: int, budget: int) -> RunResult:
        """Call the subroutine at `address` from the host: push HOST_TRAP, run until it returns there."""
        sp = (self.sp - 2) & 0xFFFF
        self.memory[sp] = HOST_TRAP & 0xFF
        self.memory[(sp + 1) & 0xFFFF] = HOST_TRAP >> 8
        self.sp = sp
        self.pc = address
        result = self.run(budget, stop_at=HOST_TRAP)
        if result.reason is not StopReason.STOP_ADDRESS:
            raise CpuError(f"subroutine at {address:#06x} halted at {result.pc:#06x} instead of returning")
        return result

    # --- state --------------------------------------------------------------------------------------------
    def save_state(self) -> bytes:
        """The complete machine state: the core's image (registers, flags, interrupt state, 64 KiB memory),
        the port latches and the T-state counter."""
        return b"".join((_STATE_MAGIC, bytes(self._state), bytes(self.input_ports), bytes(self.output_ports),
                         struct.pack("<QQ", self.total_t_states, self._pending_t_states)))

    def snapshot(self) -> tuple:
        """A cheap in-process roll-back point (the same content as save_state, not serialised): for
        rollback() only, e.g. around one control pass."""
        return (bytes(self._state), bytes(self._input_ports), bytes(self._output_ports), self.total_t_states,
                self._pending_t_states)

    def rollback(self, snap: tuple) -> None:
        """Put the machine back exactly as it was at snapshot(): registers, memory, marks, ports, counters."""
        view, inputs, outputs, total, pending = snap
        self._state[:] = view
        self._input_ports[:] = inputs
        self._output_ports[:] = outputs
        self.total_t_states, self._pending_t_states = total, pending
        self.unmark_addrs(0, MEMORY_SIZE, _BREAKPOINT_MARK)
        self._mark(0, self.memory)   # from the memory, not the whole image (registers come first in it)

    def restore_state(self, state: bytes) -> None:
        size = len(self._state)
        expected = len(_STATE_MAGIC) + size + 512 + 16
        if len(state) != expected or not state.startswith(_STATE_MAGIC):
            raise StateError(f"state image of {len(state)} bytes is not a Machine8080 state "
                             f"({expected} bytes starting with {_STATE_MAGIC!r})")
        pos = len(_STATE_MAGIC)
        self._state[:] = state[pos:pos + size]
        pos += size
        self.input_ports[:] = state[pos:pos + 256]
        self.output_ports[:] = state[pos + 256:pos + 512]
        self.total_t_states, self._pending_t_states = struct.unpack("<QQ", state[pos + 512:])
        # Marks are derived from memory content, so rebuild them for the restored memory.
        self.unmark_addrs(0, MEMORY_SIZE, _BREAKPOINT_MARK)
        self._mark(0, bytes(self.memory))


def _port_bytes(value: bytes) -> bytes:
    data = bytes(value)
    if len(data) != 256:
        raise ValueError(f"port latches are 256 bytes, not {len(data)}")
    return data

