"""Local worker processes, one run at a time each, so that a run whose worker died is known."""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from orchestrator.sweep.worker import close_worker_fmus, give_worker_fmus, run_task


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
    import signal as signals
    # Ctrl-C reaches the whole process group; the master decides, a worker finishes its run
    signals.signal(signals.SIGINT, signals.SIG_IGN)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tempfile.tempdir = str(folder)   # everything the FMUs unpack goes there: one folder to remove
    threading.Thread(target=_exit_with_master, args=(master_pid, folder), daemon=True).start()
    give_worker_fmus(plant, controller)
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
