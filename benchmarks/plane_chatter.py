"""Plane activity after a depth change: the 5-point derivative against the Kalman filter (the chatter goal, docs/controller.md).

    python benchmarks/plane_chatter.py [--scenario thesis-depth-60ft] [--duration 4000] [--sea-duration 1000]
                                       [--settled 250] [--seeds 1 2] [--plant F] [--controller F]
                                       [--sigma-a DEPTH_FTPS2 PITCH_RADPS2] [--float64]

Runs the scenario once per controller `rate_estimator` in calm water, held to --duration, and in sea state 4
(head sea, one run per wave seed), held to --sea-duration, through our master, and prints over
t >= --settled (the boat at its ordered depth: what moves the planes is the quantised depth and pitch, and
the waves): per plane the RMS plane rate (deg/s, of the actual plane angle, sample to sample) and the reversals per
minute (turning points beyond a 0.1 deg hysteresis, report.reversals), and the RMS depth and pitch errors; then the ratios lsq5 / kalman
(the chatter goal: both activity ratios >= 3 for both planes at a depth-error ratio kalman / lsq5 <= 1).
--sigma-a runs "kalman" on a Kalman ROM designed for other noise levels (design/kalman.py's DARE, the thesis
gain table, passed as the `firmware` parameter) instead of the shipped one: how the design was chosen.
--float64 runs every estimator on a float64 stand-in for the controller FMU (Float64Controller: the same A/D
words, reference_law's law, no fp24) and adds "kalman-wave", the wave filter of design/wave_filter.py, which
no ROM runs: the feasibility study of docs/controller.md ("Wave filter"); the ratios are then against the
float64 lsq5.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.fmu_instance import FmuInstance, read_fmu  # noqa: E402
from orchestrator.master import run, run_instances  # noqa: E402
from orchestrator.report import reversals, rms, rms_rate  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

ESTIMATORS = ("lsq5", "kalman")
FLOAT64_ESTIMATORS = ("lsq5", "kalman", "kalman-wave")
PLANES = ("stern_plane", "bow_plane")
SEA_STATE = 4
# The plant starts heading north (heading 0, its default) and the depth change holds it there; waves from
# north (wave_direction 0 rad, where they come from) meet the bow: a head sea.
HEAD_SEA_DIRECTION = 0.0   # rad


def activity(times: np.ndarray, plane: np.ndarray) -> tuple[float, float]:
    """(RMS rate in deg/s, reversals per minute) of a plane angle (rad) sampled at `times`, as the run
    summary defines them (orchestrator/report/)."""
    span = times[-1] - times[0]
    return math.degrees(rms_rate(times, plane)), reversals(plane) / span * 60.0


def sea_cases(seeds) -> dict[str, dict]:
    """Case label -> the plant parameters that make it: calm water, then sea state 4 head sea per seed."""
    cases = {"calm": {}}
    for seed in seeds:
        cases[f"sea state {SEA_STATE}, head sea, wave seed {seed}"] = {
            "sea_state": SEA_STATE, "wave_seed": seed, "wave_direction": HEAD_SEA_DIRECTION}
    return cases


def designed_rom(out_dir: Path, sigma_a_depth_ftps2: float, sigma_a_pitch_radps2: float) -> Path:
    """A thesis-gain Kalman ROM for other design noise levels (the shipped design: kalman.DEPTH, PITCH)."""
    from controller_fmu import channels as ch
    from controller_fmu.build import roms
    from controller_fmu.design import kalman
    from fmu_common.units import FT
    # the ROM's constants come from kalman.DEPTH, PITCH (kalman.rom_constants): swapped for this assembly only
    shipped = kalman.DEPTH, kalman.PITCH
    kalman.DEPTH = dataclasses.replace(kalman.DEPTH, sigma_a=sigma_a_depth_ftps2 * FT)
    kalman.PITCH = dataclasses.replace(kalman.PITCH, sigma_a=sigma_a_pitch_radps2)
    try:
        code = roms.assemble_code(out_dir, ch.RateEstimator.KALMAN)
    finally:
        kalman.DEPTH, kalman.PITCH = shipped
    path = out_dir / "controller_thesis_kalman_designed.bin"
    path.write_bytes(roms.rom_image(code, ch.GainVariant.THESIS))
    return path


class Float64Controller:
    """The controller FMU's interface (as run_instances uses an FmuInstance) around the float64 law: the A/D
    words as the FMU quantises them, reference_law.control_law on them, the orders rounded to D/A words.
    Rates: the 5-point derivative (lsq5), the float64 Kalman filter of the "kalman" ROM (kalman), or the
    wave filter's LF value and rate (kalman-wave: design/wave_filter.py's sea-state-4 design)."""

    def __init__(self, controller_fmu: Path, estimator: str):
        from controller_fmu import channels as ch
        from controller_fmu.build import roms
        from controller_fmu.design import kalman, wave_filter
        self.path = Path(controller_fmu)
        self.description = read_fmu(self.path, f"controller FMU {self.path}")
        self.variables = {v.name: v for v in self.description.modelVariables}
        convert = {"Real": float, "Integer": int, "Boolean": lambda v: v in (True, "true", 1), "String": str}
        self.values = {v.name: convert[v.type](v.start if v.start is not None else 0)
                       for v in self.description.modelVariables}
        if estimator not in FLOAT64_ESTIMATORS:
            raise ValueError(f"estimator {estimator!r}: use one of {FLOAT64_ESTIMATORS}")
        self.estimator = estimator
        self.ch = ch
        self.kalman = kalman.rom_constants()
        self.waves = (wave_filter.WaveFilter(wave_filter.SS4_DEPTH), wave_filter.WaveFilter(wave_filter.SS4_PITCH))
        self.history: list[list[int]] | None = None
        self.states = None
        self.table = None
        self._roms = roms

    def set(self, name, value): self.values[name] = value
    def get(self, name): return self.values[name]
    def reader(self, names): return lambda: [self.values[n] for n in names]

    def writer(self, names):
        def write(values):
            self.values.update(zip(names, values))
        return write

    def transfer(self, names, direction, allocate=None):
        """The master's bulk get ("Get") or set ("Set") as orchestrator.fmu_instance.Transfer: one ctypes
        buffer per FMI 2.0 type, as an FMU's transfer makes, filled from or read into the stand-in's values by
        a Python function in place of the C call."""
        from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real
        from orchestrator.fmu_instance import Transfer
        kinds = {"Real": (fmi2Real, float), "Integer": (fmi2Integer, int), "Boolean": (fmi2Boolean, bool)}
        by_type: dict[str, list[int]] = {}
        for i, name in enumerate(names):
            by_type.setdefault(self.variables[name].type, []).append(i)
        calls, buffers, slots = [], [], [None] * len(names)
        for kind, positions in by_type.items():
            ctype, convert = kinds[kind]
            group = [names[i] for i in positions]
            buf = allocate(ctype, group) if allocate else (ctype * len(group))()

            def call(buf=buf, group=group, convert=convert):
                if direction == "Get":
                    for j, name in enumerate(group):
                        buf[j] = self.values[name]
                else:
                    for j, name in enumerate(group):
                        self.values[name] = convert(buf[j])
                return 0
            calls.append((call, (), f"{direction}{kind}", f"{direction}{kind}"))
            buffers.append(buf)
            for j, i in enumerate(positions):
                slots[i] = (buf, j)
        return Transfer(calls, slots, buffers, lambda what, exc: RuntimeError(f"{what}: {exc}"))

    def initialize(self, start_time=0.0, stop_time=None, parameters=None):
        self.values.update(parameters or {})
        self.table = self._roms.table_for(self.ch.GainVariant(self.values["gains"]))

    def do_step(self, time: float, step: float) -> None:
        from controller_fmu.controller8080_fmu import adc_words
        from controller_fmu.design import reference_law as rl
        ch, v = self.ch, self.values
        words = adc_words(v["depth"], v["pitch"], v["speed"], v["ordered_depth"], v["ordered_pitch"], v["c1"],
                          v["c2"], v["iw1"], v["iw2"])
        if self.history is None:   # reset fills the history with the first sample, as the firmware does
            self.history = [[words[0]] * ch.HISTORY, [words[1]] * ch.HISTORY]
            self.states = [rl.KalmanState(), rl.KalmanState()]
        else:
            self.history = [self.history[0][1:] + [words[0]], self.history[1][1:] + [words[1]]]
        rates = values = None
        if self.estimator == "kalman":
            for i, label in enumerate(("KGZ", "KGT")):
                self.states[i] = rl.kalman_update(self.states[i], self.history[i][-1] - self.history[i][-2],
                                                  *self.kalman[label])
            rates = tuple(s.rate(step) for s in self.states)
        elif self.estimator == "kalman-wave":
            lf = [f.update(rl.signed(self.history[i][-1])) for i, f in enumerate(self.waves)]
            values, rates = (lf[0][0], lf[1][0]), (lf[0][1], lf[1][1])
        law = rl.control_law(ch.AdcWords(*words, limiter=bool(v["error_limiter"])), self.history[0],
                             self.history[1], step, self.table, rates=rates, values=values)
        v["dac_stern"], v["dac_bow"] = law.dac_words
        v["stern_plane_order"], v["bow_plane_order"] = ch.STERN.value(v["dac_stern"]), ch.BOW.value(v["dac_bow"])


def measure(scenario, plant: Path, controller: Path, settled: float, estimator: str,
            plant_parameters: dict | None = None, firmware: Path | None = None,
            float64: bool = False) -> dict[str, float]:
    """One run with `rate_estimator` = estimator (and extra plant parameters, another ROM; or on the float64
    stand-in): the activity measures."""
    params = {**scenario.controller_parameters, "rate_estimator": estimator}
    if firmware is not None:
        params["firmware"] = str(firmware)
    plant_params = {**scenario.plant_parameters, **(plant_parameters or {})}
    held = dataclasses.replace(scenario, controller_parameters=params, plant_parameters=plant_params)
    if float64:
        with FmuInstance(plant, "plant") as plant_fmu:
            result = run_instances(held, plant_fmu, Float64Controller(controller, estimator))
    else:
        result = run(held, plant, controller)
    t = result.time
    keep = t >= settled
    cols = result.signals
    ordered = np.array([scenario.commands_at(x)["ordered_depth"] for x in t[keep]])
    out = {"depth_rms_ft": rms(cols["plant.depth"][keep] - ordered) / 0.3048,
           "pitch_rms_deg": math.degrees(rms(cols["plant.pitch"][keep]))}
    for plane in PLANES:
        out[f"{plane}_rate_rms_degps"], out[f"{plane}_reversals_per_min"] = activity(t[keep], cols[f"plant.{plane}"][keep])
    return out


def ratios(lsq: dict[str, float], kal: dict[str, float]) -> dict[str, float]:
    """lsq5 / kalman per plane activity measure (higher: calmer with the filter), and the depth error
    kalman / lsq5 (<= 1: no worse)."""
    out = {"depth_rms": kal["depth_rms_ft"] / lsq["depth_rms_ft"]}
    for plane in PLANES:
        for key in (f"{plane}_rate_rms_degps", f"{plane}_reversals_per_min"):
            out[key] = lsq[key] / kal[key] if kal[key] > 0.0 else math.inf
    return out


def goal_met(r: dict[str, float], factor: float = 3.0) -> bool:
    """The chatter goal: every activity ratio >= factor at a depth error no worse than lsq5's."""
    return r["depth_rms"] <= 1.0 and all(v >= factor for k, v in r.items() if k != "depth_rms")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="thesis-depth-60ft")
    # calm water: the depth error is a sub-LSB limit cycle whose RMS varies by about 10 % between 750 s
    # windows (docs/controller.md), so a long run; in the sea the waves make it steady sooner
    parser.add_argument("--duration", type=float, default=4000.0,
                        help="calm run length (s): the scenario held longer")
    parser.add_argument("--sea-duration", type=float, default=1000.0, help="sea-state-4 run length (s)")
    parser.add_argument("--settled", type=float, default=250.0, help="start of the measured window (s)")
    parser.add_argument("--seeds", type=int, nargs="*", default=[1, 2], help="wave seeds of the sea-state-4 runs")
    parser.add_argument("--plant", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    parser.add_argument("--sigma-a", type=float, nargs=2, metavar=("DEPTH_FTPS2", "PITCH_RADPS2"),
                        help="design noise levels of the Kalman ROM to run instead of the shipped one")
    parser.add_argument("--float64", action="store_true",
                        help="every estimator, and the wave filter kalman-wave, on a float64 stand-in controller")
    args = parser.parse_args()
    for path in (args.plant, args.controller):
        if not path.is_file():
            print(f"plane_chatter: {path} missing: run python build.py first", file=sys.stderr)
            return 2
    scenario = load_scenario(args.scenario)
    estimators = FLOAT64_ESTIMATORS if args.float64 else ESTIMATORS
    firmware = {e: None for e in estimators}
    if args.sigma_a:
        firmware["kalman"] = designed_rom(Path(tempfile.mkdtemp(prefix="plane_chatter_")), *args.sigma_a)
        print(f"kalman: a ROM designed for sigma_a = {args.sigma_a[0]:g} ft/s^2 (depth), "
              f"{args.sigma_a[1]:g} rad/s^2 (pitch)")
    print(f"{scenario.name} held to {args.duration:g} s (calm), {args.sea_duration:g} s (sea), measured over "
          f"t >= {args.settled:g} s:")
    print(f"  {'':11s} {'depth RMS':>10s} {'pitch RMS':>10s} {'stern rate RMS':>15s} {'stern rev/min':>14s} "
          f"{'bow rate RMS':>13s} {'bow rev/min':>12s}")
    for case, plant_parameters in sea_cases(args.seeds).items():
        held = dataclasses.replace(scenario, duration=args.sea_duration if plant_parameters else args.duration)
        rows = {e: measure(held, args.plant, args.controller, args.settled, e, plant_parameters, firmware[e],
                           args.float64)
                for e in estimators}
        print(f" {case}{' (float64 controller)' if args.float64 else ''}:")
        for e, r in rows.items():
            print(f"  {e:11s} {r['depth_rms_ft']:8.3f} ft {r['pitch_rms_deg']:7.3f} deg "
                  f"{r['stern_plane_rate_rms_degps']:9.3f} deg/s {r['stern_plane_reversals_per_min']:14.1f} "
                  f"{r['bow_plane_rate_rms_degps']:7.3f} deg/s {r['bow_plane_reversals_per_min']:12.1f}")
        for e in estimators[1:]:
            r = ratios(rows["lsq5"], rows[e])
            print(f"  lsq5 / {e}: stern RMS rate {r['stern_plane_rate_rms_degps']:.2f}x, reversals "
                  f"{r['stern_plane_reversals_per_min']:.2f}x; bow RMS rate {r['bow_plane_rate_rms_degps']:.2f}x, "
                  f"reversals {r['bow_plane_reversals_per_min']:.2f}x; depth RMS {e} / lsq5 {r['depth_rms']:.3f}; "
                  f"goal (3x, depth no worse) {'met' if goal_met(r) else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
