"""The orchestrator exits cleanly after a long run (not "corrupted double-linked list", exit 134).

pythonfmu 0.7.0 wrote into a freed heap block at exit (see orchestrator.fmu_instance.release_pythonfmu_state).
Whether that write aborts the process depends on the heap layout, which changes with ASLR and with the
length of the --out path, so the long no-plot run is repeated in fresh processes with output paths of
different lengths. glibc's MALLOC_CHECK_=3 (with libc_malloc_debug preloaded), MALLOC_PERTURB_ and the tcache
tunables were tried and do not make the abort deterministic (the freed block is usually merged with a free
neighbour), so the repeated run can miss it; the valgrind test below sees the bad access on every run.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# (plant FMU fixture, connection-map fixture or None): each plant is run next to Controller8080.
PAIRINGS = [
    ("plant_fmu", None),
    ("foreign_plant_fmu", "foreign_plant_map"),   # a partner plant with other names, through its map
]
RUNS = 20
PARALLEL = 2   # the machine's cores; each run is one single-threaded process


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def _command(plant: Path, controller: Path, cmap: Path | None, out: Path, duration: float) -> list[str]:
    command = [sys.executable, "-m", "orchestrator", "run", "thesis-depth-60ft", "--duration", str(duration),
               "--no-plots", "--plant", str(plant), "--controller", str(controller), "--out", str(out)]
    return command + (["--map", str(cmap)] if cmap else [])


def test_long_no_plot_runs_exit_cleanly(request, fmu_dir, tmp_path):
    controller = fmu_dir / "Controller8080.fmu"
    jobs = []
    for plant_fixture, map_fixture in PAIRINGS:
        plant = request.getfixturevalue(plant_fixture)
        cmap = request.getfixturevalue(map_fixture) if map_fixture else None
        for i in range(RUNS):
            out = tmp_path / plant_fixture / ("d" * (1 + 3 * i))   # paths of 20 different lengths
            jobs.append((plant_fixture, out, _command(plant, controller, cmap, out, 4000)))

    failures = []
    for start in range(0, len(jobs), PARALLEL):
        batch = [(name, out, subprocess.Popen(command, cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL,
                                              stderr=subprocess.PIPE, text=True))
                 for name, out, command in jobs[start:start + PARALLEL]]
        for name, out, process in batch:
            _, stderr = process.communicate(timeout=600)
            if process.returncode != 0 or not (out / "thesis-depth-60ft.csv").is_file():
                failures.append(f"{name}, --out of {len(str(out))} characters: exit {process.returncode}\n"
                                f"{stderr[-2000:]}")
    assert not failures, f"{len(failures)} of {len(jobs)} runs failed:\n" + "\n".join(failures)


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_no_freed_heap_memory_touched_under_valgrind(fmu_dir, plant_fmu, tmp_path):
    """A short run under memcheck: no read, write or free of an already freed heap block, up to exit."""
    log = tmp_path / "memcheck.log"
    env = _env() | {"PYTHONMALLOC": "malloc"}   # Python's objects on the C heap, so memcheck sees them too
    command = ["valgrind", "--error-limit=no", f"--log-file={log}"] + _command(
        plant_fmu, fmu_dir / "Controller8080.fmu", None, tmp_path / "out", 1)
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    # memcheck's reports are blocks separated by a bare "==pid== " line; the ones about freed memory say so
    blocks = log.read_text().split("== \n")
    freed = [b for b in blocks if "Invalid" in b and "free'd" in b]
    assert not freed, "memcheck saw freed heap memory used:\n" + "\n".join(freed)
