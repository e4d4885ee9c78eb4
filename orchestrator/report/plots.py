"""The thesis's five plots of a run, an overview of one or several runs, as PNG."""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmu_common.files import atomic_write
from orchestrator.connections import SIGNAL_ROLES
from orchestrator.master import Result
from orchestrator.report.signals import (_TO_DEG, _TO_FT, _TO_FTPS, NA, command_series, ordered_depth, plane_limit,
                                         plane_or_order, signal)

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


def _plane(result: Result, spec: PlotSpec) -> tuple[np.ndarray | None, bool]:
    return plane_or_order(result, spec.role, spec.order_role)


_STYLES = ("-", "--", ":", "-.")
_THESIS_SIZE, _THESIS_DPI = (7, 4), 90   # in, dots per inch: a thesis plot's PNG is 630 x 360 pixels
# zlib level of every PNG: 3 wrote a run's PNGs in 40 % less time than the default 6, 0.4-3 % larger (the pixels
# are the same at any level)
_PNG = {"compress_level": 3}
# Fixed margins (figure fractions) that fit the titles and labels: tight_layout measured every text and
# took a third of the plotting time.
_MARGINS = dict(left=0.11, right=0.97, bottom=0.12, top=0.86)
_OVERVIEW_MARGINS = dict(left=0.1, right=0.97, bottom=0.045, top=0.94, hspace=0.32)
_HEADING_MARGINS = dict(left=0.1, right=0.97, bottom=0.09, top=0.9, hspace=0.12)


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
    return [(_thesis_stem(result, spec), thesis_figure(result, spec)) for spec in THESIS_PLOTS]


def _thesis_stem(result: Result, spec: PlotSpec) -> str:
    return f"{result.scenario.name}_{spec.number}_{spec.role}"


def thesis_figure(result: Result, spec: PlotSpec):
    """One of the thesis's five plots of a run."""
    from matplotlib.figure import Figure

    sc = result.scenario
    fig = Figure(figsize=_THESIS_SIZE)
    ax = fig.subplots()
    _draw(ax, [result], spec, several=False)
    ax.set_title(f"{_caption(spec, sc.thesis_figure)}\n{sc.name}", fontsize=9)
    ax.set_xlabel("time (s)")
    fig.subplots_adjust(**_MARGINS)
    return fig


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
    fig.subplots_adjust(**_OVERVIEW_MARGINS)
    return fig


def write_plots(result: Result, out_dir: Path, share: tuple[int, int] = (0, 1)) -> list[Path]:
    """The thesis's five plots as PNG, one figure each, and the overview with all five (write_overview); the
    heading figure of a steered run, the tank figure of a run out of trim or trimming; their paths.

    share = (k, n): draw only the k-th of n shares of the figures, split by their number of axes (the cost is
    about the same per axes), for n processes drawing at once (report.PlotProcess); the overview is then the
    caller's to write, with write_overview once every share is written (share 0's load counts it). The paths
    returned are all of them."""
    sc = result.scenario
    # each figure: path, number of axes, the function that makes it, dpi
    drawn = [(out_dir / f"{_thesis_stem(result, spec)}.png", 1, lambda spec=spec: thesis_figure(result, spec),
              _THESIS_DPI) for spec in THESIS_PLOTS]
    if _steered(result):
        drawn.append((out_dir / f"{sc.name}_heading.png", 2, lambda: heading_figure(result), 90))
    if _trimming(result):
        drawn.append((out_dir / f"{sc.name}_tanks.png", 2, lambda: tank_figure(result), 90))
    for path, _, figure, dpi in _share(drawn, *share):
        _save_png(figure(), path, dpi)
    overview = overview_path(result, out_dir)
    if share[1] == 1:
        write_overview(result, out_dir)
    paths = [path for path, *_ in drawn]
    return paths[:len(THESIS_PLOTS)] + [overview] + paths[len(THESIS_PLOTS):]


def overview_path(result: Result, out_dir: Path) -> Path:
    return out_dir / f"{result.scenario.name}_overview.png"


def write_overview(result: Result, out_dir: Path, title: np.ndarray | None = None) -> Path:
    """The run's overview PNG: its five thesis plots' PNGs, as write_plots wrote them into out_dir, one above the
    other under overview_title (made now if not given). Their pixels as drawn: drawing the five again as axes
    of one figure had cost 0.42 s of CPU, as much as three and a half of the plots (docs/orchestrator.md,
    "What a user waits for")."""
    from PIL import Image

    panels = []
    for spec in THESIS_PLOTS:
        with Image.open(out_dir / f"{_thesis_stem(result, spec)}.png") as png:
            panels.append(np.asarray(png.convert("RGB")))   # opaque: the alpha channel is 255 throughout
    title = overview_title(result) if title is None else title
    image = Image.fromarray(np.vstack([title, *panels]))
    return atomic_write(overview_path(result, out_dir), lambda tmp: image.save(tmp, format="png", **_PNG))


def overview_title(result: Result) -> np.ndarray:
    """The overview's title, the run's name and description, as RGB pixels as wide as a thesis plot, in its
    font and resolution."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    sc = result.scenario
    width = _THESIS_SIZE[0] * _THESIS_DPI
    lines = textwrap.wrap(f"{sc.name}: {sc.description}", 105) or [""]   # a thesis plot's width at 9 points
    fig = Figure(figsize=(_THESIS_SIZE[0], 0.16 + 0.17 * len(lines)), dpi=_THESIS_DPI)
    fig.text(0.5, 0.5, "\n".join(lines), ha="center", va="center", fontsize=9)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    strip = np.asarray(canvas.buffer_rgba())[:, :width, :3]
    return np.pad(strip, ((0, 0), (0, width - strip.shape[1]), (0, 0)), constant_values=255)


def _save_png(fig, path: Path, dpi: int) -> Path:
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png", pil_kwargs=_PNG))
    return path


def _share(pngs: list, k: int, n: int) -> list:
    """The PNGs of share k of n: the ones with the most axes first, each to the share with the fewest axes so
    far (the same split in every process); share 0 starts with the overview's load when n > 1."""
    load = [OVERVIEW_LOAD if j == 0 and n > 1 else 0.0 for j in range(n)]
    mine = set()
    for i in sorted(range(len(pngs)), key=lambda i: -pngs[i][1]):
        j = load.index(min(load))
        load[j] += pngs[i][1]
        if j == k:
            mine.add(i)
    return [png for i, png in enumerate(pngs) if i in mine]


# the overview's cost (write_overview: read five PNGs, write one five times their size) in axes drawn: 0.066 s
# against 0.11 s a thesis plot (benchmarks/bench_wait.py)
OVERVIEW_LOAD = 0.6


def heading_figure(result: Result):
    """Heading and ordered heading (deg) above the rudder angle and order (deg), for a run that orders a
    heading or steers with the heading autopilot; None for any other run or without a heading signal."""
    from matplotlib.figure import Figure

    sc = result.scenario
    if not _steered(result):
        return None
    heading = signal(result, "heading")
    fig = Figure(figsize=(7, 5.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(result.time, heading * _TO_DEG, color="black", linewidth=1.1, label="heading")
    ordered = command_series(sc, "ordered_heading", result.time, 0.0)
    top.plot(result.time, ordered * _TO_DEG, color="tab:blue", linewidth=0.9, drawstyle="steps-post",
             label="ordered heading")
    top.set_ylabel("heading (deg)", fontsize=8)
    rudder = signal(result, "rudder")
    if rudder is not None:
        bottom.plot(result.time, rudder * _TO_DEG, color="black", linewidth=1.1, label="rudder angle")
    order = result.signals.get("controller.rudder_order")
    if order is not None and sc.initial.get("heading_autopilot"):
        bottom.plot(result.time, order * _TO_DEG, color="tab:orange", linewidth=0.8, label="rudder order (8080)")
    bottom.set_ylabel("rudder (deg)", fontsize=8)
    bottom.set_xlabel("time (s)")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=7)
    top.set_title(f"HEADING AND RUDDER VS TIME\n{sc.name}", fontsize=9)
    fig.subplots_adjust(**_HEADING_MARGINS)
    return fig


def _steered(result: Result) -> bool:
    """Does the run order a heading or steer with the heading autopilot, and has it a heading signal?"""
    sc = result.scenario
    steered = sc.initial.get("heading_autopilot") or any("ordered_heading" in c.values for c in sc.changes)
    return bool(steered) and signal(result, "heading") is not None


TANKS = (("forward_trim_tank", "forward trim tank", "tab:blue"), ("after_trim_tank", "after trim tank", "tab:green"),
         ("auxiliary_tank", "auxiliary tank", "black"))
PUMPS = (("trim_pump_order", "trim pump (+: aft to forward)", "tab:blue"),
         ("ballast_pump_order", "auxiliary pump (+: flood in)", "black"))


def tank_figure(result: Result):
    """The variable-ballast tanks' contents (t) above the pump orders (fractions of rated flow), for a run out
    of trim or with the trim loop on; None for any other run or without the tank signals."""
    from matplotlib.figure import Figure

    sc = result.scenario
    if not _trimming(result):
        return None
    fig = Figure(figsize=(7, 5.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    for name, label, color in TANKS:
        top.plot(result.time, result.signals[f"plant.{name}"] / 1000.0, color=color, linewidth=1.1, label=label)
    top.set_ylabel("water (t)", fontsize=8)
    for name, label, color in PUMPS:
        order = result.signals.get(f"controller.{name}")
        if order is not None:
            bottom.plot(result.time, order, color=color, linewidth=0.9, label=f"{label} (8080)")
    bottom.set_ylabel("pump order (of rated flow)", fontsize=8)
    bottom.set_xlabel("time (s)")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.4)
        if ax.get_legend_handles_labels()[0]:   # a controller without pump orders leaves the lower one empty
            ax.legend(fontsize=7)
    top.set_title(f"TRIM TANKS AND PUMP ORDERS VS TIME\n{sc.name}", fontsize=9)
    fig.subplots_adjust(**_HEADING_MARGINS)
    return fig


def _trimming(result: Result) -> bool:
    """Is the run out of trim or with the trim loop on, and has it the tank signals?"""
    sc = result.scenario
    out_of_trim = sc.initial.get("trim_control") or sc.initial_excess_weight or sc.initial_excess_moment
    return bool(out_of_trim) and all(f"plant.{name}" in result.signals for name, *_ in TANKS)


def write_comparison(results: list[Result], path: Path) -> Path:
    """The five thesis plots of several runs overlaid in one figure (e.g. thesis gains against full)."""
    return _save_png(overview_figure(results, " vs ".join(r.scenario.name for r in results)), path, 80)
