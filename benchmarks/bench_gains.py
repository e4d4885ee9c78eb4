"""Benchmark: build the whole gain table (18 speeds x 5 w1 x 5 w2) and say where the time goes.

    python benchmarks/bench_gains.py [--vehicle NAME] [--variant thesis|full] [--repeat N]

Budget: at most 10 s per table (aim 2 s). Prints the best of N runs, split into the linear models and
checks, the algebraic Riccati solution (the table itself) and the backward Riccati integration (settle times).
"""

from __future__ import annotations

import argparse
import sys
import time

from controller_fmu.design.tabulate import gain_table
from controller_fmu.gain_table import Variant
from fmu_common.errors import ProjectError
from plant_fmu.vehicle import load_vehicle

BUDGET_S = 10.0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vehicle", default="hypothetical-sub")
    p.add_argument("--variant", default="thesis")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args(argv)
    try:
        vehicle = load_vehicle(args.vehicle)
        variant = Variant.parse(args.variant)
    except ProjectError as exc:
        print(f"bench_gains: error: {exc}", file=sys.stderr)
        return 2
    best = None
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        table = gain_table(vehicle, variant)
        total = time.perf_counter() - t0
        if best is None or total < best[0]:
            best = (total, table)
    total, table = best
    are, ric = table.timings["are_s"], table.timings["riccati_s"]
    n = table.ff.shape[0] * table.ff.shape[1] * table.ff.shape[2]
    steps = round(table.t_final / table.step)
    print(f"gain table {list(table.ff.shape)} ({n} gain sets), {vehicle.name}, {variant.value} model, "
          f"best of {args.repeat}:")
    print(f"  total                          {total:7.3f} s")
    print(f"  algebraic Riccati (table)      {are:7.3f} s  ({1e3 * are / n:.3f} ms per gain set)")
    print(f"  Riccati integration (settle)   {ric:7.3f} s  ({steps} RK4 steps of {table.step:g} s, "
          f"all {n} sets at once)")
    print(f"  linear models, checks, rest    {total - are - ric:7.3f} s")
    print(f"  budget {BUDGET_S:g} s: {'ok' if total <= BUDGET_S else 'EXCEEDED'}")
    return 0 if total <= BUDGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
