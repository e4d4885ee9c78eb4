"""Closed loop with gains from the gain computer beside the table: the thesis 60 ft depth change.

    python benchmarks/gain_computer_closed_loop.py [--plant fmus/native/SubmarinePlant.fmu]
                                                   [--controller fmus/Controller8080.fmu]

Runs thesis-depth-60ft (15 kn, a table speed) and the same change at 15.5 kn and at 1.5 kn (between two
table speeds: the table flies on the 15 kn and 1 kn rows) twice: with the controller FMU (table gains) and
with the two 8080s in process (ComputedGainsController: the computed-gains control ROM and the gain
computer, the FMU's A/D words and D/A scaling; Float64Controller of plane_chatter.py gives the FMU
interface). Prints the largest differences of depth, pitch and planes, and for each run the thesis's cost
J = integral of (w1 dz^2 + w2 theta^2 + c1 ds^2 + c2 db^2) dt (ft, rad; w1 = 1, w2 = 3000, c = 10) from
the order change on, which the computed gains minimise for the linear model at the actual speed.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from plane_chatter import Float64Controller  # noqa: E402

from controller_fmu.build.gain_computer_rom import computed_control_rom, gain_computer  # noqa: E402
from controller_fmu.firmware_runner import ControllerMachine  # noqa: E402
from controller_fmu.gain_computer import CLOCK_HZ, ComputedGainsController  # noqa: E402
from orchestrator.fmu_instance import FmuInstance  # noqa: E402
from orchestrator.master import run, run_instances  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

FT = 0.3048
BASE = ROOT / "orchestrator" / "scenarios" / "thesis-depth-60ft.toml"
CASES = {"thesis-depth-60ft (15 kn)": None, "at 15.5 kn": 15.5 * 1.689, "at 1.5 kn": 1.5 * 1.689}
CHANGE_S = 100.0


class DualCpuController(Float64Controller):
    """The controller FMU's interface around the two 8080s."""

    def __init__(self, controller_fmu: Path, rom_dir: Path):
        super().__init__(controller_fmu, "lsq5")
        self.rom_dir = rom_dir
        self.pair = None

    def initialize(self, start_time=0.0, stop_time=None, parameters=None):
        super().initialize(start_time, stop_time, parameters)
        variant = self.values["gains"]
        image = computed_control_rom(variant, self.rom_dir / variant)
        self.pair = ComputedGainsController(ControllerMachine(image), gain_computer(variant),
                                            round(float(self.values["sample_period"]) * CLOCK_HZ))

    def do_step(self, time: float, step: float) -> None:
        from controller_fmu.controller8080_fmu import adc_words
        ch, v = self.ch, self.values
        words = adc_words(v["depth"], v["pitch"], v["speed"], v["ordered_depth"], v["ordered_pitch"], v["c1"],
                          v["c2"], v["iw1"], v["iw2"])
        result = self.pair.sample(words, bool(v["error_limiter"]))
        v["dac_stern"], v["dac_bow"] = result.stern_word, result.bow_word
        v["stern_plane_order"], v["bow_plane_order"] = ch.STERN.value(result.stern_word), ch.BOW.value(result.bow_word)


def scenario_at(speed_ftps: float | None, tmp: Path):
    if speed_ftps is None:
        return load_scenario(BASE)
    text = BASE.read_text().replace("speed_ftps = 25.34", f"speed_ftps = {speed_ftps:.4f}")
    path = tmp / f"depth-60ft-{speed_ftps:.3f}.toml"
    path.write_text(text.replace('name = "thesis-depth-60ft"', f'name = "depth-60ft-u{speed_ftps:.3f}"'))
    return load_scenario(path)


def cost(result) -> float:
    t, s = result.time, result.signals
    keep = t >= CHANGE_S
    ordered = np.array([result.scenario.commands_at(x)["ordered_depth"] for x in t[keep]])
    dz = (s["plant.depth"][keep] - ordered) / FT
    terms = dz ** 2 + 3000.0 * s["plant.pitch"][keep] ** 2 + 10.0 * (s["plant.stern_plane"][keep] ** 2
                                                                     + s["plant.bow_plane"][keep] ** 2)
    return float(np.sum(terms[:-1] * np.diff(t[keep])))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    native = ROOT / "fmus" / "native" / "SubmarinePlant.fmu"
    p.add_argument("--plant", type=Path, default=native if native.exists() else ROOT / "fmus" / "SubmarinePlant.fmu")
    p.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="gain-computer-loop-") as tmp:
        tmp = Path(tmp)
        for label, speed in CASES.items():
            scenario = scenario_at(speed, tmp)
            table = run(scenario, args.plant, args.controller)
            dual = DualCpuController(args.controller, tmp)
            with FmuInstance(args.plant, "plant") as plant:
                computed = run_instances(scenario, plant, dual)
            a, b = table.signals, computed.signals
            diff = {name: float(np.max(np.abs(a[f"plant.{name}"] - b[f"plant.{name}"]))) for name in
                    ("depth", "pitch", "stern_plane", "bow_plane")}
            gc = dual.pair.computer
            print(f"{label}: max |computed - table| depth {diff['depth'] / FT:.3f} ft, pitch "
                  f"{math.degrees(diff['pitch']):.3f} deg, stern {math.degrees(diff['stern_plane']):.3f} deg, "
                  f"bow {math.degrees(diff['bow_plane']):.3f} deg; cost J from {CHANGE_S:g} s: table "
                  f"{cost(table):.1f}, computed {cost(computed):.1f}; gain computer: {gc.solutions} solutions, "
                  f"the last took {gc.last_solution_t_states / CLOCK_HZ:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
