"""Benchmark: the gain computer (the second 8080) at random operating points: time and accuracy.

    python benchmarks/bench_gain_computer.py [--variant thesis|full] [--points 1000] [--seed 21]
    python benchmarks/bench_gain_computer.py --convergence     # Newton-Kleinman steps from reset

Each point is a change of every input (speed 1-18 kn, c1, c2 8-12, iw1, iw2 1..5) after the previous
solution, as a boat would see it; the first is the cold start from reset. Prints the data-sheet T-states
and seconds at 2 MHz from the inputs to the posted gains, the computed gains against the float64 design
(the repo's Riccati solution, controller_fmu/design/riccati.py) per entry (max and RMS relative error),
and the order error bound at the corner of the input box (fp24_riccati.order_error_bound): absolute, and
relative to the order at that corner; for comparison the same bound for the gains rounded to fp24 (the
table ROM's own rounding). ROM and RAM of the gain computer against the control ROM's gain table.
"""

from __future__ import annotations

import argparse
import dataclasses
import random
import sys
import time

import numpy as np

from controller_fmu import channels as ch
from controller_fmu import fp24
from controller_fmu.build.gain_computer_rom import gain_computer, program_for, reference_gains, rom
from controller_fmu.build.roms import GAIN_ROWS
from controller_fmu.design import fp24_riccati as fr
from controller_fmu.gain_computer import CLOCK_HZ, WINDOW_SIZE
from controller_fmu.gain_table import THESIS_SCHEDULE, Variant


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--variant", default="thesis", choices=[v.value for v in Variant])
    p.add_argument("--points", type=int, default=1000)
    p.add_argument("--seed", type=int, default=21)
    p.add_argument("--convergence", action="store_true",
                   help="print the order error bound after 1..12 Newton-Kleinman steps from reset instead")
    args = p.parse_args(argv)
    if args.convergence:
        return convergence()
    if args.points < 1:
        print("bench_gain_computer: error: --points must be at least 1", file=sys.stderr)
        return 2
    variant = Variant.parse(args.variant)
    gc, program = gain_computer(variant), program_for(variant)
    rng = random.Random(args.seed)
    z = ch.ZERO_WORD
    t_states, steps, rel, bound, bound_rel, rounding = [], [], [], [], [], []
    restarts = rejected = 0
    now, wall = 0, time.perf_counter()
    for _ in range(args.points):
        inputs = (rng.randint(1000, 18000), rng.randint(ch.C_MIN_COUNTS, ch.C_MAX_COUNTS),
                  rng.randint(ch.C_MIN_COUNTS, ch.C_MAX_COUNTS), rng.randint(1, 5), rng.randint(1, 5))
        gc.sample(now, dict(zip(("speed", "c1", "c2", "iw1", "iw2"), (z + x for x in inputs))))
        now = gc.post_due
        gc.advance(now)
        t_states.append(gc.last_solution_t_states)
        left = gc.machine.read(program.cells["counter"], 1)[0]
        restarted = gc.machine.read(program.cells["retry"], 1)[0] < 2
        rejected += gc.machine.read(program.cells["rejected"], 1)[0]
        restarts += restarted
        steps.append(program.iterations * restarted + (program.iterations - left + 1 if left else program.iterations))
        got = np.array(gc.gain_values())
        want = reference_gains(variant, *inputs[:3], THESIS_SCHEDULE.w1[inputs[3] - 1],
                               THESIS_SCHEDULE.w2[inputs[4] - 1])
        rel.append(np.abs(got - want) / np.abs(want))
        corner = fr.order_error_bound(want, [0.0] * 8)
        err = fr.order_error_bound(got, want)
        bound.append(err)
        bound_rel.append([e / c for e, c in zip(err, corner)])
        rounding.append(fr.order_error_bound([fp24.to_float(fp24.from_float(x)) for x in want], want))
    wall = time.perf_counter() - wall
    t = np.array(t_states)
    rel, bound, bound_rel, rounding = (np.array(x) for x in (rel, bound, bound_rel, rounding))
    print(f"gain computer, {variant.value} model, {args.points} random operating points (seed {args.seed}), "
          f"Newton-Kleinman steps per solution min / mean / max {min(steps)} / {np.mean(steps):.1f} / "
          f"{max(steps)} ({restarts} restarts from the reset K: no convergence in {program.iterations} steps or K not "
          f"positive definite; {rejected} rejected); {wall:.1f} s of wall time")
    print(f"time to new gains: cold start {t[0]:,} T-states = {t[0] / CLOCK_HZ:.2f} s at 2 MHz; after a "
          f"change min / mean / max {t[1:].min() if len(t) > 1 else t[0]:,} / {t[1:].mean() if len(t) > 1 else t[0]:,.0f} / "
          f"{t.max():,} T-states = {t.max() / CLOCK_HZ:.2f} s at most")
    names = [f"G({i},{j})" for j in (1, 2) for i in (1, 2, 3, 4)]
    print("relative error per entry (max / RMS):")
    for n, col in zip(names, rel.T):
        print(f"  {n}: {col.max():.2e} / {np.sqrt(np.mean(col ** 2)):.2e}")
    for j, plane in enumerate(("stern", "bow")):
        print(f"order error bound, {plane}: max {bound[:, j].max():.2e} rad, RMS {np.sqrt(np.mean(bound[:, j] ** 2)):.2e} rad; "
              f"relative to the corner's order max {bound_rel[:, j].max():.2e}; "
              f"the gains rounded to fp24: max {rounding[:, j].max():.2e} rad (thesis bound 0.00119 rad)")
    image, _ = rom(variant)
    ram = program.cells["post7"] + 3 - 0x8000
    print(f"gain computer ROM {len(image):,} bytes (program {len(program.code):,}, cell image {len(program.init):,}); "
          f"RAM {ram:,} bytes (8000H-{0x8000 + ram - 1:04X}H) + window {WINDOW_SIZE} bytes; "
          f"the control ROM's gain table: {3 * 8 * GAIN_ROWS:,} bytes")
    return 0


def _without_exit(code: bytes) -> bytes:
    """The program with its JCONV made an op that never jumps (its target: the next op)."""
    code = bytearray(code)
    for pc in range(0, len(code), fr.OP_SIZE):
        if code[pc] == fr.Op.JCONV:
            code[pc + 5:pc + 7] = (pc + fr.OP_SIZE).to_bytes(2, "little")
    return bytes(code)


def convergence() -> int:
    """The fp24 model from reset with 1..12 Newton-Kleinman steps (no early exit) at the corners of the
    range (1 and 18 kn, the extreme weights): the largest order error bound relative to the corner's order."""
    from controller_fmu.build.gain_computer_rom import ROM_SCALES, SPEED_LSB_FTPS, VEHICLE
    from plant_fmu.vehicle import load_vehicle
    hat = fr.hat_model(load_vehicle(VEHICLE))
    s = THESIS_SCHEDULE
    points = [(u, c1, c2, w1, w2) for u in (1000, 18000) for c1, c2 in ((8192, 12288), (12288, 8192))
              for w1, w2 in ((s.w1[0], s.w2[-1]), (s.w1[-1], s.w2[0]))]
    print("largest order error bound relative to the corner's order, from reset, over 1 and 18 kn and the "
          "extreme weights:")
    for variant in Variant:
        k_start = fr.initial_k_hat(hat, variant, *fr.RESET_POINT)
        row = []
        for steps in range(1, 13):
            program = fr.build_program(hat, variant, ROM_SCALES, SPEED_LSB_FTPS, k_start, steps)
            program = dataclasses.replace(program, code=_without_exit(program.code))
            worst = 0.0
            for point in points:
                memory = fr.fresh_memory(program)
                for k, v in enumerate(point):
                    memory[program.inputs + 3 * k:program.inputs + 3 * k + 3] = fp24.from_float(v)
                fr.run_program(program, memory)
                got = fr.to_float_list(memory, [program.post + 3 * k for k in range(8)])
                want = reference_gains(variant, *point)
                err, corner = fr.order_error_bound(got, want), fr.order_error_bound(want, [0.0] * 8)
                worst = max(worst, *(e / c for e, c in zip(err, corner)))
            row.append(f"{steps}: {worst:.1e}")
        print(f"  {variant.value}: " + ", ".join(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
