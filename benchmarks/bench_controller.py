"""What one Controller8080 doStep costs under fmpy, split into 8080 emulation and interface overhead.

    python benchmarks/bench_controller.py [--fmu fmus/Controller8080.fmu] [--steps 2000]

For exact_timing false (Timing.EMULATOR) and true (Timing.DATASHEET), with a manoeuvring input (every
A/D word changes every step, errors inside and beyond the limiter):
- wall time per doStep through fmpy, with the seven analogue inputs set and the two orders, compute_time and
  cycles read through FmuInstance.writer/reader, as the master does;
- the same passes in-process on controller_fmu.firmware_runner.ControllerMachine (the 8080 run alone, plus
  the machine snapshot the FMU takes before each pass);
- the difference: the FMI interface (fmpy, pythonfmu, variable get/set, quantisation).
Target: <= 200 us per full control pass with exact_timing false (aim 100 us).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from controller_fmu import channels as ch  # noqa: E402
from controller_fmu.cpu import Timing  # noqa: E402
from controller_fmu.build.roms import build_roms  # noqa: E402
from controller_fmu.firmware_runner import ControllerMachine  # noqa: E402
from controller_fmu.channels import AdcWords  # noqa: E402
from fmu_common import thesis  # noqa: E402
from fmu_common.units import FT  # noqa: E402
from orchestrator.fmu_instance import FmuInstance  # noqa: E402

H = thesis.SAMPLE_PERIOD
INPUTS = ("depth", "pitch", "speed", "ordered_depth", "ordered_pitch", "c1", "c2")
READ = ("stern_plane_order", "bow_plane_order", "compute_time")


def trajectory(n: int) -> np.ndarray:
    """n x 7 inputs (SI) of a boat weaving in depth and pitch at varying speed."""
    t = np.arange(n) * H
    depth = (100.0 + 8.0 * np.sin(t / 9.0)) * FT
    pitch = np.radians(6.0) * np.sin(t / 7.0)
    speed = (20.0 + 8.0 * np.sin(t / 31.0)) * FT
    return np.column_stack([depth, pitch, speed, np.full(n, 100.0 * FT), np.zeros(n),
                            9.0 + np.sin(t / 5.0), 11.0 - np.sin(t / 5.0)])


def through_fmu(fmu_path: Path, rows: np.ndarray, exact: bool) -> tuple[float, float]:
    """(wall s per doStep incl. set/get, mean cycles)."""
    with FmuInstance(fmu_path) as fmu:
        fmu.initialize(parameters={"exact_timing": exact})
        write_inputs, read_outputs = fmu.writer(INPUTS), fmu.reader(READ + ("cycles",))
        cycles = 0
        start = time.perf_counter()
        for k, row in enumerate(rows.tolist()):
            write_inputs(row)
            fmu.do_step(k * H, H)
            cycles += read_outputs()[-1]
        return (time.perf_counter() - start) / len(rows), cycles / len(rows)


def in_process(image: bytes, rows: np.ndarray, exact: bool) -> float:
    cm = ControllerMachine(image, H, Timing.DATASHEET if exact else Timing.EMULATOR)
    samples = [AdcWords(ch.DEPTH.word(r[0]), ch.PITCH.word(r[1]), ch.SPEED.word(r[2]), ch.DEPTH.word(r[3]),
                        ch.PITCH.word(r[4]), ch.C1.word(r[5]), ch.C2.word(r[6]), 0x8003, 0x8003, True).sample()
               for r in rows]
    start = time.perf_counter()
    for words, limiter in samples:
        cm.snapshot()    # the FMU's roll-back snapshot before each pass
        cm.sample(words, limiter)
    return (time.perf_counter() - start) / len(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"bench_controller: {args.fmu} does not exist; run python build.py first", file=sys.stderr)
        return 1
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        image = build_roms(Path(tmp))[1][ch.GainVariant.THESIS]
    rows = trajectory(args.steps)
    print(f"Controller8080 doStep, {args.steps} steps of {H} s, manoeuvring inputs")
    print(f"{'exact_timing':>12} {'doStep+I/O us':>14} {'8080 us':>9} {'interface us':>13} "
          f"{'interface %':>12} {'cycles':>8} {'MHz-equiv':>10}")
    for exact in (False, True):
        in_process(image, rows[:50], exact)  # warm up
        fmu_s, cycles = through_fmu(args.fmu, rows, exact)
        cpu_s = in_process(image, rows, exact)
        print(f"{str(exact):>12} {fmu_s * 1e6:14.1f} {cpu_s * 1e6:9.1f} {(fmu_s - cpu_s) * 1e6:13.1f} "
              f"{100 * (fmu_s - cpu_s) / fmu_s:11.0f}% {cycles:8.0f} {cycles / cpu_s / 1e6:10.0f}")
    print("target: <= 200 us per doStep with exact_timing false (aim 100 us)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
