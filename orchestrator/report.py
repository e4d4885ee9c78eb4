"""What a run leaves behind: the CSV (with a units row), the thesis's five plots, and a summary.

Everything here finds its signals through the run's signal roles (orchestrator.connections.SIGNAL_ROLES:
which output is the depth, the pitch, the speed, each plane angle and order, the controller's pass
duration, overrun flag and T-states), so it works the same for FMUs with other names. What the FMUs do
not provide is reported as "n/a"; a run that never settles says so.

The CSV holds every recorded variable in SI, named 'role.variable'; with thesis units on, each Real whose
unit has a thesis unit (m -> ft, rad -> deg, m/s -> ft/s, rad/s -> deg/s) gets a second column beside it,
named 'role.variable[ft]' and so on, and at the end one column per signal role in thesis units, named by
the role ('depth[ft]', 'bow_plane[deg]', 'cycles[T-states]'): the same columns whatever the FMUs, "n/a"
where they provide no such signal. Files are written to a temporary name and renamed: a failed run leaves
no half-written file.

We say "bow plane" throughout (CONVENTIONS: δb, bow / fairwater planes): the thesis's "fairwater plane".
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmu_common.files import atomic_write
from fmu_common.units import DEG, FT, THESIS_UNITS
from orchestrator.connections import SIGNAL_ROLES, Endpoint
from orchestrator.master import Result

# display factors (SI -> thesis unit) of the plots and role columns
_TO_FT, _TO_FTPS, _TO_DEG = THESIS_UNITS["m"][1], THESIS_UNITS["m/s"][1], THESIS_UNITS["rad"][1]
NA = "n/a"
_VEHICLE_DIR = Path(__file__).resolve().parent.parent / "plant_fmu" / "vehicles"
NOT_SETTLED = "not settled within the run"


@dataclass(frozen=True)
class PlotSpec:
    """One of the thesis's five plots per run (its Figs. k.1-k.5, in this order)."""

    number: int             # n of Fig. k.n
    title: str              # the thesis's caption style
    role: str               # signal role plotted
    order_role: str | None  # plotted instead when the plant gives no actual angle
    label: str              # y axis
    unit: str
    factor: float           # SI -> unit


THESIS_PLOTS = (
    PlotSpec(1, "STERN PLANE ANGLE VS TIME", "stern_plane", "stern_plane_order", "stern plane angle", "deg",
             _TO_DEG),
    PlotSpec(2, "BOW PLANE ANGLE VS TIME", "bow_plane", "bow_plane_order", "bow plane angle", "deg", _TO_DEG),
    PlotSpec(3, "DEPTH VS TIME", "depth", None, "depth", "ft", _TO_FT),
    PlotSpec(4, "PITCH VS TIME", "pitch", None, "pitch angle", "deg", _TO_DEG),
    PlotSpec(5, "SURGE SPEED u_a VS TIME", "speed", None, "actual surge speed u_a", "ft/s", _TO_FTPS),
)

# CSV role columns: role, column unit, factor from SI
ROLE_COLUMNS = (
    ("ordered_depth", "ft", _TO_FT), ("depth", "ft", _TO_FT), ("pitch", "deg", _TO_DEG),
    ("speed", "ft/s", _TO_FTPS),
    ("stern_plane", "deg", _TO_DEG), ("bow_plane", "deg", _TO_DEG), ("stern_plane_order", "deg", _TO_DEG),
    ("bow_plane_order", "deg", _TO_DEG), ("compute_time", "ms", 1000.0), ("overrun", "1", 1),
    ("cycles", "T-states", 1),
)


# ---------------------------------------------------------------- signals through the roles
def signal(result: Result, role: str) -> np.ndarray | None:
    """The SI values of a signal role, or None when the FMUs do not provide it."""
    if role == "ordered_depth":
        return ordered_depth(result)
    column = result.roles.get(role)
    return None if column is None else result.signals[column]


def ordered_depth(result: Result) -> np.ndarray | None:
    """The ordered depth (m) at each communication point, as delivered; None if the map delivers none."""
    if result.cmap.commands.get("ordered_depth") is None:
        return None
    sc = result.scenario
    return np.array([sc.commands_at(t)["ordered_depth"] for t in result.time])


def plane_limit(result: Result) -> float | None:
    """The plane deflection limit (rad) the plant applied, or None: limits off, the plant not told to
    apply them, or the limit unknown (a partner plant whose map gives no [limits] plane)."""
    sc, cmap = result.scenario, result.cmap
    target = cmap.options.get("plane_limits")
    if not sc.plane_limits or target is None:
        return None
    if cmap.plane_limit is not None:
        return cmap.plane_limit
    if target == Endpoint("plant", "plane_limits"):  # our plant: its parameter, else its vehicle file's
        from plant_fmu.vehicle import DEFAULT_VEHICLE, load_vehicle
        chosen = float(sc.plant_parameters.get("plane_limit", -1.0))
        if chosen >= 0:
            return chosen
        # the bundled vehicles from this source tree: plant_fmu may have been imported from an FMU's
        # unpacked copy, deleted since (docs/orchestrator.md, "Python FMUs in one process")
        vehicle = load_vehicle(sc.plant_parameters.get("vehicle", DEFAULT_VEHICLE), _VEHICLE_DIR)
        return vehicle.plane_limit
    return None


def sail_height(result: Result) -> float | None:
    """m: the top of the sail (or hull) above the point whose depth the plant reports: the map's [limits]
    sail_height, else our plant's vehicle file's (the scenario's [plant] vehicle), else None."""
    cmap, sc = result.cmap, result.scenario
    if cmap.sail_height is not None:
        return cmap.sail_height
    if result.roles.get("depth") == "plant.depth" and cmap.options.get("initial_depth") == \
            Endpoint("plant", "initial_depth"):   # our plant (a partner states it in the map)
        from plant_fmu.vehicle import DEFAULT_VEHICLE, load_vehicle
        return load_vehicle(sc.plant_parameters.get("vehicle", DEFAULT_VEHICLE), _VEHICLE_DIR).sail_height
    return None


def _plane(result: Result, spec: PlotSpec) -> tuple[np.ndarray | None, bool]:
    """(values, is_order): the actual angle, or the controller's order when the plant gives none."""
    values = signal(result, spec.role)
    if values is None and spec.order_role is not None:
        return signal(result, spec.order_role), True
    return values, False


# ---------------------------------------------------------------- files
def _atomic_write(path: Path, write) -> None:
    atomic_write(path, write)


def csv_cell(value) -> str:
    """The one cell formatter of every CSV the project writes (run CSVs, the trainer's download, a sweep's
    results.csv and best.csv): a number as Python writes it (repr of a float, so it reads back bit for
    bit; nan and inf as Python reads them back), a bool as 1 / 0, text as is, an empty cell for None (no
    value: a CSV reader sees a missing number, not a string). Anything else is
    a TypeError: numpy 2's repr would write `np.float64(56.4)`, and a type that arrives in some process and
    not in another would make the same file differ between local workers, Dask workers and a resume."""
    if value is None:
        return ""
    if isinstance(value, bool):   # before int: a bool is an int
        return "1" if value else "0"
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):   # np.float64 is a float: written as the plain number
        return repr(float(value))
    if isinstance(value, str):
        return value
    raise TypeError(f"a CSV cell takes a number, a string or None, not {type(value).__name__} ({value!r})")


def write_csv(result: Result, path: Path, thesis_units: bool = True) -> Path:
    def write(tmp: Path):
        with tmp.open("w", newline="") as fh:
            write_csv_to(result, fh, thesis_units)
    _atomic_write(path, write)
    return path


def csv_text(result: Result, thesis_units: bool = True) -> str:
    """The CSV of write_csv as a string (the trainer's download)."""
    buffer = io.StringIO(newline="")
    write_csv_to(result, buffer, thesis_units)
    return buffer.getvalue()


def write_csv_to(result: Result, fh, thesis_units: bool = True) -> None:
    """The run's CSV (module docstring) to an open text file."""
    columns = [("time", "s", result.time)]
    for name, values in result.signals.items():
        unit = result.units.get(name, "")
        columns.append((name, unit, values))
        if thesis_units and unit in THESIS_UNITS:
            tu, k = THESIS_UNITS[unit]
            columns.append((f"{name}[{tu}]", tu, values * k))
    if thesis_units:
        for role, unit, k in ROLE_COLUMNS:
            values = signal(result, role)
            columns.append((f"{role}[{unit}]", unit, None if values is None else values * k))

    def cell(values, i) -> str:
        return csv_cell(None if values is None else float(values[i]))   # float(): a numpy scalar

    w = csv.writer(fh)
    w.writerow([c[0] for c in columns])
    w.writerow([c[1] for c in columns])
    for i in range(len(result.time)):
        w.writerow([cell(c[2], i) for c in columns])


# ---------------------------------------------------------------- plots
_STYLES = ("-", "--", ":", "-.")


def _caption(spec: PlotSpec, figure: int | None) -> str:
    return f"Fig. {figure}.{spec.number}  {spec.title}" if figure else spec.title


def _draw(ax, results: list[Result], spec: PlotSpec, several: bool) -> None:
    """One plot's lines: each run's signal; the ordered depth on the depth plot; the plane limits on the
    plane plots when they are on."""
    drawn, kinds, limits = False, set(), set()
    for i, r in enumerate(results):
        values, is_order = _plane(r, spec)
        if values is None:
            continue
        what = (spec.label.replace("angle", "order") + " (no actual angle from the plant)") if is_order \
            else spec.label
        kinds.add("order" if is_order else "angle")
        label = f"{r.scenario.name}: {what}" if several else what
        ax.plot(r.time, values * spec.factor, color="black", linewidth=1.1,
                linestyle=_STYLES[i % len(_STYLES)], label=label)
        drawn = True
        if spec.role == "depth":
            ordered = ordered_depth(r)
            if ordered is not None:
                ax.plot(r.time, ordered * spec.factor, color="tab:blue", linewidth=0.9, drawstyle="steps-post",
                        linestyle=_STYLES[i % len(_STYLES)],
                        label=f"{r.scenario.name}: ordered depth" if several else "ordered depth")
        if spec.order_role is not None:
            limit = plane_limit(r)
            if limit is not None and round(limit, 12) not in limits:
                limits.add(round(limit, 12))
                for sign in (1, -1):
                    ax.axhline(sign * limit * spec.factor, color="tab:red", linewidth=0.8, linestyle="--",
                               gid="plane limit", label=None if sign < 0 else
                               (f"{r.scenario.name}: " if several else "") + f"plane limit ±{limit * _TO_DEG:.1f} deg")
    if not drawn:
        ax.text(0.5, 0.5, f"{NA}: the FMUs provide no {SIGNAL_ROLES[spec.role].what}", ha="center",
                va="center", transform=ax.transAxes)
    ylabel = spec.label.replace("angle", " or ".join(sorted(kinds))) if kinds else spec.label
    ax.set_ylabel(f"{ylabel} ({spec.unit})", fontsize=8)
    if spec.role == "depth":
        ax.invert_yaxis()   # depth positive down, as the thesis draws it
    ax.grid(True, alpha=0.4)
    if drawn:
        ax.legend(fontsize=7)


def thesis_figures(result: Result) -> list[tuple[str, object]]:
    """The thesis's five plots of a run as matplotlib figures, with their file stems."""
    from matplotlib.figure import Figure

    out = []
    sc = result.scenario
    for spec in THESIS_PLOTS:
        fig = Figure(figsize=(7, 4))
        ax = fig.subplots()
        _draw(ax, [result], spec, several=False)
        ax.set_title(f"{_caption(spec, sc.thesis_figure)}\n{sc.name}", fontsize=9)
        ax.set_xlabel("time (s)")
        fig.tight_layout()
        out.append((f"{sc.name}_{spec.number}_{spec.role}", fig))
    return out


def overview_figure(results: list[Result], title: str):
    """The five plots of one or several runs (overlaid), one above the other."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 11))
    axes = fig.subplots(len(THESIS_PLOTS), 1, sharex=True)
    figures = {r.scenario.thesis_figure for r in results}
    figure = figures.pop() if len(figures) == 1 else None   # one thesis figure group, or none
    for ax, spec in zip(axes, THESIS_PLOTS):
        _draw(ax, results, spec, several=len(results) > 1)
        ax.set_title(_caption(spec, figure), fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def write_plots(result: Result, out_dir: Path) -> list[Path]:
    """The thesis's five plots as PNG, one figure each, plus an overview with all five."""
    paths = []
    for stem, fig in thesis_figures(result):
        path = out_dir / f"{stem}.png"
        _atomic_write(path, lambda tmp, fig=fig: fig.savefig(tmp, dpi=90, format="png"))
        paths.append(path)
    sc = result.scenario
    fig = overview_figure([result], f"{sc.name}: {sc.description}")
    path = out_dir / f"{sc.name}_overview.png"
    _atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=80, format="png"))
    return paths + [path]


def write_comparison(results: list[Result], path: Path) -> Path:
    """The five thesis plots of several runs overlaid in one figure (e.g. thesis gains against full)."""
    fig = overview_figure(results, " vs ".join(r.scenario.name for r in results))
    _atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=80, format="png"))
    return path


# ---------------------------------------------------------------- measures (hand-checkable, tests/test_measures.py)
REVERSAL_HYSTERESIS = 0.1 * DEG   # rad: a plane must move back this far to count as a reversal
LIMIT_MARGIN = 1.0 * DEG          # rad: "at the limit" = within this of the stop (the dead zone is 0.5 deg)


def rms(values: np.ndarray) -> float | None:
    """Root mean square, None for no values."""
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else None


def rms_rate(times: np.ndarray, angle: np.ndarray) -> float | None:
    """RMS of the sample-to-sample rate (unit of `angle` per s); None with fewer than two samples."""
    return rms(np.diff(angle) / np.diff(times)) if len(times) > 1 else None


def reversals(angle: np.ndarray, hysteresis: float = REVERSAL_HYSTERESIS) -> int:
    """How often the motion reverses: after moving one way, the angle comes back more than `hysteresis`
    from its extreme (so moves smaller than the hysteresis never count, and a sine of amplitude above
    hysteresis / 2 reverses twice per period)."""
    count, direction = 0, 0
    extreme = start = float(angle[0]) if len(angle) else 0.0
    for x in angle[1:]:
        x = float(x)
        if direction == 0:                      # not yet moved beyond the hysteresis from the start
            if abs(x - start) > hysteresis:
                direction, extreme = (1 if x > start else -1), x
        elif (x - extreme) * direction > 0:     # further the same way
            extreme = x
        elif (extreme - x) * direction > hysteresis:
            count, direction, extreme = count + 1, -direction, x
    return count


def time_above(times: np.ndarray, values: np.ndarray, level: float) -> float:
    """s the piecewise-linear signal through the samples spends above `level`."""
    t0, t1, a, b = times[:-1], times[1:], values[:-1] - level, values[1:] - level
    both = (a > 0) & (b > 0)
    cross = (a > 0) != (b > 0)
    share = np.where(cross, np.maximum(a, b) / np.where(cross, np.abs(b - a), 1.0), 0.0)
    return float(np.sum((t1 - t0) * np.where(both, 1.0, share)))


def _fmt(value, spec: str, unit: str = "") -> str:
    """A number with its unit, or "n/a" for what is not there (None, or not finite)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return NA
    text = format(value, spec)
    return f"{text} {unit}" if unit else text


@dataclass(frozen=True)
class Summary:
    """Figures of merit of a run, thesis units; None = the FMUs do not provide it (printed "n/a")."""

    depth_step_ft: float
    overshoot_ft: float
    settling_time_s: float | None   # after the last depth order change, into the band; None: not settled
    band_ft: float                  # +-max(1 ft, 2 % of the step)
    max_abs_pitch_deg: float | None
    max_abs_stern_deg: float | None
    max_abs_bow_deg: float | None
    stern_is_order: bool            # the plant gives no actual angle: the controller's order instead
    bow_is_order: bool
    speed_min_ftps: float | None
    speed_final_ftps: float | None
    busy_fraction: float | None     # mean controller compute time / sample period
    max_busy_fraction: float | None
    overruns: int | None
    max_cycles: int | None          # T-states of the longest control pass
    # over the measuring window, t >= window_start_s (Scenario.measuring_window_start); None: no samples
    window_start_s: float = 0.0
    depth_rms_error_ft: float | None = None    # depth - ordered depth
    pitch_rms_error_deg: float | None = None   # pitch - ordered pitch
    stern_rate_rms_degps: float | None = None  # the actual plane's sample-to-sample rate
    bow_rate_rms_degps: float | None = None
    stern_reversals_per_min: float | None = None   # report.reversals, hysteresis REVERSAL_HYSTERESIS
    bow_reversals_per_min: float | None = None
    # over the whole run
    stern_at_limit_s: float | None = None      # within LIMIT_MARGIN of the stop; None: no limit known
    bow_at_limit_s: float | None = None
    broach_s: float | None = None              # sail top above the surface; None: no sail height known
    least_submergence_ft: float | None = None  # least depth of the sail top below the surface
    first_broach_s: float | None = None        # first sample with the sail top above it; None: none

    def settling_text(self) -> str:
        return NOT_SETTLED if self.settling_time_s is None else f"{self.settling_time_s:.1f} s"

    def plane_text(self, which: str) -> str:
        value = getattr(self, f"max_abs_{which}_deg")
        return _fmt(value, ".2f", "deg") + (" (order)" if getattr(self, f"{which}_is_order") else "")

    def _window_empty(self) -> bool:
        return self.depth_rms_error_ft is None and self.pitch_rms_error_deg is None

    def activity_text(self, which: str) -> str:
        rate, rev = getattr(self, f"{which}_rate_rms_degps"), getattr(self, f"{which}_reversals_per_min")
        limit = getattr(self, f"{which}_at_limit_s")
        order = " (order)" if getattr(self, f"{which}_is_order") else ""
        return (f"RMS rate {_fmt(rate, '.2f', 'deg/s')}, {_fmt(rev, '.1f')} reversals/min{order}; "
                f"at the limit {_fmt(limit, '.1f', 's')}")

    def lines(self) -> list[str]:
        why = "" if self.busy_fraction is not None else " (the controller reports no compute time)"
        busy = NA + why if self.busy_fraction is None else (
            f"{100 * self.busy_fraction:.2f} % of the sample period on average, "
            f"{100 * self.max_busy_fraction:.2f} % at most")
        return [
            f"depth step              {_fmt(self.depth_step_ft, '.2f', 'ft')}",
            f"overshoot               {_fmt(self.overshoot_ft, '.2f', 'ft')}",
            f"settling time           {self.settling_text()} (after the last depth order, band "
            f"+-{self.band_ft:.1f} ft)",
            f"largest |pitch|         {_fmt(self.max_abs_pitch_deg, '.2f', 'deg')}",
            f"largest |stern plane|   {self.plane_text('stern')}",
            f"largest |bow plane|     {self.plane_text('bow')}",
            f"speed min / final       {_fmt(self.speed_min_ftps, '.2f')} / {_fmt(self.speed_final_ftps, '.2f')} ft/s",
            f"controller busy         {busy}",
            f"overruns                {_fmt(self.overruns, 'd')}",
            f"longest control pass    {_fmt(self.max_cycles, ',d', 'T-states')}",
            f"measuring window        t >= {self.window_start_s:.1f} s (last order change + settling "
            f"allowance){': after the end of the run' if self._window_empty() else ''}",
            f"RMS depth / pitch error {_fmt(self.depth_rms_error_ft, '.3f', 'ft')} / "
            f"{_fmt(self.pitch_rms_error_deg, '.3f', 'deg')}",
            f"stern plane activity    {self.activity_text('stern')}",
            f"bow plane activity      {self.activity_text('bow')}",
            f"broaching               {_fmt(self.broach_s, '.1f', 's')} with the sail top above the surface"
            f"{'' if self.first_broach_s is None else f' (first at {self.first_broach_s:.1f} s)'}, "
            f"least submergence {_fmt(self.least_submergence_ft, '.2f', 'ft')}",
        ]


# compare table rows: label, Summary -> cell text
COMPARE_ROWS = (
    ("depth step (ft)", lambda s: _fmt(s.depth_step_ft, ".2f")),
    ("overshoot (ft)", lambda s: _fmt(s.overshoot_ft, ".2f")),
    ("settling time (s)", lambda s: "not settled" if s.settling_time_s is None else f"{s.settling_time_s:.1f}"),
    ("largest |pitch| (deg)", lambda s: _fmt(s.max_abs_pitch_deg, ".2f")),
    ("largest |stern plane| (deg)", lambda s: _fmt(s.max_abs_stern_deg, ".2f") + " order" * s.stern_is_order),
    ("largest |bow plane| (deg)", lambda s: _fmt(s.max_abs_bow_deg, ".2f") + " order" * s.bow_is_order),
    ("speed min (ft/s)", lambda s: _fmt(s.speed_min_ftps, ".2f")),
    ("speed final (ft/s)", lambda s: _fmt(s.speed_final_ftps, ".2f")),
    ("controller busy, mean", lambda s: NA if s.busy_fraction is None else f"{s.busy_fraction:.2%}"),
    ("overruns", lambda s: _fmt(s.overruns, "d")),
    ("longest pass (T-states)", lambda s: _fmt(s.max_cycles, ",d")),
    ("window from (s)", lambda s: f"{s.window_start_s:.1f}"),
    ("RMS depth error (ft)", lambda s: _fmt(s.depth_rms_error_ft, ".3f")),
    ("RMS pitch error (deg)", lambda s: _fmt(s.pitch_rms_error_deg, ".3f")),
    ("stern RMS rate (deg/s)", lambda s: _fmt(s.stern_rate_rms_degps, ".2f")),
    ("stern reversals/min", lambda s: _fmt(s.stern_reversals_per_min, ".1f")),
    ("bow RMS rate (deg/s)", lambda s: _fmt(s.bow_rate_rms_degps, ".2f")),
    ("bow reversals/min", lambda s: _fmt(s.bow_reversals_per_min, ".1f")),
    ("stern at limit (s)", lambda s: _fmt(s.stern_at_limit_s, ".1f")),
    ("bow at limit (s)", lambda s: _fmt(s.bow_at_limit_s, ".1f")),
    ("broaching (s)", lambda s: _fmt(s.broach_s, ".1f")),
    ("least submergence (ft)", lambda s: _fmt(s.least_submergence_ft, ".2f")),
    ("first broach (s)", lambda s: _fmt(s.first_broach_s, ".1f")),
)


def compare_lines(names: list[str], summaries: list[Summary]) -> list[str]:
    """The summaries of several runs side by side, one row per figure of merit."""
    rows = [(label, [cell(s) for s in summaries]) for label, cell in COMPARE_ROWS]
    width = max(12, *(len(n) for n in names), *(len(c) for _, cells in rows for c in cells))
    head = f"{'':28s}" + "".join(f"{n:>{width + 2}s}" for n in names)
    return [head] + [f"{label:28s}" + "".join(f"{c:>{width + 2}s}" for c in cells) for label, cells in rows]


def summarize(result: Result) -> Summary:
    sc = result.scenario
    t = result.time
    depth = signal(result, "depth") / FT   # a required role: the master refuses a map without it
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
    outside = np.nonzero(after & ~(np.abs(depth - z_final) <= band))[0]   # a NaN depth counts as outside
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(t) - 1:
        settling = None  # still outside the band at the end
    else:
        settling = float(t[outside[-1] + 1] - t_last)

    def largest(role: str, k: float) -> float | None:
        values = signal(result, role)
        return None if values is None else float(np.max(np.abs(values))) * k

    stern, stern_is_order = _plane(result, THESIS_PLOTS[0])
    bow, bow_is_order = _plane(result, THESIS_PLOTS[1])
    speed = signal(result, "speed")
    ct = signal(result, "compute_time")
    over = signal(result, "overrun")
    cycles = signal(result, "cycles")
    h = sc.sample_period
    return Summary(**_steady_measures(result, stern, bow), **_event_measures(result, stern, bow),
        depth_step_ft=step, overshoot_ft=overshoot, settling_time_s=settling, band_ft=band,
        max_abs_pitch_deg=largest("pitch", _TO_DEG),
        max_abs_stern_deg=None if stern is None else float(np.max(np.abs(stern))) * _TO_DEG,
        max_abs_bow_deg=None if bow is None else float(np.max(np.abs(bow))) * _TO_DEG,
        stern_is_order=stern_is_order, bow_is_order=bow_is_order,
        speed_min_ftps=None if speed is None else float(np.min(speed)) / FT,
        speed_final_ftps=None if speed is None else float(speed[-1]) / FT,
        # [1:]: the value at t = 0 is from before the first control pass
        busy_fraction=None if ct is None else float(np.mean(ct[1:])) / h,
        max_busy_fraction=None if ct is None else float(np.max(ct[1:])) / h,
        overruns=None if over is None else int(np.sum(over[1:] > 0.5)),
        max_cycles=None if cycles is None else int(np.max(cycles[1:])))


def _steady_measures(result: Result, stern, bow) -> dict:
    """RMS errors and plane activity over the measuring window (the Summary's fields of that name)."""
    sc, t = result.scenario, result.time
    start = sc.measuring_window_start()
    keep = t >= start - 1e-9
    tw = t[keep]
    out = {"window_start_s": start}
    if not len(tw):
        return out
    ordered = ordered_depth(result)   # None: the map delivers no depth order, so there is no error
    if ordered is not None:
        out["depth_rms_error_ft"] = rms(signal(result, "depth")[keep] - ordered[keep]) / FT
    pitch = signal(result, "pitch")
    if pitch is not None:
        delivered = result.cmap.commands.get("ordered_pitch") is not None
        ordered_pitch = np.array([sc.commands_at(x)["ordered_pitch"] if delivered else 0.0 for x in tw])
        out["pitch_rms_error_deg"] = rms(pitch[keep] - ordered_pitch) * _TO_DEG
    span = tw[-1] - tw[0]
    for which, plane in (("stern", stern), ("bow", bow)):
        if plane is None or len(tw) < 2:
            continue
        out[f"{which}_rate_rms_degps"] = rms_rate(tw, plane[keep]) * _TO_DEG
        # float(): a numpy span would make the measure np.float64 (written np.float64(..) by repr)
        out[f"{which}_reversals_per_min"] = reversals(plane[keep]) / float(span) * 60.0
    return out


def _event_measures(result: Result, stern, bow) -> dict:
    """Time at a plane limit and broaching over the whole run (the Summary's fields of that name)."""
    t, out = result.time, {}
    limit = plane_limit(result)
    for which, plane in (("stern", stern), ("bow", bow)):
        if plane is not None and limit is not None:
            out[f"{which}_at_limit_s"] = time_above(t, np.abs(plane), limit - LIMIT_MARGIN)
    height = sail_height(result)
    if height is not None:
        pitch = signal(result, "pitch")
        wave = signal(result, "wave_elevation")   # absent: the mean surface
        top = signal(result, "depth") - height * (np.cos(pitch) if pitch is not None else 1.0)
        submergence = top + (wave if wave is not None else 0.0)   # surface at earth z = -wave elevation
        out["broach_s"] = time_above(t, -submergence, 0.0)
        out["least_submergence_ft"] = float(np.min(submergence)) / FT
        broached = np.nonzero(submergence < 0)[0]
        out["first_broach_s"] = float(t[broached[0]]) if broached.size else None
    return out
