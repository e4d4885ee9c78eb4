"""The runs on a running Dask cluster."""

from __future__ import annotations

from fmu_common.errors import InputError
from orchestrator.sweep.worker import close_worker_fmus, run_task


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
