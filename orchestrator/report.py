"""What a run leaves behind: the CSV (with a units row), the thesis's five plots, and a summary.

The CSV holds every recorded variable in SI, named 'role.variable'; with thesis units on, each Real whose
unit has a thesis unit (m -> ft, rad -> deg, m/s -> ft/s, rad/s -> deg/s) gets a second column beside it,
named 'role.variable[ft]' and so on. Files are written to a temporary name and renamed: a failed run
leaves no half-written file.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmu_common.files import atomic_write
from orchestrator.master import Result

FT = 0.3048
THESIS_UNITS = {"m": ("ft", 1 / FT), "rad": ("deg", 180 / math.pi), "m/s": ("ft/s", 1 / FT),
                "rad/s": ("deg/s", 180 / math.pi)}

# The thesis's five plots per run (Figs. 8-11 .1-.5): title, signal, unit, factor
THESIS_PLOTS = (
    ("STERN PLANE ANGLE VS TIME", "plant.stern_plane", "deg", 180 / math.pi),
    ("FAIRWATER PLANE ANGLE VS TIME", "plant.bow_plane", "deg", 180 / math.pi),
    ("DEPTH VS TIME", "plant.depth", "ft", 1 / FT),
    ("PITCH VS TIME", "plant.pitch", "deg", 180 / math.pi),
    ("SPEED UA VS TIME", "plant.speed", "ft/s", 1 / FT),
)


def _atomic_write(path: Path, write) -> None:
    atomic_write(path, write)


def write_csv(result: Result, path: Path, thesis_units: bool = True) -> Path:
    columns = [("time", "s", result.time)]
    for name, values in result.signals.items():
        unit = result.units.get(name, "")
        columns.append((name, unit, values))
        if thesis_units and unit in THESIS_UNITS:
            tu, k = THESIS_UNITS[unit]
            columns.append((f"{name}[{tu}]", tu, values * k))

    def write(tmp: Path):
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([c[0] for c in columns])
            w.writerow([c[1] for c in columns])
            data = np.column_stack([c[2] for c in columns])
            for row in data:
                w.writerow([repr(float(x)) for x in row])
    _atomic_write(path, write)
    return path


def write_plots(result: Result, out_dir: Path) -> list[Path]:
    """The thesis's five plots as PNG, one figure each, plus an overview with all five."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    title = f"{result.scenario.name}: {result.scenario.description}"
    for number, (name, signal, unit, k) in enumerate(THESIS_PLOTS, start=1):
        if signal not in result.signals:
            continue
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(result.time, result.signals[signal] * k, color="black", linewidth=1.2)
        ax.set_title(f"{name}\n{title}", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{name.split(' VS')[0].lower()} ({unit})")
        if signal == "plant.depth":
            ax.invert_yaxis()
        ax.grid(True, alpha=0.4)
        fig.tight_layout()
        path = out_dir / f"{result.scenario.name}_{number}_{signal.split('.')[1]}.png"
        _atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=90, format="png"))
        plt.close(fig)
        paths.append(path)
    paths.append(_overview([result], out_dir / f"{result.scenario.name}_overview.png", title))
    return paths


def write_comparison(results: list[Result], path: Path) -> Path:
    """The five thesis plots of several runs overlaid in one figure (e.g. thesis gains against full)."""
    title = " vs ".join(r.scenario.name for r in results)
    return _overview(results, path, title, legend=True)


def _overview(results: list[Result], path: Path, title: str, legend: bool = False) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(THESIS_PLOTS), 1, sharex=True, figsize=(8, 11))
    styles = ("-", "--", ":", "-.")
    for ax, (name, signal, unit, k) in zip(axes, THESIS_PLOTS):
        for i, r in enumerate(results):
            if signal in r.signals:
                ax.plot(r.time, r.signals[signal] * k, color="black", linewidth=1.0,
                        linestyle=styles[i % len(styles)], label=r.scenario.name)
        ax.set_ylabel(f"{name.split(' VS')[0].lower()}\n({unit})", fontsize=8)
        ax.grid(True, alpha=0.4)
    axes[2].invert_yaxis()
    axes[-1].set_xlabel("time (s)")
    if legend:
        axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    _atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=80, format="png"))
    plt.close(fig)
    return path


@dataclass(frozen=True)
class Summary:
    """Figures of merit of a run, thesis units."""

    depth_step_ft: float
    overshoot_ft: float
    settling_time_s: float      # after the last depth order change, into +-2 % of the step (or 1 ft)
    max_abs_pitch_deg: float
    max_abs_stern_deg: float
    max_abs_bow_deg: float
    speed_min_ftps: float
    speed_final_ftps: float
    busy_fraction: float        # mean controller compute time / sample period (nan without diagnostics)
    max_busy_fraction: float
    overruns: int

    def lines(self) -> list[str]:
        return [
            f"depth step              {self.depth_step_ft:9.2f} ft",
            f"overshoot               {self.overshoot_ft:9.2f} ft",
            f"settling time           {self.settling_time_s:9.1f} s (after the last depth order, band "
            f"+-{max(1.0, 0.02 * abs(self.depth_step_ft)):.1f} ft)",
            f"largest |pitch|         {self.max_abs_pitch_deg:9.2f} deg",
            f"largest |stern plane|   {self.max_abs_stern_deg:9.2f} deg",
            f"largest |bow plane|     {self.max_abs_bow_deg:9.2f} deg",
            f"speed min / final       {self.speed_min_ftps:9.2f} / {self.speed_final_ftps:.2f} ft/s",
            f"controller busy         {100 * self.busy_fraction:9.2f} % of the sample period on average, "
            f"{100 * self.max_busy_fraction:.2f} % at most",
            f"overruns                {self.overruns:9d}",
        ]


def summarize(result: Result) -> Summary:
    sc = result.scenario
    t = result.time
    depth = result.signals["plant.depth"] / FT
    z0 = sc.initial["ordered_depth"] / FT
    depth_changes = [c for c in sc.changes if "ordered_depth" in c.values]
    z_final = sc.commands_at(sc.duration)["ordered_depth"] / FT
    step = z_final - z0
    t_last = depth_changes[-1].time if depth_changes else 0.0
    after = t >= t_last
    if step > 0:
        overshoot = max(0.0, float(np.max(depth[after]) - z_final))
    elif step < 0:
        overshoot = max(0.0, float(z_final - np.min(depth[after])))
    else:
        overshoot = float(np.max(np.abs(depth - z_final)))
    band = max(1.0, 0.02 * abs(step))
    outside = np.nonzero(after & (np.abs(depth - z_final) > band))[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(t) - 1:
        settling = math.nan  # never settles within the run
    else:
        settling = float(t[outside[-1] + 1] - t_last)
    sig = result.signals
    ct = sig.get("controller.compute_time")
    busy = float(np.mean(ct[1:]) / sc.sample_period) if ct is not None else math.nan
    busy_max = float(np.max(ct[1:]) / sc.sample_period) if ct is not None else math.nan
    over = sig.get("controller.overrun")
    return Summary(
        depth_step_ft=step, overshoot_ft=overshoot, settling_time_s=settling,
        max_abs_pitch_deg=float(np.max(np.abs(sig["plant.pitch"]))) * 180 / math.pi,
        max_abs_stern_deg=float(np.max(np.abs(sig["plant.stern_plane"]))) * 180 / math.pi,
        max_abs_bow_deg=float(np.max(np.abs(sig["plant.bow_plane"]))) * 180 / math.pi,
        speed_min_ftps=float(np.min(sig["plant.speed"])) / FT,
        speed_final_ftps=float(sig["plant.speed"][-1]) / FT,
        busy_fraction=busy, max_busy_fraction=busy_max,
        overruns=int(np.sum(over[1:] > 0.5)) if over is not None else 0)
