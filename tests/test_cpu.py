"""Machine8080: data-sheet timing, interrupts, ports, budget, state save/restore."""

import pytest

from controller_fmu.cpu import (HOST_TRAP, STACK_TOP, CpuError, CycleBudgetExceeded, Machine8080, StateError,
                                StopReason, Timing)
from controller_fmu.i8080 import CONDITIONS, EMULATOR_EXTRA_T_STATE, OPCODES
from fmu_common.errors import ProjectError

HLT = 0x76
CODE = 0x0100
JUMP_TARGET = 0x0200
RET_TARGET = 0x0300
HL_TARGET = 0x0400


def _timing_machine(opcode: int, flags: int, timing: Timing) -> Machine8080:
    """One instruction at CODE followed by HLT; every place it can branch to also holds a HLT."""
    op = OPCODES[opcode]
    m = Machine8080(timing=timing)
    m.load(bytes([HLT] * 0x40), 0)                        # RST vectors
    code = bytes([opcode]) + bytes([JUMP_TARGET & 0xFF, JUMP_TARGET >> 8])[:op.length - 1]
    m.load(code + bytes([HLT]), CODE)
    for target in (JUMP_TARGET, RET_TARGET, HL_TARGET):
        m.load(bytes([HLT]), target)
    m.write(0x8000, bytes([RET_TARGET & 0xFF, RET_TARGET >> 8]))
    m.sp = 0x8000
    m.hl = HL_TARGET
    m.pc = CODE
    m.f = flags
    return m


def _measure(opcode: int, flags: int, timing: Timing) -> int:
    m = _timing_machine(opcode, flags, timing)
    result = m.run(1000)
    assert result.reason is StopReason.HALT
    return result.t_states - 7  # the HLT that ends the run


def _condition_true(opcode: int, flags: int) -> bool | None:
    op = OPCODES[opcode]
    name = op.mnemonic.split()[0]
    if op.t_states == op.t_states_not_taken:
        return None
    cond = CONDITIONS.index(name[1:])
    return (cond % 2 == 1) == (flags == 0xD7)  # odd conditions (Z, C, PE, M) hold with all flags set


@pytest.mark.parametrize("mnemonic, expected", [
    ("NOP", 4), ("MVI B,n", 7), ("LXI H,nn", 10), ("CALL nn", 17), ("RET", 10), ("PUSH B", 11),
    ("POP D", 10), ("DAD B", 10), ("JMP nn", 10), ("MOV A,B", 5), ("MOV B,M", 7), ("MOV M,A", 7),
    ("XCHG", 4), ("XTHL", 18), ("INR M", 10), ("LHLD nn", 16), ("STA nn", 13), ("HLT", 7),
])
def test_data_sheet_spot_checks(mnemonic: str, expected: int) -> None:
    opcode = next(c for c, op in OPCODES.items() if op.mnemonic == mnemonic)
    if opcode == HLT:
        m = _timing_machine(opcode, 0x02, Timing.DATASHEET)
        assert m.run(100).t_states == expected
        return
    assert _measure(opcode, 0x02, Timing.DATASHEET) == expected


def test_conditional_return_taken_and_not() -> None:
    rc = 0xD8
    assert _measure(rc, 0xD7, Timing.DATASHEET) == 11   # carry set: taken
    assert _measure(rc, 0x02, Timing.DATASHEET) == 5    # carry clear: not taken
    cnz = 0xC4
    assert _measure(cnz, 0x02, Timing.DATASHEET) == 17
    assert _measure(cnz, 0xD7, Timing.DATASHEET) == 11


@pytest.mark.parametrize("opcode", [c for c in OPCODES if c != HLT])
def test_every_opcode_against_the_data_sheet(opcode: int) -> None:
    op = OPCODES[opcode]
    for flags in (0x02, 0xD7):
        taken = _condition_true(opcode, flags)
        expected = op.t_states if taken in (None, True) else op.t_states_not_taken
        assert _measure(opcode, flags, Timing.DATASHEET) == expected, op.mnemonic
        raw = expected + (1 if opcode in EMULATOR_EXTRA_T_STATE else 0)
        assert _measure(opcode, flags, Timing.EMULATOR) == raw, op.mnemonic


def test_budget_stops_a_runaway_program() -> None:
    m = Machine8080(bytes([0xC3, 0x00, 0x00]))  # JMP 0
    with pytest.raises(CycleBudgetExceeded, match="budget of 5000"):
        m.run(5000)
    assert issubclass(CycleBudgetExceeded, CpuError)
    assert issubclass(CpuError, ProjectError)  # what the command line and the FMU's guard catch


def test_long_runs_cross_the_cores_frame_boundary() -> None:
    # LXI B,0 ; loop: DCX B ; MOV A,B ; ORA C ; JNZ loop ; HLT -> 65536 iterations of 24 T-states
    prog = bytes([0x01, 0x00, 0x00, 0x0B, 0x78, 0xB1, 0xC2, 0x03, 0x00, HLT])
    result = Machine8080(prog).run(10_000_000)
    assert result.t_states == 10 + 65536 * (5 + 5 + 4 + 10) + 7


def test_interrupt_needs_ei_and_waits_one_instruction() -> None:
    # 0000: EI ; 0001: NOP ; 0002: HLT ... 0038: INR A ; RET
    m = Machine8080(bytes([0xFB, 0x00, HLT]))
    m.load(bytes([0x3C, 0xC9]), 0x38)
    assert not m.interrupt(7)                # interrupts disabled after reset
    m.run(100, stop_at=0x0001)               # EI executed, NOP not yet: the EI delay
    assert m.interrupts_enabled
    assert not m.interrupt(7)
    result = m.run(100)
    assert result.reason is StopReason.HALT and result.pc == 0x0003
    assert m.interrupt(7)                    # wakes the halted CPU
    assert not m.halted and not m.interrupts_enabled and m.pc == 0x38
    assert m.read(m.sp, 2) == bytes([0x03, 0x00])  # return address: past the HLT
    m.memory[0x0003] = HLT
    m.load(bytes([HLT]), 0x0003)
    result = m.run(100)
    assert m.a == 1 and result.pc == 0x0004
    assert result.t_states == 11 + 5 + 10 + 7  # RST acknowledge + INR A + RET + HLT


def test_halted_cpu_refuses_to_run() -> None:
    m = Machine8080(bytes([HLT]))
    m.run(10)
    with pytest.raises(CpuError, match="halted"):
        m.run(10)


def test_ports_carry_words_low_byte_first() -> None:
    seen = []
    # IN 2 ; MOV L,A ; IN 3 ; MOV H,A ; INX H ; MOV A,L ; OUT 20H ; MOV A,H ; OUT 21H ; HLT
    prog = bytes([0xDB, 0x02, 0x6F, 0xDB, 0x03, 0x67, 0x23, 0x7D, 0xD3, 0x20, 0x7C, 0xD3, 0x21, HLT])
    m = Machine8080(prog, on_output=lambda port, value: seen.append((port, value)))
    m.set_input_word(2, 0x12FF)
    m.run(1000)
    assert m.output_word(0x20) == 0x1300
    assert seen == [(0x20, 0x00), (0x21, 0x13)]
    with pytest.raises(ValueError, match="port 0x02"):
        m.set_input_word(2, 0x10000)


def test_call_returns_to_the_host() -> None:
    m = Machine8080(bytes([0x3C, 0xC9]))     # INR A ; RET
    m.a = 41
    result = m.call(0x0000, 100)
    assert m.a == 42 and result.pc == HOST_TRAP and result.t_states == 15
    assert m.sp == STACK_TOP


def test_state_round_trip_is_exact() -> None:
    prog = bytes([0x01, 0x00, 0x00, 0x0B, 0x78, 0xB1, 0xC2, 0x03, 0x00, HLT])
    m = Machine8080(prog)
    m.set_input_word(4, 0xBEEF)
    with pytest.raises(CycleBudgetExceeded):
        m.run(123_457)                      # stops mid-loop
    snapshot = m.save_state()
    m.restore_state(snapshot)
    assert m.save_state() == snapshot
    other = Machine8080()
    other.restore_state(snapshot)
    assert other.save_state() == snapshot
    first, second = m.run(10_000_000), other.run(10_000_000)
    assert first == second
    assert m.save_state() == other.save_state()
    with pytest.raises(StateError, match="not a Machine8080 state"):
        other.restore_state(snapshot[:-1])


def test_timing_must_be_an_enum() -> None:
    with pytest.raises(TypeError, match="Timing"):
        Machine8080(timing="datasheet")


def test_ports_without_an_output_hook_latch_in_and_out() -> None:
    # The default port callbacks are the latches' own item methods: the same IN / OUT semantics.
    prog = bytes([0xDB, 0x02, 0x6F, 0xDB, 0x03, 0x67, 0x23, 0x7D, 0xD3, 0x20, 0x7C, 0xD3, 0xFF, HLT])
    m = Machine8080(prog)
    m.set_input_word(2, 0x12FF)
    m.run(1000)
    assert m.output_ports[0x20] == 0x00 and m.output_ports[0xFF] == 0x13
    again = Machine8080(prog)
    latches = again.input_ports
    again.input_ports = bytes(range(256))        # assigning copies into the latches the core reads
    assert again.input_ports is latches and again.input_ports[0x77] == 0x77
    again.run(1000)
    assert again.output_ports[0x20] == 0x03 and again.output_ports[0xFF] == 0x03
    with pytest.raises(ValueError, match="256 bytes"):
        again.output_ports = bytes(10)


def test_snapshot_rollback_is_exact_even_after_a_runaway_rewrote_memory() -> None:
    # loop: MVI A,76H ; STAX B (HLT bytes written into RAM) ; INX B ; OUT 20H ; JMP loop
    prog = bytes([0x3E, HLT, 0x02, 0x03, 0xD3, 0x20, 0xC3, 0x00, 0x00])
    m = Machine8080(prog)
    m.bc = 0x8000
    m.set_input_word(4, 0xBEEF)
    with pytest.raises(CycleBudgetExceeded):
        m.run(50)
    before_state = m.save_state()
    snap = m.snapshot()
    with pytest.raises(CycleBudgetExceeded):
        m.run(100_000)                           # writes HLTs over 8000H.. (they would be marked)
    assert m.save_state() != before_state
    m.rollback(snap)
    assert m.save_state() == before_state
    twin = Machine8080()
    twin.restore_state(before_state)
    with pytest.raises(CycleBudgetExceeded):
        m.run(7_001)
    with pytest.raises(CycleBudgetExceeded):
        twin.run(7_001)
    assert m.save_state() == twin.save_state()   # marks rebuilt identically: the same replay


def test_rollback_marks_the_hlts_of_memory_so_the_next_run_stops_at_them():
    """rollback() rebuilds the HLT marks from the memory it restored (a mark from the whole state image,
    registers first, would sit 28 bytes off and the next HLT would be an UnexpectedHalt)."""
    m = Machine8080(bytes(0x10) + bytes([0x76]))       # NOPs, then HLT at 0010H
    point = m.snapshot()
    assert m.run(1000).reason is StopReason.HALT
    m.rollback(point)
    result = m.run(1000)
    assert (result.reason, result.pc) == (StopReason.HALT, 0x11)
