"""Benchmark the emulated 8080: throughput, per-call overhead, fp24 routine costs (not a test; prints figures).

    python benchmarks/bench_cpu.py [--samples 2000]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from controller_fmu import fp24  # noqa: E402
from controller_fmu.cpu import Machine8080, Timing  # noqa: E402
from fmu_common import thesis  # noqa: E402
from tests._cpu_helpers import Fp24Rig, near_partners, random_floats  # noqa: E402

CLOCK_HZ = int(thesis.CLOCK_FREQUENCY)  # the INTELLEC 8 / 8080 clock assumed by the project (no clock figure survived the OCR)

# A loop of the controller's flavour: port input, memory reads/writes, 16-bit arithmetic, port output.
#   LXI SP,0FF00H ; LXI B,0 ; LXI H,9000H ; loop: IN 0 ; MOV M,A ; MOV E,M ; XCHG ; XCHG ; OUT 20H ;
#   DCX B ; MOV A,B ; ORA C ; JNZ loop ; HLT       (66 T-states per pass, 65536 passes)
LOOP = bytes([0x31, 0x00, 0xFF, 0x01, 0x00, 0x00, 0x21, 0x00, 0x90,
              0xDB, 0x00, 0x77, 0x5E, 0xEB, 0xEB, 0xD3, 0x20, 0x0B, 0x78, 0xB1, 0xC2, 0x09, 0x00, 0x76])


def throughput(timing: Timing, repeats: int) -> tuple[float, int]:
    m = Machine8080(LOOP, timing=timing)
    t_states = 0
    start = time.perf_counter()
    for _ in range(repeats):
        m.pc = 0
        t_states += m.run(100_000_000, stop_at=len(LOOP) - 1).t_states  # stop before the HLT
    elapsed = time.perf_counter() - start
    return t_states / elapsed / 1e6, t_states


def fp_throughput(timing: Timing, n: int) -> float:
    """MHz-equivalent on fp24 arithmetic (FMUL and FADD over a table through the harness, no port I/O)."""
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as tmp:
        rig = Fp24Rig(Path(tmp), timing=timing)
        x, y = random_floats(rng, n), random_floats(rng, n)
        start = time.perf_counter()
        t_states = rig.run("fmul", x, y)[1] + rig.run("fadd", x, y)[1]
        return t_states / (time.perf_counter() - start) / 1e6


def call_overhead(n: int) -> float:
    m = Machine8080(bytes([0xC9]))  # RET
    start = time.perf_counter()
    for _ in range(n):
        m.call(0, 1000)
    return (time.perf_counter() - start) / n * 1e6


def routine_costs(samples: int) -> list[tuple[str, int, float, int]]:
    rng = np.random.default_rng(2024)
    with tempfile.TemporaryDirectory() as tmp:
        rig = Fp24Rig(Path(tmp), timing=Timing.DATASHEET)
        x = random_floats(rng, samples, zero_fraction=0.0)
        y = near_partners(rng, x)
        y_far = random_floats(rng, samples, zero_fraction=0.0)
        words = rng.integers(0, 0x10000, samples)
        ints = [fp24.from_float(float(rng.uniform(-30000, 30000))) for _ in range(samples)]
        powers = rng.integers(-8, 9, samples)
        cases = {
            "FADD (exponents within 20)": lambda i: rig.cost("FADD", bytes(x[i]), bytes(y[i])),
            "FADD (any exponents)": lambda i: rig.cost("FADD", bytes(x[i]), bytes(y_far[i])),
            "FSUB (exponents within 20)": lambda i: rig.cost("FSUB", bytes(x[i]), bytes(y[i])),
            "FMUL": lambda i: rig.cost("FMUL", bytes(x[i]), bytes(y_far[i])),
            "FNEG": lambda i: rig.cost("FNEG", bytes(x[i])),
            "FSCALE (-8..8)": lambda i: rig.cost("FSCALE", bytes(x[i]), a=int(powers[i]) & 0xFF),
            "FFLOAT": lambda i: rig.cost("FFLOAT", hl=int(words[i])),
            "FINTEG (|x| < 30000)": lambda i: rig.cost("FINTEG", ints[i]),
            "FCMP (exponents within 20)": lambda i: rig.cost("FCMP", bytes(x[i]), bytes(y[i])),
            "FSGN": lambda i: rig.cost("FSGN", bytes(x[i])),
        }
        rows = []
        for name, run in cases.items():
            t = np.array([run(i)[1] for i in range(samples)])
            rows.append((name, int(t.min()), float(t.mean()), int(t.max())))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2000, help="random operands per routine")
    parser.add_argument("--repeats", type=int, default=20, help="runs of the 4.3 M T-state loop per mode")
    args = parser.parse_args()

    print("Emulator throughput inside Machine8080, I/O-heavy loop (an IN and an OUT every 66 T-states):")
    for timing in Timing:
        mhz, t_states = throughput(timing, args.repeats)
        print(f"  {timing.value:9s}: {mhz:8.1f} MHz-equivalent = {mhz / (CLOCK_HZ / 1e6):6.1f} x a 2 MHz 8080 "
              f"({t_states} T-states)")
    print("Emulator throughput on fp24 arithmetic (FMUL + FADD, 20000 each, no port I/O):")
    for timing in Timing:
        mhz = fp_throughput(timing, 20_000)
        print(f"  {timing.value:9s}: {mhz:8.1f} MHz-equivalent = {mhz / (CLOCK_HZ / 1e6):6.1f} x a 2 MHz 8080")
    overhead = call_overhead(20_000)
    print(f"Per-call overhead of Machine8080.call() on a bare RET: {overhead:.2f} us "
          f"(= {overhead * CLOCK_HZ / 1e6:.0f} T-states of a 2 MHz 8080)")
    print(f"\nfp24 routine cost, data-sheet T-states, {args.samples} random operands "
          "(from entry to RET, the caller's CALL (17) not included):")
    print("| routine | min | mean | max | mean us at 2 MHz |")
    print("|---|---:|---:|---:|---:|")
    for name, lo, mean, hi in routine_costs(args.samples):
        print(f"| {name} | {lo} | {mean:.0f} | {hi} | {mean / CLOCK_HZ * 1e6:.0f} |")


if __name__ == "__main__":
    main()
