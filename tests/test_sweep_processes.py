"""Sweeps with real processes going wrong (orchestrator/sweep/): the same results.csv bytes from
local workers, a resume and a Dask LocalCluster of worker processes (with measures numpy would have made
np.float64); nothing left in the temporary folder; a killed worker's run retried once, then a failed row,
while the sweep goes on; a kill -9 of the master ends its workers, and a resume removes its half-written
files; a second sweep into the same folder refused."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from orchestrator.__main__ import main
from orchestrator.connections import default_map
from orchestrator.sweep import LocalPool, expand, load_spec, read_journal

ROOT = Path(__file__).resolve().parent.parent
# settling allowance 0: the measuring window (100 s to the end) holds the plane reversals per minute
SCENARIO = """[scenario]
extends = "thesis-depth-60ft"
duration_s = {duration}
settling_allowance_s = 0.0
"""
SPEC = """[sweep]
scenario = "scenario.toml"
[grid]
iw1 = [1, 5]
iw2 = {iw2}
"""
DEADLINE_S = 120   # generous: a bound on a hang, not a timing


def _spec(tmp_path: Path, duration: float = 110.0, iw2: str = "[2, 3]") -> Path:
    (tmp_path / "scenario.toml").write_text(SCENARIO.format(duration=duration))
    path = tmp_path / "spec.toml"
    path.write_text(SPEC.format(iw2=iw2))
    return path


def _fmus(fmu_dir: Path) -> list[str]:
    return ["--plant", str(fmu_dir / "SubmarinePlant.fmu"), "--controller", str(fmu_dir / "Controller8080.fmu")]


@pytest.fixture
def fresh_tmp(tmp_path, monkeypatch) -> Path:
    """An empty temporary folder for this process (tempfile) and the processes it starts (TMPDIR)."""
    folder = tmp_path / "tmpdir"
    folder.mkdir()
    monkeypatch.setenv("TMPDIR", str(folder))
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def _popen_sweep(spec: Path, out: Path, fmu_dir: Path, tmp: Path, *extra: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT), TMPDIR=str(tmp))
    return subprocess.Popen([sys.executable, "-m", "orchestrator", "sweep", str(spec), "--out", str(out),
                             *_fmus(fmu_dir), *extra], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _wait_for_journal(proc: subprocess.Popen, journal: Path, lines: int) -> None:
    deadline = time.monotonic() + DEADLINE_S
    while not (journal.exists() and journal.read_text().count("\n") >= lines):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)


def _children(pid: int) -> list[int]:
    return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def _workers(pid: int) -> list[int]:
    """The sweep's worker processes among its children (not multiprocessing's resource tracker)."""
    return [c for c in _children(pid) if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def test_results_csv_is_plain_numbers_and_the_same_bytes_locally_after_a_resume_and_on_dask(
        fmu_dir, tmp_path, fresh_tmp, capsys):
    distributed = pytest.importorskip("distributed")
    spec = _spec(tmp_path)
    local, dask = tmp_path / "local", tmp_path / "dask"
    assert main(["sweep", str(spec), "--out", str(local), "--workers", "2", *_fmus(fmu_dir)]) == 0
    assert sorted(fresh_tmp.iterdir()) == []   # the workers' unpacked FMUs are gone
    text = (local / "results.csv").read_text()
    rows = list(csv.reader(text.splitlines()))
    head = rows[0]
    assert len(rows) == 2 + 4 and all(r[-1] == "" for r in rows[2:])
    for row in rows[2:]:   # every metric a plain number or empty (numpy 2's repr wrote np.float64(...))
        for name, cell in zip(head[3:-1], row[3:-1]):
            assert cell == "" or float(cell) == float(cell), (name, cell)
    reversal_cells = [r[head.index("stern_reversals_per_min")] for r in rows[2:]]
    assert all(float(c) > 0 for c in reversal_cells)   # the window holds reversals: the cells are measured

    # a resume: two runs in the journal, the other two run again
    journal = (local / "journal.jsonl").read_text().splitlines(keepends=True)
    (local / "journal.jsonl").write_text("".join(journal[:2]))
    (local / "results.csv").unlink()
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(local), "--workers", "2", *_fmus(fmu_dir)]) == 0
    assert "2 runs now, 4 in the sweep" in capsys.readouterr().out
    assert (local / "results.csv").read_text() == text

    # a Dask cluster of two worker processes
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  local_directory=str(tmp_path / "dask-space")) as cluster:
        assert main(["sweep", str(spec), "--out", str(dask), "--scheduler", cluster.scheduler_address,
                     *_fmus(fmu_dir)]) == 0
        # the workers live on; what they unpacked does not (Dask keeps a scratch folder of its own)
        assert sorted(p.name for p in fresh_tmp.iterdir()) in ([], ["dask-scratch-space"])
        assert not [p for p in fresh_tmp.rglob("*") if p.name.startswith(("sweep-", "plant-", "controller-"))]
    assert (dask / "results.csv").read_text() == text


def test_a_killed_workers_run_is_retried_once_then_a_failed_row_and_the_pool_goes_on(fmu_dir, tmp_path,
                                                                                  fresh_tmp):
    spec = load_spec(_spec(tmp_path, duration=400.0, iw2="[2, 3, 4]"))
    runs = expand(spec)
    plant, controller = ((fmu_dir / name).read_bytes() for name in ("SubmarinePlant.fmu", "Controller8080.fmu"))

    def task(rid, values):
        return (rid, values, spec.base, "key", None, None, default_map(), "gauss-seidel", False)

    pool = LocalPool(1, plant, controller)
    try:
        (rid, values), later = runs[0], runs[1]
        pool.submit(task(rid, values))
        for attempt in (1, 2):
            assert pool.wait(0) == []   # handed to a worker
            (running, pid), = pool.running().items()
            assert running == rid
            os.kill(pid, signal.SIGKILL)
            finished = []
            deadline = time.monotonic() + DEADLINE_S
            while not finished and pool.running().get(rid) == pid:
                assert time.monotonic() < deadline
                finished = pool.wait(0.2)
            if attempt == 1:
                assert finished == [] and pool.pending() == 1   # given to a new worker
        assert finished == [{"run_id": rid, "values": values,
                             "error": "the worker process died during this run twice (killed by SIGKILL)"}]
        pool.submit(task(*later))
        rows = []
        deadline = time.monotonic() + DEADLINE_S
        while not rows:
            assert time.monotonic() < deadline
            rows = pool.wait(0.2)
        assert rows[0]["run_id"] == later[0] and "metrics" in rows[0]
    finally:
        pool.close(finish=False)
    assert sorted(fresh_tmp.iterdir()) == []   # the dead workers' folders too


def test_a_sweep_goes_on_when_a_worker_is_killed(fmu_dir, tmp_path, fresh_tmp):
    spec = _spec(tmp_path, duration=400.0, iw2="[1, 2]")
    out = tmp_path / "out"
    proc = _popen_sweep(spec, out, fmu_dir, fresh_tmp, "--workers", "2")
    _wait_for_journal(proc, out / "journal.jsonl", 1)
    os.kill(_workers(proc.pid)[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=DEADLINE_S)
    assert proc.returncode == 0 and "Traceback" not in err, err
    rows = read_journal(out / "journal.jsonl")
    assert len(rows) == 4 and all("metrics" in r for r in rows.values())   # the killed run, run again
    assert sorted(fresh_tmp.iterdir()) == []


def test_kill_9_of_the_master_ends_its_workers_and_a_resume_removes_its_temporaries(fmu_dir, tmp_path,
                                                                                   fresh_tmp, capsys):
    spec = _spec(tmp_path, duration=400.0, iw2="[1, 2]")
    out = tmp_path / "out"
    proc = _popen_sweep(spec, out, fmu_dir, fresh_tmp, "--workers", "2")
    _wait_for_journal(proc, out / "journal.jsonl", 1)
    assert len(_workers(proc.pid)) == 2
    workers = _children(proc.pid)   # the resource tracker too
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=DEADLINE_S)
    deadline = time.monotonic() + DEADLINE_S
    while any(_alive(w) for w in workers):   # each notices its master is gone, mid-run too
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert sorted(fresh_tmp.iterdir()) == []
    # what a kill during atomic_write leaves: a hidden temporary beside results.csv and a saved run's CSV
    stale = [out / ".results.csv.0123abcd.tmp", out / "runs" / ".0123456789ab.csv.89abcdef.tmp"]
    stale[1].parent.mkdir()
    for path in stale:
        path.write_text("half")
    done = len(read_journal(out / "journal.jsonl"))
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "2", *_fmus(fmu_dir)]) == 0
    assert f"{4 - done} runs now, 4 in the sweep" in capsys.readouterr().out
    assert not any(p.exists() for p in stale)
    assert len((out / "results.csv").read_text().splitlines()) == 2 + 4


def test_a_second_sweep_into_the_same_folder_is_refused_in_one_line_exit_2(fmu_dir, tmp_path, fresh_tmp,
                                                                           capsys):
    spec = _spec(tmp_path, duration=400.0, iw2="[1, 2]")
    out = tmp_path / "out"
    proc = _popen_sweep(spec, out, fmu_dir, fresh_tmp, "--workers", "1")
    try:
        _wait_for_journal(proc, out / "journal.jsonl", 1)
        journal = (out / "journal.jsonl").read_bytes()
        capsys.readouterr()
        assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", *_fmus(fmu_dir)]) == 2
        err = capsys.readouterr().err.strip()
        assert err == (f"orchestrator: error: --out {out}: another sweep (pid {proc.pid}) is running into this "
                       f"folder; wait for it to end or use another folder")
        assert (out / "journal.jsonl").read_bytes()[:len(journal)] == journal   # nothing run twice
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        proc.communicate(timeout=DEADLINE_S)
    assert proc.returncode == 130
    rows = (out / "journal.jsonl").read_text().splitlines()
    assert len(rows) == len({r.split('"run_id": "')[1][:12] for r in rows})


def test_a_run_whose_dask_worker_is_killed_is_a_failed_row_and_the_sweep_goes_on(fmu_dir, tmp_path, capsys):
    """Dask reschedules a lost worker's runs itself; here it may not (allowed-failures 0), so the run's
    future fails with KilledWorker: a failed row, not a traceback."""
    distributed = pytest.importorskip("distributed")
    import dask
    spec = _spec(tmp_path, duration=400.0, iw2="[1, 2]")
    out = tmp_path / "out"
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                     local_directory=str(tmp_path / "dask-space")) as cluster, \
            distributed.Client(cluster) as client:
        victim = next(iter(client.run(os.getpid).values()))
        import threading

        def kill_when_a_run_is_done():
            deadline = time.monotonic() + DEADLINE_S
            journal = out / "journal.jsonl"
            while not (journal.exists() and journal.read_text().count("\n") >= 1) and time.monotonic() < deadline:
                time.sleep(0.05)
            os.kill(victim, signal.SIGKILL)
        killer = threading.Thread(target=kill_when_a_run_is_done)
        killer.start()
        code = main(["sweep", str(spec), "--out", str(out), "--scheduler", cluster.scheduler_address,
                     *_fmus(fmu_dir)])
        killer.join()
    assert code == 0, capsys.readouterr().err
    rows = read_journal(out / "journal.jsonl")
    failed = [r["error"] for r in rows.values() if "error" in r]
    assert len(rows) == 4 and failed and all(e.startswith("the Dask worker failed: KilledWorker") for e in failed)
    assert len(failed) < 4   # the first run finished before the kill; the other worker's runs went on
