"""One run in a worker (a local process or a Dask worker): the worker's FMU pair, reused between runs."""

from __future__ import annotations

import shutil
import tempfile
import threading
from pathlib import Path

from fmu_common.errors import ProjectError
from orchestrator.sweep.runs import metrics, scenario_for


class _Fmus:
    """A worker's FMUs, instantiated once and reset (fmi2Reset) between runs; reopened after a failure.

    Reset is bit-identical to fresh instances (tests/test_master_reuse.py) and saves the unpacking and
    loading: docs/orchestrator.md, Cost (`python benchmarks/bench_native_pair.py`).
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


def give_worker_fmus(plant: bytes, controller: bytes) -> None:
    """A local worker process's FMU files, once at its start (not pickled with every run)."""
    global _worker_fmus
    _worker_fmus = (plant, controller)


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
