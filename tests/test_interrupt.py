"""SIGINT / SIGTERM during a run: the master stops between two steps, both FMUs are terminated and freed
(their unpacked copies removed), nothing is left in --out, exit 130 / 143 with one line saying where."""

import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DURATION = 20000.0   # s: tens of seconds of wall time, so the signal always arrives mid-run
STOPPED = re.compile(r"^orchestrator: interrupted by (SIG\w+) at t = ([0-9.e+]+) s of 20000 s simulated "
                     r"\(scenario ([\w.-]+)\); nothing written to (\S+)$")


def _start(args, tmp_path: Path) -> tuple[subprocess.Popen, Path, Path]:
    tmp = tmp_path / "tmp"   # the FMUs unpack here: empty again once they are freed
    tmp.mkdir()
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), TMPDIR=str(tmp))
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", *map(str, args), "--out", str(out)],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, out, tmp


def _wait_until_stepping(proc, tmp: Path) -> None:
    """Both FMUs unpacked (so the handlers are in place and the inputs checked); then a moment for the
    instantiation to finish and the loop to start."""
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list(tmp.iterdir())) >= 2:
            time.sleep(0.5)
            return
        time.sleep(0.05)
    pytest.fail(f"the run never started stepping: {proc.communicate()}")


def _interrupt(proc, sig) -> tuple[str, str]:
    proc.send_signal(sig)
    try:
        return proc.communicate(timeout=20)
    finally:
        proc.kill()


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_between_steps_and_leaves_nothing(sig, code, fmu_dir, tmp_path):
    proc, out, tmp = _start(["run", "thesis-depth-60ft", "--duration", DURATION,
                             "--plant", fmu_dir / "SubmarinePlant.fmu",
                             "--controller", fmu_dir / "Controller8080.fmu"], tmp_path)
    _wait_until_stepping(proc, tmp)
    sent = time.monotonic()
    stdout, stderr = _interrupt(proc, sig)
    took = time.monotonic() - sent
    assert proc.returncode == code, stderr
    assert took < 1.0, f"{took:.2f} s from the signal to the end"   # FMUs freed, process gone
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    m = STOPPED.match(lines[0])
    assert m, lines[0]
    name, t, scenario, where = m.groups()
    assert name == sig.name and scenario == "thesis-depth-60ft" and where == str(out)
    assert 0.0 <= float(t) < DURATION and float(t) % 0.5 == 0.0   # a communication point
    assert not out.exists() or list(out.iterdir()) == []        # no CSV, no temporary, no staging folder
    assert list(tmp.iterdir()) == []                             # both FMUs freed, unpacked copies removed


def test_a_signal_stops_compare_and_names_the_scenario(fmu_dir, tmp_path):
    long = tmp_path / "long-run.toml"
    long.write_text(f"[scenario]\nduration_s = {DURATION}\nsample_period_s = 0.5\n")
    proc, out, tmp = _start(["compare", long, "thesis-depth-60ft-slow-planes",
                             "--plant", fmu_dir / "SubmarinePlant.fmu",
                             "--controller", fmu_dir / "Controller8080.fmu"], tmp_path)
    _wait_until_stepping(proc, tmp)
    stdout, stderr = _interrupt(proc, signal.SIGINT)
    assert proc.returncode == 130, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and STOPPED.match(lines[0]), stderr
    assert STOPPED.match(lines[0]).group(3) == "long-run"
    assert not out.exists() or list(out.iterdir()) == []
    assert list(tmp.iterdir()) == []


def _fmu_with_a_long_model_description(plant_fmu: Path, tmp_path: Path) -> Path:
    """The plant FMU with 100,000 more (local) variables: a legal FMU whose model description takes seconds
    to read, most of it in Python (where a signal is handled at once), the XML parse and schema check in C
    (about 0.3 s each here)."""
    big = tmp_path / "BigPlant.fmu"
    pad = "".join(f'<ScalarVariable name="pad{i}" valueReference="{100000 + i}" causality="local" '
                  f'variability="continuous"><Real/></ScalarVariable>' for i in range(100_000))
    with zipfile.ZipFile(plant_fmu) as zin, zipfile.ZipFile(big, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                data = data.replace(b"</ModelVariables>", pad.encode() + b"</ModelVariables>")
            zout.writestr(info.filename, data)
    return big


def _wait_until_reading(proc, path: Path) -> None:
    """Until the process has `path` open (it is reading that FMU's archive)."""
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            links = [os.readlink(f"/proc/{proc.pid}/fd/{fd}") for fd in os.listdir(f"/proc/{proc.pid}/fd")]
        except OSError:   # an fd closed while we looked
            links = []
        if str(path) in links:
            return
        time.sleep(0.005)
    pytest.fail(f"the command never read {path}: {proc.communicate()}")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_the_inputs_are_read_ends_the_command_within_a_second(sig, code, plant_fmu, fmu_dir,
                                                                            tmp_path):
    big = _fmu_with_a_long_model_description(plant_fmu, tmp_path)
    proc, out, tmp = _start(["run", "thesis-depth-60ft", "--plant", big,
                             "--controller", fmu_dir / "Controller8080.fmu"], tmp_path)
    _wait_until_reading(proc, big)
    sent = time.monotonic()
    stdout, stderr = _interrupt(proc, sig)
    took = time.monotonic() - sent
    assert proc.returncode == code, stderr
    assert stderr == (f"orchestrator: interrupted by {sig.name} while reading and checking the inputs; nothing "
                      f"written to {out}\n")
    assert stdout == "" and not out.exists() and list(tmp.iterdir()) == []
    assert took < 1.0, f"{took:.2f} s from the signal to the end"


def test_a_signal_while_the_plots_are_drawn_ends_the_command_within_a_second(fmu_dir, tmp_path):
    """The plots take seconds (matplotlib, six figures); the CSV is staged first, so once it is there the
    command is drawing."""
    proc, out, tmp = _start(["run", "thesis-depth-60ft", "--plant", fmu_dir / "SubmarinePlant.fmu",
                             "--controller", fmu_dir / "Controller8080.fmu"], tmp_path)
    deadline = time.monotonic() + 60
    while not list(out.glob(".staging-*/thesis-depth-60ft.csv")) and proc.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.005)
    sent = time.monotonic()
    stdout, stderr = _interrupt(proc, signal.SIGINT)
    took = time.monotonic() - sent
    assert proc.returncode == 130, stderr
    assert stderr == ("orchestrator: interrupted by SIGINT while writing the outputs of thesis-depth-60ft (its "
                      f"run had finished); nothing written to {out}\n")
    assert stdout == "" and not out.exists() and list(tmp.iterdir()) == []
    assert took < 1.0, f"{took:.2f} s from the signal to the end"
