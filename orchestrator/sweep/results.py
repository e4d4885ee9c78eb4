"""What a sweep writes as it goes: the journal (what resume reads), results.csv, each run's cost."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from fmu_common.files import atomic_write
from orchestrator.report import csv_cell
from orchestrator.sweep.spec import METRICS, SWEEP_FIELDS, Spec


def read_journal(path: Path) -> dict[str, dict]:
    """The finished runs by id; a last line cut off by a kill is ignored (that run runs again)."""
    rows = {}
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            rows[row["run_id"]] = row
    return rows


def drop_cut_line(path: Path) -> None:
    """Truncate a last line a kill cut off, so that the next append starts a line of its own."""
    if path.exists():
        data = path.read_bytes()
        if data and not data.endswith(b"\n"):
            with path.open("r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)


def finite_cell(value) -> str:
    """report.csv_cell, with an empty cell also for a value that is not finite (an infinite cost, a diverged run)."""
    if isinstance(value, float) and not math.isfinite(value):
        value = None
    return csv_cell(value)


def write_results(path: Path, spec: Spec, runs: list[tuple[str, dict]], rows: dict[str, dict]) -> int:
    """results.csv (atomically): the finished runs in expansion order; returns their number."""
    fields = spec.fields
    units = [SWEEP_FIELDS.get(f, (None, ""))[1] for f in fields]

    def write(tmp: Path):
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["run_id", *fields, *(m for m, _ in METRICS), "error"])
            w.writerow(["", *units, *(u for _, u in METRICS), ""])
            for rid, values in runs:
                row = rows.get(rid)
                if row is None:
                    continue
                m = row.get("metrics") or {}
                w.writerow([rid, *(finite_cell(values.get(f)) for f in fields),
                            *(finite_cell(m.get(name)) for name, _ in METRICS), row.get("error", "")])
    atomic_write(path, write)
    return sum(rid in rows for rid, _ in runs)


def cost_of(spec: Spec, metrics_row: dict | None) -> float:
    """The spec's cost of a run: the weighted sum of its metrics; inf for a failed or unsettled run."""
    if not metrics_row:
        return math.inf
    total = 0.0
    for name, weight in spec.cost.items():
        value = metrics_row.get(name)
        if value is None or not math.isfinite(value):
            return math.inf
        total += weight * value
    return total
