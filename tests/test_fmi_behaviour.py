"""Outside the happy path, through the real built FMUs (docs/fmi-behaviour.md): a configuration that cannot
run fails in fmpy, our master and libcosim with the FMU's own message; bad step sizes and absurd inputs
are refused naming what is wrong; after a fatal status the host survives every later call."""

from __future__ import annotations

import contextlib
import csv
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from controller_fmu.variables import CONTROLLER_VARIABLES
from fmu_common.variables import Causality, Kind
from orchestrator.fmu_instance import FmuCallError, FmuInstance
from plant_fmu.variables import PLANT_VARIABLES

ROOT = Path(__file__).resolve().parent.parent


def _fmpy(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


@contextlib.contextmanager
def _deadline(seconds: int):
    """Interrupt a call that would run for days (an unbounded doStep) instead of hanging the suite."""
    def expire(*_):
        raise TimeoutError(f"still running after {seconds} s")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _real_inputs(table):
    return [v for v in table if v.causality is Causality.INPUT and v.kind is Kind.REAL]


# --- 1. a configuration that cannot run -----------------------------------------------------------------
@pytest.mark.parametrize("fmu, start_values, said", [
    ("SubmarinePlant", ["initial_depth", "nan"],
     "doStep at t = 0 s refused: start value refused: parameter 'initial_depth' must be finite, got nan"),
    ("SubmarinePlant", ["vehicle", "nosuch"],
     "doStep at t = 0 s refused: initialisation failed: vehicle 'nosuch': no bundled vehicle of that name"),
    ("Controller8080", ["sample_period", "0.1"],
     "doStep at t = 0 s: communication step 0.5 s differs from sample_period 0.1 s"),
    ("Controller8080", ["firmware", "{rom}"],
     "doStep at t = 0 s refused: initialisation failed: parameter 'firmware' = '{rom}': the ROM did not "
     "reach its idle HLT after reset"),
], ids=["plant-nan-depth", "plant-no-vehicle", "controller-sample-period", "controller-bad-rom"])
def test_fmpy_simulate_fails_with_the_fmus_message(fmu_dir, tmp_path, fmu, start_values, said):
    rom = tmp_path / "nops.bin"
    rom.write_bytes(bytes(256))                 # NOPs: reset never reaches EI / HLT
    start_values = [v.format(rom=rom) for v in start_values]
    out = tmp_path / "out.csv"
    done = _fmpy(str(fmu_dir / f"{fmu}.fmu"), "--start-values", *start_values, "--output-file", str(out),
                 cwd=tmp_path)
    assert done.returncode == 1                 # fmpy's exit on fmi2Fatal (a crash would be negative)
    assert f"{fmu} '{fmu}': error: {said.format(rom=rom)}" in done.stderr
    assert "fmi2DoStep failed with status 4 (fatal)" in done.stderr
    assert not out.exists()                     # no two-row CSV that looks like a result


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_fmpy_exiting_after_a_fatal_status_releases_the_pythonfmu_guard_once(fmu_dir, tmp_path):
    """fmpy exits after fmi2Fatal without freeing the instance, the pythonfmu library still loaded: its
    interpreter guard used to be released twice at exit (valgrind: an invalid read in
    finalizePythonInterpreter on every such run; now and then glibc's abort, "corrupted double-linked list",
    exit -6). fmu_common.slave_base releases it once when the Python host's interpreter ends."""
    rom = tmp_path / "nops.bin"
    rom.write_bytes(bytes(256))
    done = subprocess.run(["valgrind", "--error-limit=no", sys.executable, "-m", "fmpy.cli", "simulate",
                           str(fmu_dir / "Controller8080.fmu"), "--start-values", "firmware", str(rom),
                           "--output-file", str(tmp_path / "out.csv")], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600, env={**os.environ, "PYTHONMALLOC": "malloc"})
    assert done.returncode == 1, done.stderr[-3000:]
    assert "ERROR SUMMARY" in done.stderr      # valgrind ran to the process's end
    assert "finalizePythonInterpreter" not in done.stderr, done.stderr[-3000:]


def test_our_master_fails_with_the_fmus_message_and_exit_1(fmu_dir, tmp_path):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(textwrap.dedent("""
        [scenario]
        name = "bad-boat"
        description = "a vehicle that does not exist"
        duration_s = 5.0
        sample_period_s = 0.5
        [plant]
        vehicle = "no-such-boat"
        """))
    done = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(scenario),
                           "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
                           "--controller", str(fmu_dir / "Controller8080.fmu"), "--out", str(tmp_path / "o"),
                           "--no-plots"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert re.search(r"orchestrator: error: plant: doStep at t = 0 s failed \(.*fatal.*\): .*vehicle "
                     r"'no-such-boat': no bundled vehicle", done.stderr)
    assert not (tmp_path / "o" / "bad-boat.csv").exists()


def test_libcosim_stops_with_the_fmus_message_and_does_not_abort(fmu_dir, tmp_path):
    # libcosim aborts its process on fmi2Fatal from exitInitializationMode: run it in a child process
    script = textwrap.dedent(f"""
        import dataclasses
        from pathlib import Path
        from orchestrator.libcosim_runner import LibcosimError, run_libcosim
        from orchestrator.scenario import load_scenario
        sc = load_scenario("thesis-depth-60ft", duration=5.0)
        sc = dataclasses.replace(sc, plant_parameters={{"vehicle": "nosuch"}})
        try:
            run_libcosim(sc, Path({str(fmu_dir / "SubmarinePlant.fmu")!r}),
                         Path({str(fmu_dir / "Controller8080.fmu")!r}), {{"plant": ["depth"]}})
        except LibcosimError as exc:
            print("refused:", exc)
        """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "refused: libcosim: a step from t = 0 s failed" in done.stdout
    assert "vehicle 'nosuch': no bundled vehicle" in done.stderr


def test_after_a_fatal_status_every_later_call_and_the_process_end_are_safe(fmu_dir, tmp_path):
    # pythonfmu 0.7 releases the instance and its log queue once too often after an exception; the FMU pins
    # one reference per raise (fmu_common.slave_base). Without that, the garbage collector crashes the
    # process right after the fatal (measured: segmentation fault), or the counts below go negative.
    script = textwrap.dedent(f"""
        import gc, sys
        from orchestrator.fmu_instance import FmuCallError, FmuInstance

        def slack():
            # references Python cannot see, per live plant instance and its log queue (the call's own: 1)
            gc.collect()
            return [sys.getrefcount(x) - len(gc.get_referrers(x)) for o in gc.get_objects()
                    if type(o).__name__ == "SubmarinePlant" for x in (o, o.log_queue)]

        for k in range(3):
            with FmuInstance({str(fmu_dir / "SubmarinePlant.fmu")!r}, f"plant{{k}}") as plant:
                plant.initialize(parameters={{"vehicle": "nosuch"}})
                try:
                    plant.do_step(0.0, 0.5)
                except FmuCallError as exc:
                    assert "status 4 (fatal)" in str(exc), exc
                assert min(slack()) >= 1
                assert plant.get("depth") == 30.48
                try:
                    plant.do_step(0.0, 0.5)          # the host ignores the fatal: a discard, no second raise
                except FmuCallError as exc:
                    assert "status 2 (discard)" in str(exc), exc
            assert min(slack()) >= 1, slack()        # after fmi2FreeInstance's second release
        with FmuInstance({str(fmu_dir / "SubmarinePlant.fmu")!r}) as plant:
            plant.initialize()
            plant.do_step(0.0, 0.5)
        print("survived")
        """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "survived"


def test_a_refusal_mid_run_ends_fmpys_run_early_with_the_message(plant_fmu, tmp_path):
    # after a good step a refusal is fmi2Discard: fmpy keeps the rows so far (and exits 0); the reason
    # is on standard error
    inputs = tmp_path / "in.csv"
    inputs.write_text('"time","command_speed"\n0,7.72\n9.9,7.72\n10,1e10\n20,1e10\n')
    out = tmp_path / "out.csv"
    done = _fmpy(str(plant_fmu), "--input-file", str(inputs), "--stop-time", "20", "--output-file", str(out),
                 cwd=tmp_path)
    assert done.returncode == 0
    assert "doStep at t = 10 s refused: input 'command_speed' = 10000000000.0 m/s is above its maximum 30.0 m/s" \
        in done.stderr
    rows = list(csv.reader(out.read_text().splitlines()))
    assert float(rows[-1][0]) == pytest.approx(10.0)


@pytest.mark.parametrize("call, said", [
    (lambda f: f.setReal([999], [1.0]), "setReal: no Real variable has value reference 999"),
    (lambda f: f.setInteger([0], [1]), "setInteger: no Integer variable has value reference 0"),
    (lambda f: f.setFMUState(f.deserializeFMUState(b"not a state")),
     "setFMUstate: not a state of this FMU (undecodable state bytes (JSONDecodeError))"),
], ids=["unknown-reference", "wrong-type", "garbage-state"])
def test_a_host_mistake_is_fatal_with_a_message(fmu_dir, call, said):
    with FmuInstance(fmu_dir / "Controller8080.fmu") as ctl:
        ctl.initialize()
        with pytest.raises(FmuCallError, match=r"status 4 \(fatal\)"):
            ctl._call("host mistake", lambda: call(ctl._fmu))
        assert said in ctl.errors()


# --- 2. step sizes ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("h, said", [
    (-0.5, "communication step -0.5 s must be finite and positive"),
    (0.0, "communication step 0.0 s must be finite and positive"),
    (math.nan, "communication step nan s must be finite and positive"),
    (math.inf, "communication step inf s must be finite and positive"),
    (1e9, "communication step 1000000000.0 s is longer than the plant's maximum 3600 s"),
])
def test_plant_refuses_a_step_it_cannot_take_even_mid_run(plant_fmu, h, said):
    with FmuInstance(plant_fmu) as plant:
        plant.initialize()
        plant.set("stern_plane_order", 0.1)
        plant.do_step(0.0, 0.5)
        depth = plant.get("depth")
        start = time.perf_counter()
        with pytest.raises(FmuCallError, match=r"doStep at t = 0\.5 s failed .*fatal.*: doStep at t = 0\.5 s: "
                                               + re.escape(said)), _deadline(20):
            plant.do_step(0.5, h)
        assert time.perf_counter() - start < 1.0
        assert plant.get("depth") == depth      # nothing was integrated


def test_plant_bounds_the_work_of_one_step(plant_fmu):
    with FmuInstance(plant_fmu) as plant:
        plant.initialize(parameters={"integration_step": 1e-5})
        start = time.perf_counter()
        with pytest.raises(FmuCallError, match=r"fatal.*communication step 1\.5 s needs 150000 RK4 substeps "
                                               r"of integration_step = 1e-05 s, more than the 100000"):
            plant.do_step(0.0, 1.5)
        assert time.perf_counter() - start < 1.0   # refused before any work (150 000 substeps: about 7 s)


@pytest.mark.parametrize("h", [-0.5, 0.0, math.nan])
def test_controller_refuses_a_non_positive_or_nan_step(fmu_dir, h):
    with FmuInstance(fmu_dir / "Controller8080.fmu") as ctl:
        ctl.initialize()
        ctl.do_step(0.0, 0.5)
        with pytest.raises(FmuCallError, match=r"fatal.*communication step " + re.escape(repr(h))
                                               + r" s must be finite and positive"):
            ctl.do_step(0.5, h)


# --- 3. absurd inputs ------------------------------------------------------------------------------------
@pytest.mark.parametrize("fmu, table", [("SubmarinePlant", PLANT_VARIABLES),
                                        ("Controller8080", CONTROLLER_VARIABLES)])
def test_every_real_input_refuses_huge_values_naming_it(fmu_dir, fmu, table):
    with FmuInstance(fmu_dir / f"{fmu}.fmu") as f:
        f.initialize()
        f.do_step(0.0, 0.5)
        t = 0.5
        for var in _real_inputs(table):
            for value in (1e308, -1e308):
                f.set(var.name, value)
                assert f.get(var.name) == var.start            # the bad value never got in
                with pytest.raises(FmuCallError, match=rf"discard.*doStep at t = {t:g} s refused: input "
                                                       rf"'{var.name}' = {re.escape(repr(value))} .*(below|above) its"):
                    f.do_step(t, 0.5)
                f.set(var.name, var.start)
                f.do_step(t, 0.5)                              # a good value again: it steps on
                t += 0.5


def test_controller_input_beyond_the_ad_range_still_saturates(fmu_dir):
    # a real A/D clips: 1000 m is beyond the depth word's +-832 m, but not refused
    with FmuInstance(fmu_dir / "Controller8080.fmu") as ctl:
        ctl.initialize()
        ctl.set("depth", 1000.0)
        ctl.do_step(0.0, 0.5)
        assert ctl.get("adc_depth") == 0xFFFF
        ctl.set("depth", 1e6)                                  # beyond 1000 x the range: refused
        with pytest.raises(FmuCallError, match=r"input 'depth' = 1000000\.0 m is above its maximum"):
            ctl.do_step(0.5, 0.5)


# --- 5. the README's fmpy commands -----------------------------------------------------------------------
def test_readme_fmpy_commands_write_a_result(fmu_dir, tmp_path, request):
    readme = (ROOT / "README.md").read_text()
    commands = re.findall(r"`(fmpy simulate fmus/[^`]+)`", readme)
    assert len(commands) >= 2
    for command in commands:
        words = command.split()
        assert "--output-file" in words or "--show-plot" in words, command
        if "--output-file" not in words:
            continue
        if "fmus/native/" in command:
            # compiled into fmu_dir/native on demand
            request.getfixturevalue("native_plant_fmu" if "SubmarinePlant" in command else "native_fmu")
        words = [str(fmu_dir / w[len("fmus/"):]) if w.startswith("fmus/") else w for w in words[2:]]
        done = _fmpy(*words, cwd=tmp_path)
        assert done.returncode == 0, command
        out = tmp_path / command.split("--output-file")[1].split()[0]
        rows = out.read_text().splitlines()
        assert len(rows) > 100, command
