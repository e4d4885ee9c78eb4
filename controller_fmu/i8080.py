"""Intel 8080 opcode table derived from the instruction encoding and the Intel 8080 data sheet.

Written independently of both the assembler (um80) and the emulator (z80 package) so that each of them can be
checked against it: every documented opcode (244 of 256) with its Intel mnemonic, length in bytes and the
data-sheet T-states (for conditional CALL/RET: taken / not taken).
"""

from __future__ import annotations

from dataclasses import dataclass

REGS = ("B", "C", "D", "E", "H", "L", "M", "A")
PAIRS_SP = ("B", "D", "H", "SP")
PAIRS_PSW = ("B", "D", "H", "PSW")
CONDITIONS = ("NZ", "Z", "NC", "C", "PO", "PE", "P", "M")
ALU_REG = ("ADD", "ADC", "SUB", "SBB", "ANA", "XRA", "ORA", "CMP")
ALU_IMM = ("ADI", "ACI", "SUI", "SBI", "ANI", "XRI", "ORI", "CPI")
# Placeholders in templates: n = 8-bit operand, nn = 16-bit operand.
IMM8 = "n"
IMM16 = "nn"


@dataclass(frozen=True)
class Opcode:
    code: int
    mnemonic: str        # e.g. "MOV B,M", "MVI A,n", "LXI H,nn"
    length: int
    t_states: int        # unconditional / branch taken
    t_states_not_taken: int  # equals t_states except for conditional CALL and RET


def _build() -> dict[int, Opcode]:
    table: dict[int, Opcode] = {}

    def put(code: int, text: str, length: int, t: int, t_not: int | None = None) -> None:
        if code in table:
            raise RuntimeError(f"opcode {code:02X} defined twice")  # guards the derivation itself
        table[code] = Opcode(code, text, length, t, t if t_not is None else t_not)

    for dst in range(8):
        for src in range(8):
            code = 0x40 | dst << 3 | src
            if code == 0x76:
                put(code, "HLT", 1, 7)
            else:
                put(code, f"MOV {REGS[dst]},{REGS[src]}", 1, 7 if 6 in (dst, src) else 5)
    for r in range(8):
        put(0x06 | r << 3, f"MVI {REGS[r]},{IMM8}", 2, 10 if r == 6 else 7)
        put(0x04 | r << 3, f"INR {REGS[r]}", 1, 10 if r == 6 else 5)
        put(0x05 | r << 3, f"DCR {REGS[r]}", 1, 10 if r == 6 else 5)
        for op in range(8):
            put(0x80 | op << 3 | r, f"{ALU_REG[op]} {REGS[r]}", 1, 7 if r == 6 else 4)
    for op in range(8):
        put(0xC6 | op << 3, f"{ALU_IMM[op]} {IMM8}", 2, 7)
        put(0xC7 | op << 3, f"RST {op}", 1, 11)
        put(0xC0 | op << 3, f"R{CONDITIONS[op]}", 1, 11, 5)
        put(0xC2 | op << 3, f"J{CONDITIONS[op]} {IMM16}", 3, 10)
        put(0xC4 | op << 3, f"C{CONDITIONS[op]} {IMM16}", 3, 17, 11)
    for p in range(4):
        put(0x01 | p << 4, f"LXI {PAIRS_SP[p]},{IMM16}", 3, 10)
        put(0x09 | p << 4, f"DAD {PAIRS_SP[p]}", 1, 10)
        put(0x03 | p << 4, f"INX {PAIRS_SP[p]}", 1, 5)
        put(0x0B | p << 4, f"DCX {PAIRS_SP[p]}", 1, 5)
        put(0xC5 | p << 4, f"PUSH {PAIRS_PSW[p]}", 1, 11)
        put(0xC1 | p << 4, f"POP {PAIRS_PSW[p]}", 1, 10)
    for p in range(2):
        put(0x02 | p << 4, f"STAX {PAIRS_SP[p]}", 1, 7)
        put(0x0A | p << 4, f"LDAX {PAIRS_SP[p]}", 1, 7)
    for code, text, length, t in (
            (0x00, "NOP", 1, 4), (0x07, "RLC", 1, 4), (0x0F, "RRC", 1, 4), (0x17, "RAL", 1, 4),
            (0x1F, "RAR", 1, 4), (0x22, f"SHLD {IMM16}", 3, 16), (0x27, "DAA", 1, 4),
            (0x2A, f"LHLD {IMM16}", 3, 16), (0x2F, "CMA", 1, 4), (0x32, f"STA {IMM16}", 3, 13),
            (0x37, "STC", 1, 4), (0x3A, f"LDA {IMM16}", 3, 13), (0x3F, "CMC", 1, 4),
            (0xC3, f"JMP {IMM16}", 3, 10), (0xC9, "RET", 1, 10), (0xCD, f"CALL {IMM16}", 3, 17),
            (0xD3, f"OUT {IMM8}", 2, 10), (0xDB, f"IN {IMM8}", 2, 10), (0xE3, "XTHL", 1, 18),
            (0xE9, "PCHL", 1, 5), (0xEB, "XCHG", 1, 4), (0xF3, "DI", 1, 4), (0xF9, "SPHL", 1, 5),
            (0xFB, "EI", 1, 4)):
        put(code, text, length, t)
    return dict(sorted(table.items()))


OPCODES: dict[int, Opcode] = _build()

# Opcodes the z80 package's i8080 core charges one T-state more than the data sheet (measured, z80 1.2.0):
# MOV r,M and MOV M,r (8 instead of 7) and XCHG (5 instead of 4). See docs/8080.md.
EMULATOR_EXTRA_T_STATE = frozenset(
    [0x46 | r << 3 for r in range(8) if r != 6] + [0x70 | r for r in range(8) if r != 6] + [0xEB])
