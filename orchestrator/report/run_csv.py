"""The run's CSV (the package docstring says its columns) and the one cell formatter of every CSV."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from fmu_common.files import atomic_write
from fmu_common.units import THESIS_UNITS
from orchestrator.master import Result
from orchestrator.report.signals import ROLE_COLUMNS, signal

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
    atomic_write(path, write)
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

    n = len(result.time)
    # a column equal bit for bit to one before it (a role column and its variable's thesis-unit column, the
    # plant's u and speed...) shares its texts: a third of the columns of a run of our FMUs, and the float
    # reprs are most of the file's cost
    known: dict[bytes, list[str]] = {}
    texts = []
    for _, _, values in columns:
        if values is None:
            texts.append([""] * n)
            continue
        column = np.asarray(values, dtype=np.float64)
        key = column.tobytes()
        if key not in known:
            known[key] = _float_texts(column)
        texts.append(known[key])
    w = csv.writer(fh)
    w.writerow([c[0] for c in columns])
    w.writerow([c[1] for c in columns])
    # the rows joined directly: a float's repr ('-1.5e-07', 'nan', 'inf') never needs a CSV quote
    fh.write("".join([",".join(row) + "\r\n" for row in zip(*texts)]))


def _float_texts(values) -> list[str]:
    """csv_cell(float(v)) for each v: the repr of the float64, column by column (20x faster than a csv_cell
    call per cell, which took two thirds of a 4,000 s run's wall time). A column of few distinct values (the
    controller's counts, words, flags) formats each distinct bit pattern once: -0.0 and each nan stay apart."""
    column = np.asarray(values, dtype=np.float64)
    distinct, index = np.unique(column.view(np.int64), return_inverse=True)
    if 2 * len(distinct) > len(column):
        return list(map(float.__repr__, column.tolist()))
    texts = list(map(float.__repr__, distinct.view(np.float64).tolist()))
    return [texts[i] for i in index.tolist()]
