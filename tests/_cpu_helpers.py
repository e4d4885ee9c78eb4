"""Runs fp24.asm routines on the emulated 8080 over tables of operands (shared by tests and benchmarks)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controller_fmu.cpu import Machine8080, Timing
from controller_fmu.build.toolchain import assemble

FIRMWARE = Path(__file__).resolve().parent.parent / "controller_fmu" / "firmware"
TABLE = 0x9000
RECORD = 9
MAX_RECORDS = (0xFE00 - TABLE) // RECORD
HCNT, HPTR, HOP = 0x8010, 0x8012, 0x8014
# routine name -> entry symbol used through the harness (adapters for non-float operands)
ENTRY = {"fadd": "FADD", "fsub": "FSUB", "fmul": "FMUL", "fneg": "FNEG", "fscale": "FSCALE",
         "ffloat": "TFLT", "finteg": "TINT", "fcmp": "TCMP", "fsgn": "TSGN"}


class Fp24Rig:
    """fp24.asm + fp24_harness.asm assembled and loaded into a Machine8080."""

    def __init__(self, out_dir: Path, timing: Timing = Timing.EMULATOR) -> None:
        result = assemble([FIRMWARE / "fp24_harness.asm", FIRMWARE / "fp24.asm"], out_dir, name="fp24_test")
        self.symbols = result.symbols
        self.machine = Machine8080(result.image, timing=timing)

    def run(self, routine: str, x: np.ndarray, y: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """x, y: (N, 3) uint8 operand bytes (y: FSCALE's power in column 0). Returns z (N, 3) and T-states."""
        n = len(x)
        y = np.zeros((n, 3), np.uint8) if y is None else y
        out = np.empty((n, 3), np.uint8)
        t_states = 0
        m = self.machine
        for start in range(0, n, MAX_RECORDS):
            stop = min(start + MAX_RECORDS, n)
            table = np.zeros((stop - start, RECORD), np.uint8)
            table[:, 0:3], table[:, 3:6] = x[start:stop], y[start:stop]
            m.write(TABLE, table.tobytes())
            m.write(HCNT, (stop - start).to_bytes(2, "little") + TABLE.to_bytes(2, "little")
                    + self.symbols[ENTRY[routine]].to_bytes(2, "little"))
            t_states += m.call(self.symbols["HLOOP"], 4_000_000_000).t_states
            done = np.frombuffer(m.read(TABLE, (stop - start) * RECORD), np.uint8).reshape(-1, RECORD)
            out[start:stop] = done[:, 6:9]
        return out, t_states

    def cost(self, symbol: str, x: bytes = bytes(3), y: bytes = bytes(3), *, a: int = 0,
             hl: int | None = None) -> tuple[bytes, int]:
        """Call one routine directly (HL -> x or HL = `hl`, DE -> y, BC -> z, A = a): result bytes at z and
        the T-states from entry to return (RET included, the caller's CALL not)."""
        m = self.machine
        m.write(TABLE, bytes(x) + bytes(y) + bytes(3))
        m.hl = TABLE if hl is None else hl
        m.de, m.bc, m.a = TABLE + 3, TABLE + 6, a
        result = m.call(self.symbols[symbol], 1_000_000)
        return m.read(TABLE + 6, 3), result.t_states


def random_floats(rng: np.random.Generator, n: int, zero_fraction: float = 0.02) -> np.ndarray:
    """Valid float24 bytes: normalized mantissa, any sign and exponent, some zeros."""
    out = np.empty((n, 3), np.uint8)
    out[:, 0] = rng.integers(0x80, 0x100, n)
    out[:, 1] = rng.integers(0, 0x100, n)
    out[:, 2] = rng.integers(0, 0x100, n)
    out[rng.random(n) < zero_fraction] = 0
    return out


def near_partners(rng: np.random.Generator, x: np.ndarray, spread: int = 20) -> np.ndarray:
    """Operands whose exponents lie within `spread` of x's (exercises alignment and cancellation)."""
    y = random_floats(rng, len(x))
    exp = (x[:, 2].astype(int) & 0x7F) + rng.integers(-spread, spread + 1, len(x))
    y[:, 2] = (y[:, 2] & 0x80) | np.clip(exp, 0, 127)
    same = rng.random(len(x)) < 0.1            # equal mantissa high bytes: deep cancellation
    y[same, 0] = x[same, 0]
    y[x[:, 0] == 0] = random_floats(rng, int((x[:, 0] == 0).sum()), 0.0)
    return y
