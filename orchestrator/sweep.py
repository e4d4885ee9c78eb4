"""Sweeps: many closed-loop runs of one base scenario over a grid and/or random samples of its fields.

A spec (TOML):

    [sweep]
    scenario = "thesis-depth-60ft"   # bundled name, or a scenario file (relative to the spec's folder)
    duration_s = 200                 # optional: replaces the scenario's duration
    [grid]                           # lists per field: every combination
    iw1 = [1, 3, 5]
    iw2 = [1, 3, 5]
    [random]                         # optional: count samples per grid point, [low, high] per field
    count = 10
    seed = 1
    c1 = [0.5, 20.0]                 # floats: uniform in [low, high); integers: uniform in low..high
    [cost]                           # optional: weight per metric; the best-weights table minimises it
    settling_time_s = 1.0
    stern_travel_deg = 0.01

Fields (SWEEP_FIELDS, thesis units): iw1, iw2, c1, c2 (from t = 0, replacing the scenario's changes of
them), speed_ftps / speed_kn (initial and commanded speed), depth_step_ft (every ordered depth change
becomes initial depth + step), the scenario file's sea_state, wave_seed, sea_heading, sensor_noise and
rate_estimator (checked per run as in a scenario file: a bad value is a failed row), and `plant.NAME` /
`controller.NAME` for any FMU parameter (controller.gains, plant.significant_wave_height ...). A run's id is a hash of its field values: the same parameter set has the same
id in every sweep of the same spec. Outputs in DIR: results.csv (run_id, the varied fields, every summary
metric, error; a units row), journal.jsonl (one line per finished run, appended as it finishes: what
resume reads), spec.toml and version.txt. The rows are in expansion order whatever the completion order.
runs/<run_id>.csv (report.write_csv) for the runs marked with `save_runs` (the CLI's --save-run): a
finished run is run again only if its CSV is missing. One sweep at a time per DIR (DIR/.sweep.lock).
Local workers (LocalPool) take one run at a time: a run whose worker died goes to a new one once more, then
is a failed row; a worker exits when its master is gone; nothing they unpack outlives the sweep
(docs/orchestrator.md, Sweeps).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import itertools
import json
import math
import os
import re
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fmu_common.errors import InputError, ProjectError
from fmu_common.files import atomic_write, parse_toml, read_text
from fmu_common.units import DEG, FT, KNOT
from orchestrator.report import NA, Summary, csv_cell, summarize, signal, write_csv
from orchestrator.scenario import (SEA_AND_SENSOR_KEYS, Scenario, bundled_scenarios, check_duration,
                                   load_scenario, with_sea_and_sensors)


class SpecError(InputError):
    """A sweep spec is unusable; the message names the file and the field."""


# field -> (kind, unit in the CSV); plant.* / controller.* take the FMU parameter's own type
SWEEP_FIELDS: dict[str, tuple[type, str]] = {
    "iw1": (int, "1"), "iw2": (int, "1"), "c1": (float, "1"), "c2": (float, "1"),
    "speed_ftps": (float, "ft/s"), "speed_kn": (float, "kn"), "depth_step_ft": (float, "ft"),
    # the scenario file's [scenario] keys, checked per run as a scenario file's are (scenario.py)
    "sea_state": (int, "1"), "wave_seed": (int, "1"), "sea_heading": (object, "deg"),
    "sensor_noise": (bool, "1"), "rate_estimator": (str, "1"),
}
_SECTIONS = {"sweep", "grid", "random", "cost"}
_SWEEP_KEYS = {"scenario", "duration_s", "description", "plots"}
MAX_RUNS = 1_000_000

# metrics beyond report.Summary: plane activity, the total travel of each plane (deg)
EXTRA_METRICS = (("stern_travel_deg", "deg"), ("bow_travel_deg", "deg"))


def _metric_unit(name: str) -> str:
    for suffix, unit in (("_ftps", "ft/s"), ("_degps", "deg/s"), ("_per_min", "1/min"), ("_ft", "ft"),
                         ("_deg", "deg"), ("_s", "s")):
        if name.endswith(suffix):
            return unit
    return "T-states" if name == "max_cycles" else "1"


METRICS: tuple[tuple[str, str], ...] = tuple((f.name, _metric_unit(f.name))
                                              for f in dataclasses.fields(Summary)) + EXTRA_METRICS


@dataclass(frozen=True)
class Spec:
    path: Path
    text: str
    base: Scenario
    grid: dict[str, list]
    random: dict[str, tuple]        # field -> (low, high)
    count: int
    seed: int
    cost: dict[str, float]          # metric -> weight
    plots: tuple[str, ...] = ()     # metrics drawn as heatmaps over (iw1, iw2)

    @property
    def fields(self) -> list[str]:
        return list(self.grid) + [f for f in self.random if f not in self.grid]


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_field(where: str, name: str) -> None:
    role, dot, parameter = name.partition(".")
    if name in SWEEP_FIELDS or (dot and role in ("plant", "controller") and parameter):
        return
    raise SpecError(f"{where}: unknown field {name!r} (known: {', '.join(SWEEP_FIELDS)}, plant.NAME, "
                    f"controller.NAME)")


def _check_value(where: str, name: str, value) -> None:
    kind = SWEEP_FIELDS.get(name, (None, ""))[0]
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise SpecError(f"{where}: {value!r}: {name} takes integers")
    if kind is float and not _is_number(value):
        raise SpecError(f"{where}: {value!r}: {name} takes finite numbers")
    if kind is bool and not isinstance(value, bool):
        raise SpecError(f"{where}: {value!r}: {name} takes true or false")
    if kind is str and not isinstance(value, str):
        raise SpecError(f"{where}: {value!r}: {name} takes a string")
    if kind is object and not (isinstance(value, str) or _is_number(value)):
        raise SpecError(f"{where}: {value!r}: {name} takes a name or a number of degrees")
    if kind is None and not isinstance(value, (bool, int, float, str)):
        raise SpecError(f"{where}: {value!r}: an FMU parameter takes a number, boolean or string")


SWEEP_DIR = Path(__file__).resolve().parent / "sweeps"


def load_spec(path: str | Path) -> Spec:
    """The spec at `path` or a bundled one by name (orchestrator/sweeps/), checked: SpecError (one line
    naming the file and field) if unusable."""
    path = Path(path)
    if not path.exists() and (SWEEP_DIR / f"{path}.toml").is_file():
        path = SWEEP_DIR / f"{path}.toml"
    text = read_text(path, str(path), SpecError)
    data = parse_toml(text, str(path), SpecError)
    for key in data:
        if key not in _SECTIONS:
            raise SpecError(f"{path}: unknown section [{key}] (known: {', '.join(sorted(_SECTIONS))})")
    for key in _SECTIONS:
        if key in data and not isinstance(data[key], dict):
            raise SpecError(f"{path}: [{key}] must be a table")
    head = data.get("sweep", {})
    for key in head:
        if key not in _SWEEP_KEYS:
            raise SpecError(f"{path}: [sweep] {key}: unknown key (known: {', '.join(sorted(_SWEEP_KEYS))})")
    name = head.get("scenario")
    if not isinstance(name, str):
        raise SpecError(f"{path}: [sweep] scenario: missing; give a bundled name or a scenario file")
    if name not in bundled_scenarios() and not Path(name).is_absolute():
        name = str(path.parent / name)
    base = load_scenario(name)
    if "duration_s" in head:
        base = replace(base, duration=check_duration(head["duration_s"], base.sample_period,
                                                     f"{path}: [sweep] duration_s"))
    grid = {}
    for key, values in data.get("grid", {}).items():
        where = f"{path}: [grid] {key}"
        _check_field(f"{path}: [grid]", key)
        if not isinstance(values, list) or not values:
            raise SpecError(f"{where}: must be a non-empty list of values")
        for v in values:
            _check_value(where, key, v)
        grid[key] = values
    rnd = dict(data.get("random", {}))
    count, seed = rnd.pop("count", None), rnd.pop("seed", 0)
    ranges = {}
    for key, bounds in rnd.items():
        where = f"{path}: [random] {key}"
        _check_field(f"{path}: [random]", key)
        if key in grid:
            raise SpecError(f"{where}: also in [grid]; vary a field one way")
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(_is_number(b) for b in bounds)) \
                or not bounds[0] <= bounds[1]:
            raise SpecError(f"{where}: {bounds!r}: must be a range [low, high] of two numbers, low <= high")
        if SWEEP_FIELDS.get(key, (float,))[0] in (bool, str):
            raise SpecError(f"{where}: {key} is not a number: list its values in [grid]")
        if SWEEP_FIELDS.get(key, (float,))[0] is int and not all(isinstance(b, int) for b in bounds):
            raise SpecError(f"{where}: {bounds!r}: {key} takes integers")
        ranges[key] = tuple(bounds)
    if ranges or count is not None:
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise SpecError(f"{path}: [random] count: {count!r}: must be a positive integer")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SpecError(f"{path}: [random] seed: {seed!r}: must be a non-negative integer")
        if not ranges:
            raise SpecError(f"{path}: [random]: count without any field range")
    if not grid and not ranges:
        raise SpecError(f"{path}: nothing to vary: give [grid] lists or [random] ranges")
    known = {m for m, _ in METRICS}
    cost = {}
    for key, weight in data.get("cost", {}).items():
        if key not in known:
            raise SpecError(f"{path}: [cost] {key}: unknown metric (known: {', '.join(sorted(known))})")
        if not _is_number(weight):
            raise SpecError(f"{path}: [cost] {key}: {weight!r}: the weight must be a finite number")
        cost[key] = float(weight)
    plots = head.get("plots", [])
    if not isinstance(plots, list) or not all(isinstance(m, str) and m in known for m in plots):
        raise SpecError(f"{path}: [sweep] plots: {plots!r}: must be a list of metric names "
                        f"(known: {', '.join(sorted(known))})")
    if plots and not {"iw1", "iw2"} <= set(grid):
        raise SpecError(f"{path}: [sweep] plots: heatmaps are over (iw1, iw2): give both in [grid]")
    spec = Spec(path, text, base, grid, ranges, count or 0, seed, cost, tuple(plots))
    n = math.prod(len(v) for v in grid.values()) * (spec.count if ranges else 1)
    if n > MAX_RUNS:
        raise SpecError(f"{path}: {n} runs; at most {MAX_RUNS} per sweep")
    return spec


# ---------------------------------------------------------------- runs
def run_id(values: dict) -> str:
    """A stable id of a parameter set: the same values give the same id, whatever the expansion order."""
    canonical = json.dumps(sorted(values.items()), separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:12]


def expand(spec: Spec) -> list[tuple[str, dict]]:
    """(run id, field values) of every run, in a fixed order: the grid in the spec's order (last field
    fastest), each grid point with the same `count` random samples; a repeated parameter set runs once."""
    points = [dict(zip(spec.grid, combo)) for combo in itertools.product(*spec.grid.values())]
    samples = [{}]
    if spec.random:
        rng = np.random.default_rng(spec.seed)
        samples = []
        for _ in range(spec.count):
            sample = {}
            for key, (low, high) in spec.random.items():
                if isinstance(low, int) and isinstance(high, int):
                    sample[key] = int(rng.integers(low, high, endpoint=True))
                else:
                    sample[key] = float(rng.uniform(low, high))
            samples.append(sample)
    runs, seen = [], set()
    for point in points:
        for sample in samples:
            values = {**point, **sample}
            rid = run_id(values)
            if rid not in seen:
                seen.add(rid)
                runs.append((rid, values))
    return runs


def scenario_for(base: Scenario, values: dict, rid: str) -> Scenario:
    """The base scenario with the run's field values; ScenarioError-like InputError if one is unusable."""
    initial = dict(base.initial)
    changes = list(base.changes)
    plant, controller = dict(base.plant_parameters), dict(base.controller_parameters)
    speed = depth = None
    sea = {key: value for key, value in values.items() if key in SEA_AND_SENSOR_KEYS}
    if sea:
        base = with_sea_and_sensors(base, sea, "sweep field")
    for key, value in values.items():
        if key in SEA_AND_SENSOR_KEYS:
            continue
        if key in ("iw1", "iw2"):
            if not 1 <= value <= 5:
                raise InputError(f"{key} = {value}: weight selector outside 1..5")
        if key in ("iw1", "iw2", "c1", "c2"):
            initial[key] = value
            changes = [replace(c, values={k: v for k, v in c.values.items() if k != key}) for c in changes]
        elif key in ("speed_ftps", "speed_kn"):
            if speed is not None:
                raise InputError("speed_ftps and speed_kn both given")
            speed = value * (FT if key == "speed_ftps" else KNOT)
            if not speed > 0:
                raise InputError(f"{key} = {value}: the speed must be positive")
        elif key == "depth_step_ft":
            depth = base.initial_depth + value * FT
        else:
            role, _, name = key.partition(".")
            (plant if role == "plant" else controller)[name] = value
    if speed is not None:
        initial["command_speed"] = speed
    if depth is not None:
        if not any("ordered_depth" in c.values for c in changes):
            raise InputError(f"depth_step_ft: the scenario {base.name} has no ordered depth change")
        changes = [replace(c, values={**c.values, "ordered_depth": depth}) if "ordered_depth" in c.values
                   else c for c in changes]
    return replace(base, name=f"{base.name}-{rid}", initial=initial, changes=tuple(changes),
                   initial_speed=base.initial_speed if speed is None else speed,
                   plant_parameters=plant, controller_parameters=controller)


def metrics(result) -> dict:
    """Every summary metric of a run (thesis units), and the planes' total travel."""
    out = dataclasses.asdict(summarize(result))
    for name, role in (("stern_travel_deg", "stern_plane"), ("bow_travel_deg", "bow_plane")):
        values = signal(result, role)
        if values is None:
            values = signal(result, f"{role}_order")
        out[name] = None if values is None else float(np.sum(np.abs(np.diff(values)))) / DEG
    return out


class _Fmus:
    """A worker's FMUs, instantiated once and reset (fmi2Reset) between runs; reopened after a failure.

    Measured (docs/orchestrator.md, Sweeps): reset is bit-identical to fresh instances and saves the
    unpacking and loading, 30 % of a 400 s run with the Python FMUs, more with the native ones.
    `busy` is held during a run, so close_worker_fmus (from another thread) never closes a pair in use."""

    def __init__(self):
        self.key = None
        self.pair = None
        self.used = False
        self.folder = None
        self.busy = threading.Lock()

    def get(self, key: str, plant: bytes, controller: bytes):
        """The pair for the FMU files whose digest is `key` (computed once by the master, not per run)."""
        from orchestrator.fmu_instance import FmuInstance
        if key != self.key:
            self.close()
            # the FMU files come as bytes: a remote worker needs no shared disk
            self.folder = tempfile.mkdtemp(prefix="sweep-fmus-")
            paths = []
            for role, data in (("plant", plant), ("controller", controller)):
                p = Path(self.folder) / role / "model.fmu"
                p.parent.mkdir()
                p.write_bytes(data)
                paths.append(p)
            plant_fmu = FmuInstance(paths[0], "plant")
            try:
                controller_fmu = FmuInstance(paths[1], "controller")
            except BaseException:
                plant_fmu.close()
                raise
            self.pair = (plant_fmu, controller_fmu)
            self.key, self.used = key, False
        elif self.used:
            for f in self.pair:
                f.reset()
        self.used = True
        return self.pair

    def close(self):
        if self.pair:
            for f in self.pair:
                f.close()
        if self.folder:
            shutil.rmtree(self.folder, ignore_errors=True)
        self.key = self.pair = self.folder = None


_local = threading.local()   # one FMU pair per worker thread (a Dask worker may run several threads)
_all_fmus: list[_Fmus] = []  # every thread's pair in this process, for close_worker_fmus
_all_fmus_lock = threading.Lock()


def close_worker_fmus() -> int:
    """Close this process's idle FMU pairs and remove what they unpacked; returns how many were closed.
    The master calls it on every Dask worker at the end of a sweep (a Dask worker outlives the sweep, and
    its unpacked FMUs would stay in its temporary folder until it exits)."""
    closed = 0
    with _all_fmus_lock:
        for fmus in _all_fmus:
            if fmus.pair is not None and fmus.busy.acquire(blocking=False):
                try:
                    fmus.close()
                    closed += 1
                finally:
                    fmus.busy.release()
    return closed


# A local worker process's FMU files, given once at its start (a Dask worker gets them scattered instead).
_worker_fmus: tuple[bytes, bytes] | None = None


def run_task(task: tuple) -> dict:
    """One run in a worker: (run id, values, base scenario, FMU key, plant bytes, controller bytes, map,
    ordering, save) -> {"run_id", "values", "metrics" or "error"}, and "result" (the master.Result, for its
    CSV) if save. The bytes are None in a local worker process (it has them from its start). A failure is
    a row, never an exception."""
    from orchestrator.master import run_instances
    rid, values, base, key, plant, controller, cmap, ordering, save = task
    if plant is None:
        plant, controller = _worker_fmus
    fmus = getattr(_local, "fmus", None)
    if fmus is None:
        fmus = _local.fmus = _Fmus()
        with _all_fmus_lock:
            _all_fmus.append(fmus)
    row = {"run_id": rid, "values": values}
    with fmus.busy:
        try:
            scenario = scenario_for(base, values, rid)
            pair = fmus.get(key, plant, controller)
            result = run_instances(scenario, *pair, cmap, ordering)
            row["metrics"] = metrics(result)
            if save:
                row["result"] = result   # sent back: a remote worker has no shared disk
        except (ProjectError, ValueError, TypeError) as exc:
            fmus.close()   # an FMU that failed may be unusable: the next run instantiates afresh
            row["error"] = " ".join(str(exc).split()) or type(exc).__name__
    return row


# ---------------------------------------------------------------- local worker processes
WATCH_PERIOD_S = 0.2   # how often a local worker checks that its master is alive


def _exit_with_master(master_pid: int, folder: Path) -> None:
    """A worker's watch thread: when the master is gone (kill -9 re-parents the worker), remove what the
    worker unpacked and exit at once, even in the middle of a run (its result has no one to go to)."""
    while os.getppid() == master_pid:
        time.sleep(WATCH_PERIOD_S)
    shutil.rmtree(folder, ignore_errors=True)
    try:
        folder.parent.rmdir()   # the sweep's scratch folder, once its last worker has gone
    except OSError:
        pass
    os._exit(1)


def _worker_main(conn, plant: bytes, controller: bytes, folder: str, master_pid: int) -> None:
    """A local worker process: runs the tasks it receives on `conn`, one at a time, until None or EOF."""
    global _worker_fmus
    import signal as signals
    # Ctrl-C reaches the whole process group; the master decides, a worker finishes its run
    signals.signal(signals.SIGINT, signals.SIG_IGN)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tempfile.tempdir = str(folder)   # everything the FMUs unpack goes there: one folder to remove
    threading.Thread(target=_exit_with_master, args=(master_pid, folder), daemon=True).start()
    _worker_fmus = (plant, controller)   # once per process, not pickled with every run
    try:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            if task is None:
                break
            try:
                row = run_task(task)
            except Exception as exc:   # not an FMU's or an input's fault (those are rows): still a row
                row = {"run_id": task[0], "values": task[1],
                       "error": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}
            conn.send(row)
    finally:
        close_worker_fmus()
        shutil.rmtree(folder, ignore_errors=True)


@dataclass
class _Worker:
    process: object
    conn: object
    folder: Path
    task: tuple | None = None
    attempt: int = 0


class LocalPool:
    """Local worker processes (spawn), each given one run at a time, so the master knows which run a worker
    had when it died: that run is given to a new worker once more, and a second death makes it a failed row.
    Every worker unpacks its FMUs into its own folder under one scratch folder of the system's temporary
    directory, which the pool removes (also a dead worker's) and each worker removes as it exits."""

    def __init__(self, size: int, plant: bytes, controller: bytes):
        import multiprocessing
        self._context = multiprocessing.get_context("spawn")
        self._size, self._fmus = size, (plant, controller)
        self.scratch = Path(tempfile.mkdtemp(prefix=f"sweep-{os.getpid()}-"))
        self._queue: list[tuple[tuple, int]] = []   # (task, attempt), next first
        self._idle: list[_Worker] = []
        self._busy: list[_Worker] = []
        self._started = 0

    def submit(self, task: tuple) -> None:
        self._queue.append((task, 0))

    def pending(self) -> int:
        return len(self._queue) + len(self._busy)

    def running(self) -> dict[str, int]:
        """run id -> the pid of the worker process it is on."""
        return {w.task[0]: w.process.pid for w in self._busy}

    def _start(self) -> _Worker:
        parent, child = self._context.Pipe()
        folder = self.scratch / f"worker-{self._started}"
        self._started += 1
        process = self._context.Process(target=_worker_main, daemon=True, name=f"sweep worker {self._started}",
                                        args=(child, *self._fmus, str(folder), os.getpid()))
        process.start()
        child.close()   # the worker holds the only other end: its death closes the pipe
        return _Worker(process, parent, folder)

    def _dispatch(self) -> None:
        while self._queue and (self._idle or len(self._busy) < self._size):
            worker = self._idle.pop() if self._idle else self._start()
            task, attempt = self._queue.pop(0)
            try:
                worker.conn.send(task)
            except OSError:   # died while idle: not this run's fault
                self._bury(worker)
                self._queue.insert(0, (task, attempt))
                continue
            worker.task, worker.attempt = task, attempt
            self._busy.append(worker)

    def _bury(self, worker: _Worker) -> str:
        """Reap a dead worker, remove its folder; returns how it ended."""
        worker.conn.close()
        worker.process.join(timeout=5)
        code = worker.process.exitcode
        shutil.rmtree(worker.folder, ignore_errors=True)
        if code is not None and code < 0:
            import signal as signals
            try:
                return f"killed by {signals.Signals(-code).name}"
            except ValueError:
                return f"killed by signal {-code}"
        return f"exit status {code}"

    def wait(self, timeout: float) -> list[dict]:
        """The rows finished within `timeout` s (or at once if some are ready)."""
        from multiprocessing.connection import wait
        self._dispatch()
        if not self._busy:
            return []
        rows = []
        for conn in wait([w.conn for w in self._busy], timeout):
            worker = next(w for w in self._busy if w.conn is conn)
            self._busy.remove(worker)
            try:
                rows.append(conn.recv())
                self._idle.append(worker)
                continue
            except (EOFError, OSError):
                how = self._bury(worker)
            rid, values = worker.task[:2]
            if worker.attempt == 0:
                self._queue.insert(0, (worker.task, 1))   # once more, on a new worker
            else:
                rows.append({"run_id": rid, "values": values,
                             "error": f"the worker process died during this run twice ({how})"})
        self._dispatch()
        return rows

    def close(self, finish: bool) -> list[dict]:
        """Stop the workers; with `finish`, first wait for the runs they have (returned as rows). The
        queued runs are dropped. Removes the scratch folder."""
        self._queue.clear()
        rows = []
        while finish and self._busy:
            rows += self.wait(1.0)
            self._queue.clear()   # a died run's retry: not now
        for worker in self._idle + self._busy:
            try:
                worker.conn.send(None)
            except OSError:
                pass
        for worker in self._idle + self._busy:
            worker.process.join(timeout=10)
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join()
            worker.conn.close()
        self._idle, self._busy = [], []
        shutil.rmtree(self.scratch, ignore_errors=True)
        return rows


class DaskPool:
    """The runs on a running Dask cluster: the FMU files scattered once to every worker; a run whose future
    fails (Dask gave up after its own retries on lost workers: KilledWorker) is a failed row."""

    def __init__(self, scheduler: str, plant: bytes, controller: bytes):
        from distributed import Client
        try:
            self._client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        self._executor = self._client.get_executor(pure=False)
        # sent once to every worker, not with every run
        self.fmus = tuple(self._client.scatter([plant, controller], broadcast=True))
        self._futures: dict = {}

    def submit(self, task: tuple) -> None:
        self._futures[self._executor.submit(run_task, task)] = task

    def pending(self) -> int:
        return len(self._futures)

    def wait(self, timeout: float) -> list[dict]:
        import concurrent.futures as cf
        done, _ = cf.wait(list(self._futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        rows = []
        for fut in done:
            rid, values = self._futures.pop(fut)[:2]
            try:
                rows.append(fut.result())
            except Exception as exc:   # the run's worker died (every retry), or it could not be sent
                said = " ".join(str(exc).split()).split(". ")[0]   # KilledWorker's first sentence says it
                rows.append({"run_id": rid, "values": values,
                             "error": f"the Dask worker failed: {type(exc).__name__}" + (f": {said}" if said else "")})
        return rows

    def close(self, finish: bool) -> list[dict]:
        """Cancel the runs not finished (a Dask run cannot be told to finish and report)."""
        for fut in self._futures:
            fut.cancel()
        self._futures = {}
        try:
            self._client.run(close_worker_fmus)   # the workers outlive the sweep; their unpacked FMUs not
        except Exception:   # a worker gone meanwhile: nothing of it to clean
            pass
        self._client.close()
        return []


# ---------------------------------------------------------------- outputs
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


def _drop_cut_line(path: Path) -> None:
    """Truncate a last line a kill cut off, so that the next append starts a line of its own."""
    if path.exists():
        data = path.read_bytes()
        if data and not data.endswith(b"\n"):
            with path.open("r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)


def _cell(value) -> str:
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
                w.writerow([rid, *(_cell(values.get(f)) for f in fields),
                            *(_cell(m.get(name)) for name, _ in METRICS), row.get("error", "")])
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


# ---------------------------------------------------------------- the sweep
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


def sweep(spec: Spec, out: Path, plant: Path, controller: Path, cmap, ordering, workers: int | None = None,
          scheduler: str | None = None, should_stop=lambda: False,
          save_runs: str | list[str] = ()) -> tuple[int, int]:
    """Run the spec's unfinished runs into `out`; returns (runs finished now, runs in the sweep).

    save_runs: run ids, or "all", whose signals go to out/runs/<run_id>.csv; a finished run is run again
    if its CSV is missing. InputError for an id not in the sweep, or if another sweep is running into
    `out`. Stopped if `should_stop()` became true: the finished rows are kept (journal and results.csv),
    and so are those of the runs the local workers were in (they finish them)."""
    from fmu_common.build.fmu_build import project_version

    runs = expand(spec)
    ids = {rid for rid, _ in runs}
    save = ids if save_runs == "all" else set(save_runs)
    unknown = sorted(save - ids)
    if unknown:
        raise InputError(f"--save-run {unknown[0]}: no run of this id in the sweep (see results.csv's run_id)")
    out.mkdir(parents=True, exist_ok=True)
    lock_out(out)
    remove_stale_temporaries(out)
    spec_copy = out / "spec.toml"
    if spec_copy.exists() and spec_copy.read_text(encoding="utf-8") != spec.text:
        raise SpecError(f"--out {out}: holds a sweep of another spec (its spec.toml differs); "
                        f"use another folder")
    atomic_write(spec_copy, spec.text)
    atomic_write(out / "version.txt", f"project {project_version()}\nplant {plant}\ncontroller {controller}\n")
    journal = out / "journal.jsonl"
    rows = read_journal(journal)
    _drop_cut_line(journal)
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


# ---------------------------------------------------------------- heatmaps and the best weights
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
                w.writerow([label, *(_cell(x) for x in (b or (None, None))), _cell(c)])
    atomic_write(path, write)
    return lines
