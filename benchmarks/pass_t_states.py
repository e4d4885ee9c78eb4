"""T-states of one Controller8080 control pass (RST 7 acknowledge to HLT) on the bundled ROMs (both rate estimators).

    python benchmarks/pass_t_states.py [--points 2000] [--seed 5]

In-process on controller_fmu.firmware_runner.ControllerMachine, in both timings: Intel data-sheet counts
(exact_timing true) and the z80 package's counts (exact_timing false, what the FMU's `cycles` reports by
default). Two samples per ROM:
- random operating points across the envelope (tests/test_controller_firmware.py random_operating_points:
  each with a smooth 5-sample history put into the firmware's RAM before the pass);
- the boat at rest on its order (the FMU's default inputs, histories full): every error and rate is 0;
and both again with the heading autopilot and the trim loop switched on (random headings and orders for
the random points: the heading history is the previous points', its rate as large as it gets).
The Kalman ROMs' filter state is what the previous point left (the points are independent: their innovations
are large, the fp24 operands as varied as they get).
Deterministic for a given seed; docs/controller.md's timing table is this output (`python gendocs.py`).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from controller_fmu import channels as ch  # noqa: E402
from controller_fmu.cpu import Timing  # noqa: E402
from controller_fmu.build.roms import build_roms  # noqa: E402
from controller_fmu.firmware_runner import ControllerMachine  # noqa: E402
from controller_fmu.channels import AdcWords  # noqa: E402
from fmu_common import thesis  # noqa: E402
from tests.test_controller_firmware import H, random_operating_points, set_history  # noqa: E402

POINTS = 2000
SEED = 5
CLOCK_HZ = int(thesis.CLOCK_FREQUENCY)  # the FMU's default clock_frequency
# trimmed, nominal weights, limiter on
REST = AdcWords(ch.DEPTH.word(thesis.TRIM_DEPTH), ch.PITCH.word(0.0), ch.SPEED.word(thesis.TRIM_SPEED),
                ch.DEPTH.word(thesis.TRIM_DEPTH), ch.PITCH.word(0.0), ch.C1.word(thesis.NOMINAL_CONTROL_WEIGHT),
                ch.C2.word(thesis.NOMINAL_CONTROL_WEIGHT), ch.IW1.word(thesis.NOMINAL_WEIGHT_SELECTOR),
                ch.IW2.word(thesis.NOMINAL_WEIGHT_SELECTOR), True)


@dataclass(frozen=True)
class Sample:
    variant: ch.GainVariant
    name: str
    estimator: ch.RateEstimator
    datasheet: np.ndarray   # T-states per pass, Intel data sheet
    z80: np.ndarray         # the same passes in the z80 package's counts


ALL_ON = ch.SWITCH_HEADING | ch.SWITCH_TRIM   # the heading autopilot and the trim loop


def random_points(image: bytes, symbols: dict[str, int], points: int, seed: int,
                  switches: int = 0) -> tuple[np.ndarray, ...]:
    machines = [ControllerMachine(image, H, timing) for timing in (Timing.DATASHEET, Timing.EMULATOR)]
    costs: tuple[list[int], list[int]] = ([], [])
    headings = np.random.default_rng(seed + 1).integers(0, 0x10000, (points, 2))
    for (words, depth_words, pitch_words), heading in zip(
            random_operating_points(np.random.default_rng(seed), points), headings):
        for machine, sink in zip(machines, costs):
            set_history(machine, symbols, depth_words[:4], pitch_words[:4])
            sink.append(machine.sample(*words.sample(), heading=tuple(int(w) for w in heading),
                                       switches=switches).t_states)
    return tuple(np.array(c) for c in costs)


def at_rest(image: bytes, switches: int = 0) -> tuple[np.ndarray, ...]:
    costs = []
    for timing in (Timing.DATASHEET, Timing.EMULATOR):
        machine = ControllerMachine(image, H, timing)
        for _ in range(ch.HISTORY):     # the first pass fills the histories; then they hold 5 equal samples
            machine.sample(*REST.sample(), switches=switches)
        costs.append(np.array([machine.sample(*REST.sample(), switches=switches).t_states]))
    return tuple(costs)


def measure(images: dict[ch.GainVariant, bytes], symbols: dict[str, int], points: int = POINTS,
            seed: int = SEED, estimator: ch.RateEstimator = ch.RateEstimator.LSQ5) -> list[Sample]:
    samples = []
    for variant, image in images.items():
        samples.append(Sample(variant, f"{points:,} random operating points, seed {seed}", estimator,
                              *random_points(image, symbols, points, seed)))
        samples.append(Sample(variant, "at rest on the order", estimator, *at_rest(image)))
        samples.append(Sample(variant, f"the same {points:,} points, heading and trim on", estimator,
                              *random_points(image, symbols, points, seed, ALL_ON)))
        samples.append(Sample(variant, "at rest, heading and trim on", estimator, *at_rest(image, ALL_ON)))
    return samples


def measure_all(out: Path, points: int = POINTS, seed: int = SEED) -> list[Sample]:
    """Both rate estimators' ROMs, built into `out`."""
    samples = []
    for estimator in ch.RateEstimator:
        code, images = build_roms(out, estimator)
        samples += measure(images, code.symbols, points, seed, estimator)
    return samples


def longest(samples: list[Sample]) -> str:
    """The longest pass per rate estimator, in T-states and ms at the default clock."""
    parts = []
    for estimator in ch.RateEstimator:
        worst = max(int(s.datasheet.max()) for s in samples if s.estimator is estimator)
        parts.append(f"{estimator.value} {worst:,} data-sheet T-states = {worst / CLOCK_HZ * 1e3:.1f} ms")
    return "; ".join(parts)


def markdown(samples: list[Sample]) -> str:
    lines = ["| ROM | sample | data-sheet T-states min / mean / max | z80 counts min / mean / max |",
             "|---|---|---:|---:|"]
    for s in samples:
        cells = [f"{int(a[0]):,}" if len(a) == 1 else f"{int(a.min()):,} / {a.mean():,.0f} / {int(a.max()):,}"
                 for a in (s.datasheet, s.z80)]
        rom = s.variant.value + ("" if s.estimator is ch.RateEstimator.LSQ5 else f", {s.estimator.value}")
        lines.append(f"| {rom} | {s.name} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=POINTS, help="random operating points per ROM")
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        samples = measure_all(Path(tmp), args.points, args.seed)
    print(markdown(samples))
    print(f"longest pass at 2 MHz: {longest(samples)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
