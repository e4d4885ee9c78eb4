"""After a sweep: heatmaps of metrics over (iw1, iw2) and the weights of least cost per condition."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from fmu_common.files import atomic_write
from orchestrator.report import NA
from orchestrator.sweep.results import finite_cell, cost_of
from orchestrator.sweep.spec import METRICS, Spec


def _conditions(spec: Spec, runs, rows):
    """{values of the fields other than iw1, iw2: {(iw1, iw2): finished row}}, in expansion order."""
    out: dict[tuple, dict] = {}
    others = [f for f in spec.fields if f not in ("iw1", "iw2")]
    for rid, values in runs:
        if rid in rows:
            key = tuple((f, values[f]) for f in others)
            out.setdefault(key, {})[(values["iw1"], values["iw2"])] = rows[rid]
    return out


def _label(condition: tuple) -> str:
    return ", ".join(f"{f} = {v:g}" if isinstance(v, float) else f"{f} = {v}" for f, v in condition) or "all"


def write_heatmaps(spec: Spec, runs, rows, out: Path) -> list[Path]:
    """DIR/heatmap_<metric>.png: the metric over (iw1, iw2), one panel per value of the other fields;
    blank cells: failed or n/a (a run that never settles has no settling time)."""
    if not spec.plots:   # plots need iw1 and iw2 in the grid (load_spec); without plots there may be none
        return []
    from matplotlib.figure import Figure
    conditions = _conditions(spec, runs, rows)
    iw1s, iw2s = sorted(set(spec.grid["iw1"])), sorted(set(spec.grid["iw2"]))
    paths = []
    for metric in spec.plots:
        unit = dict(METRICS)[metric]
        fig = Figure(figsize=(3.6 * len(conditions) + 0.8, 3.6))
        axes = fig.subplots(1, len(conditions), squeeze=False)[0]
        for ax, (condition, cells) in zip(axes, conditions.items()):
            grid = np.full((len(iw1s), len(iw2s)), np.nan)
            for (a, b), row in cells.items():
                value = (row.get("metrics") or {}).get(metric)
                if value is not None and a in iw1s and b in iw2s:
                    grid[iw1s.index(a), iw2s.index(b)] = value
            image = ax.imshow(grid, origin="lower", cmap="viridis")
            for i, j in np.ndindex(grid.shape):
                ax.text(j, i, NA if np.isnan(grid[i, j]) else f"{grid[i, j]:.3g}", ha="center", va="center",
                        fontsize=7, color="black" if np.isnan(grid[i, j]) else "white")
            ax.set_xticks(range(len(iw2s)), iw2s)
            ax.set_yticks(range(len(iw1s)), iw1s)
            ax.set_xlabel("iw2")
            ax.set_ylabel("iw1")
            ax.set_title(_label(condition), fontsize=8)
            fig.colorbar(image, ax=ax, shrink=0.8, label=f"{metric} ({unit})")
        fig.suptitle(f"{spec.base.name}: {metric}", fontsize=9)
        fig.tight_layout()
        path = out / f"heatmap_{metric}.png"
        atomic_write(path, lambda tmp, fig=fig: fig.savefig(tmp, dpi=80, format="png"))
        paths.append(path)
    return paths


def best_weights(spec: Spec, runs, rows) -> list[tuple[str, tuple | None, float]]:
    """(condition, (iw1, iw2) of the least cost or None if no run has a finite cost, that cost)."""
    table = []
    for condition, cells in _conditions(spec, runs, rows).items():
        costs = {w: cost_of(spec, row.get("metrics")) for w, row in cells.items()}
        best = min(costs, key=lambda w: (costs[w], w))
        table.append((_label(condition), best if math.isfinite(costs[best]) else None, costs[best]))
    return table


def write_best(spec: Spec, runs, rows, path: Path) -> list[str]:
    """DIR/best.csv and its lines as printed: the weights of least cost per condition."""
    table = best_weights(spec, runs, rows)
    cost = " + ".join(f"{w:g} {m}" for m, w in spec.cost.items())
    lines = [f"best weights under cost = {cost}"] + [
        f"  {label:30s} " + (f"iw1 = {b[0]}, iw2 = {b[1]}, cost {c:.2f}" if b else "none settles")
        for label, b, c in table]

    def write(tmp: Path):
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["condition", "iw1", "iw2", "cost"])
            for label, b, c in table:
                w.writerow([label, *(finite_cell(x) for x in (b or (None, None))), finite_cell(c)])
    atomic_write(path, write)
    return lines
