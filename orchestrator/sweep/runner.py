"""The sweep itself: one sweep per out folder, the unfinished runs on a pool, the rows as they finish."""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import time
from pathlib import Path

from fmu_common.errors import InputError
from fmu_common.files import atomic_write
from orchestrator.report import write_csv
from orchestrator.sweep.dask_pool import DaskPool
from orchestrator.sweep.local_pool import LocalPool
from orchestrator.sweep.results import drop_cut_line, read_journal, write_results
from orchestrator.sweep.runs import expand
from orchestrator.sweep.spec import Spec, SpecError


class Stopped(Exception):
    pass


def _progress(done: int, total: int, started: float, new: int, final: bool = False) -> None:
    import sys
    elapsed = time.perf_counter() - started
    rate = new / elapsed if elapsed > 0 else 0.0
    left = (total - done) / rate if rate > 0 else math.inf
    text = (f"sweep: {done}/{total} runs, {rate:.2f} runs/s, "
            f"{'done' if final else ('time left ' + (f'{left:.0f} s' if math.isfinite(left) else '?'))}")
    end = "\n" if final or not sys.stderr.isatty() else ""
    print(("\r" if sys.stderr.isatty() else "") + text, end=end, file=sys.stderr, flush=True)


_LOCK_NAME = ".sweep.lock"
_held_locks: dict[Path, int] = {}   # out folder -> the lock file's descriptor, held until this process ends
_STALE_TEMPORARY = re.compile(r"\..+\.[0-9a-f]{8}\.tmp")   # fmu_common.files.atomic_write's names


def lock_out(out: Path) -> None:
    """Take `out` for this process until it ends (an flock on out/.sweep.lock, which the system releases
    whatever way the process ends, kill -9 too): one sweep at a time per folder, and the heatmaps and
    best.csv written after sweep() returns are still under it. InputError if another process has it."""
    import fcntl
    key = out.resolve()
    if key in _held_locks:
        return
    fd = os.open(out / _LOCK_NAME, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
        os.close(fd)
        raise InputError(f"--out {out}: another sweep (pid {holder}) is running into this folder; "
                         f"wait for it to end or use another folder") from None
    except OSError as exc:   # a file system without locks (some network mounts)
        os.close(fd)
        raise InputError(f"--out {out}: cannot lock {_LOCK_NAME} there ({exc.strerror or exc}); "
                         f"use a local folder") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    _held_locks[key] = fd


def remove_stale_temporaries(out: Path) -> list[Path]:
    """Remove what a killed sweep left half-written (atomic_write's hidden temporaries) in `out` and
    out/runs; call only under lock_out, when no other sweep can be writing there."""
    removed = []
    for folder in (out, out / "runs"):
        if folder.is_dir():
            for path in folder.iterdir():
                if _STALE_TEMPORARY.fullmatch(path.name) and path.is_file():
                    path.unlink(missing_ok=True)
                    removed.append(path)
    return removed


def _take_out(out: Path, spec: Spec, plant: Path, controller: Path) -> None:
    """Make `out` this sweep's: locked, cleared of a killed sweep's temporaries, holding this spec (SpecError
    if it holds another's) and the versions of the project and FMUs."""
    from fmu_common.build.fmu_build import project_version
    out.mkdir(parents=True, exist_ok=True)
    lock_out(out)
    remove_stale_temporaries(out)
    spec_copy = out / "spec.toml"
    if spec_copy.exists() and spec_copy.read_text(encoding="utf-8") != spec.text:
        raise SpecError(f"--out {out}: holds a sweep of another spec (its spec.toml differs); "
                        f"use another folder")
    atomic_write(spec_copy, spec.text)
    atomic_write(out / "version.txt", f"project {project_version()}\nplant {plant}\ncontroller {controller}\n")


def sweep(spec: Spec, out: Path, plant: Path, controller: Path, cmap, ordering, workers: int | None = None,
          scheduler: str | None = None, should_stop=lambda: False,
          save_runs: str | list[str] = ()) -> tuple[int, int]:
    """Run the spec's unfinished runs into `out`; returns (runs finished now, runs in the sweep).

    save_runs: run ids, or "all", whose signals go to out/runs/<run_id>.csv; a finished run is run again
    if its CSV is missing. InputError for an id not in the sweep, or if another sweep is running into
    `out`. Stopped if `should_stop()` became true: the finished rows are kept (journal and results.csv),
    and so are those of the runs the local workers were in (they finish them)."""
    runs = expand(spec)
    ids = {rid for rid, _ in runs}
    save = ids if save_runs == "all" else set(save_runs)
    unknown = sorted(save - ids)
    if unknown:
        raise InputError(f"--save-run {unknown[0]}: no run of this id in the sweep (see results.csv's run_id)")
    _take_out(out, spec, plant, controller)
    journal = out / "journal.jsonl"
    rows = read_journal(journal)
    drop_cut_line(journal)
    saved = out / "runs"
    todo = [(rid, values) for rid, values in runs
            if rid not in rows or (rid in save and "error" not in rows[rid]
                                   and not (saved / f"{rid}.csv").exists())]
    plant_bytes, controller_bytes = plant.read_bytes(), controller.read_bytes()
    fmu_key = hashlib.sha256(plant_bytes + b"\0" + controller_bytes).hexdigest()

    if scheduler:
        pool = DaskPool(scheduler, plant_bytes, controller_bytes)
        task_fmus = pool.fmus
    else:
        pool = LocalPool(workers or os.cpu_count() or 1, plant_bytes, controller_bytes)
        task_fmus = (None, None)
    started, new = time.perf_counter(), 0
    stopped = False
    with journal.open("a", encoding="utf-8") as jf:

        def record(finished: list[dict]) -> None:
            nonlocal new
            for row in finished:
                result = row.pop("result", None)
                if result is not None:   # before the journal: a journalled saved run has its CSV
                    write_csv(result, saved / f"{row['run_id']}.csv")
                # one write of a whole line, flushed: a kill cuts at most the last line
                jf.write(json.dumps(row) + "\n")
                jf.flush()
                rows[row["run_id"]] = row
                new += 1

        try:
            for rid, values in todo:
                pool.submit((rid, values, spec.base, fmu_key, *task_fmus, cmap, ordering, rid in save))
            last_write = 0.0
            while pool.pending():
                if should_stop():
                    stopped = True
                    break
                finished = pool.wait(0.2)
                record(finished)
                now = time.perf_counter()
                if finished and now - last_write > 1.0:
                    write_results(out / "results.csv", spec, runs, rows)
                    _progress(sum(rid in rows for rid, _ in runs), len(runs), started, new)
                    last_write = now
        finally:
            record(pool.close(finish=stopped))
            write_results(out / "results.csv", spec, runs, rows)
    _progress(sum(rid in rows for rid, _ in runs), len(runs), started, new, final=True)
    if stopped:
        raise Stopped(f"after {new} runs ({sum(rid in rows for rid, _ in runs)} of {len(runs)} finished)")
    return new, len(runs)
