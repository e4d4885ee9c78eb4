"""Simulate the plant FMU alone through one manoeuvre with fmpy, writing a CSV and a plot.

    python -m plant_fmu.build.manoeuvre [--fmu fmus/SubmarinePlant.fmu] [--out out/plant] [--stop 300]

The manoeuvre (open loop, no controller): straight and level, trimmed (fmu_common.thesis); at 50 s the stern
planes are ordered to +5 deg (bow-down moment) and at 100 s back to 0. The CSV has a units row; the plot
shows depth (ft), pitch (deg), speed (ft/s) and the stern plane (deg) against time (s).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from fmu_common.files import atomic_write
from fmu_common.thesis import SAMPLE_PERIOD, TRIM_SPEED
from fmu_common.units import THESIS_UNITS

# plotted outputs: (name, unit, factor from SI)
COLUMNS = tuple((name, *THESIS_UNITS[si]) for name, si in (("depth", "m"), ("pitch", "rad"), ("speed", "m/s"),
                                                           ("stern_plane", "rad")))


def simulate(fmu: Path, stop: float):
    from fmpy import simulate_fmu
    # input table: every input of the plant (rad, rad, rad, m/s); a repeated time is a step
    five = math.radians(5.0)
    rows = [(0.0, 0.0), (50.0, 0.0), (50.0, five), (100.0, five), (100.0, 0.0)]
    signals = np.array([(t, ds, 0.0, 0.0, TRIM_SPEED) for t, ds in rows],
                       dtype=[("time", np.float64), ("stern_plane_order", np.float64),
                              ("bow_plane_order", np.float64), ("rudder_order", np.float64),
                              ("command_speed", np.float64)])
    return simulate_fmu(str(fmu), stop_time=stop, output_interval=SAMPLE_PERIOD, input=signals,
                        output=[name for name, _, _ in COLUMNS])


def write_outputs(result, out: Path) -> tuple[Path, Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.parent.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = out.with_suffix(".csv"), out.with_suffix(".png")

    def write_csv(tmp: Path) -> None:
        with tmp.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["time"] + [name for name, _, _ in COLUMNS])
            writer.writerow(["s"] + [unit for _, unit, _ in COLUMNS])
            for row in result:
                writer.writerow([f"{row['time']:.3f}"] + [f"{row[n] * k:.6f}" for n, _, k in COLUMNS])
    atomic_write(csv_path, write_csv)

    fig, axes = plt.subplots(len(COLUMNS), 1, sharex=True, figsize=(8, 9))
    for ax, (name, unit, k) in zip(axes, COLUMNS):
        ax.plot(result["time"], result[name] * k)
        ax.set_ylabel(f"{name.replace('_', ' ')} ({unit})")
        ax.grid(True)
    axes[0].invert_yaxis()  # depth positive down
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("SubmarinePlant alone: stern planes +5 deg from 50 s to 100 s")
    fig.tight_layout()
    try:
        atomic_write(png_path, lambda tmp: fig.savefig(tmp, dpi=100, format="png"))
    finally:
        plt.close(fig)
    return csv_path, png_path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=Path("fmus/SubmarinePlant.fmu"), help="plant FMU")
    parser.add_argument("--out", type=Path, default=Path("out/plant"), help="output path without suffix")
    parser.add_argument("--stop", type=float, default=300.0, help="stop time in s (default 300)")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"manoeuvre: error: {args.fmu} does not exist (run python build.py first)", file=sys.stderr)
        return 2
    csv_path, png_path = write_outputs(simulate(args.fmu, args.stop), args.out)
    print(f"wrote {csv_path} and {png_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
