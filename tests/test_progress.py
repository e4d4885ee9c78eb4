"""Long runs say where they are: a progress line on stderr when it is a terminal (a real pseudo-terminal here)
and the run has taken more than a few seconds; nothing on a pipe."""

import io
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.progress import SHOW_AFTER, Progress, duration, simulated

ROOT = Path(__file__).resolve().parent.parent
LINE = re.compile(r"\r(thesis-depth-60ft): (\d+) s of 86400 s simulated, (\d+)x real time, "
                  r"(\d+ h \d\d min|\d+ min \d\d s|\d+ s) left\x1b\[K")


def _read_available(fd: int, timeout: float) -> bytes:
    ready, _, _ = select.select([fd], [], [], timeout)
    if not ready:
        return b""
    try:
        return os.read(fd, 65536)
    except OSError:   # the other side closed (EIO on Linux)
        return b""


def test_the_line_is_written_to_a_terminal_only_and_wiped_at_the_end():
    piped = io.StringIO()
    with Progress(simulated("run", 100.0), piped, show_after=0.0) as progress:
        progress.update(50.0)
    assert piped.getvalue() == ""

    master, slave = pty.openpty()
    with os.fdopen(slave, "w") as terminal:
        with Progress(simulated("run", 100.0), terminal, show_after=0.0) as progress:
            progress.update(50.0)
            progress.update(60.0)   # within EVERY of the first: not written
    written = b""
    while chunk := _read_available(master, 5.0):   # until the closed terminal has nothing more
        written += chunk
    os.close(master)
    written = written.decode()
    assert re.fullmatch(r"\rrun: 50 s of 100 s simulated, \d+x real time, (\d+ s|\d+ min \d\d s|\d+ h \d\d min|\?) "
                        r"left\x1b\[K\r\x1b\[K", written), repr(written)


@pytest.mark.parametrize("seconds, text", [(12.4, "12 s"), (200, "3 min 20 s"), (3900, "1 h 05 min"),
                                           (float("inf"), "?")])
def test_time_left_reads_as_hours_minutes_seconds(seconds, text):
    assert duration(seconds) == text


def _start(tmp_path: Path, fmu_dir: Path, stderr) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "orchestrator", "run", "thesis-depth-60ft", "--duration",
                             "86400", "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
                             "--controller", str(fmu_dir / "Controller8080.fmu"), "--out", str(tmp_path / "out")],
                            cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)), stdout=subprocess.PIPE,
                            stderr=stderr)


def test_a_long_run_on_a_terminal_shows_where_it_is_and_wipes_the_line_when_stopped(fmu_dir, tmp_path):
    master, slave = pty.openpty()
    proc = _start(tmp_path, fmu_dir, slave)
    os.close(slave)
    try:
        screen = b""
        deadline = time.monotonic() + 60
        while not LINE.search(screen.decode(errors="replace")) and time.monotonic() < deadline:
            screen += _read_available(master, 1.0)
        first = LINE.search(screen.decode())
        assert first, repr(screen)
        t, factor = int(first.group(2)), int(first.group(3))
        assert 0 < t < 86400 and factor > 0
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 130
        while chunk := _read_available(master, 1.0):
            screen += chunk
    finally:
        proc.kill()
        os.close(master)
    tail = screen.decode().rsplit("\x1b[K", 1)[1]   # after the wiped line: the interrupt message
    assert tail.startswith("orchestrator: interrupted by SIGINT at t = "), repr(screen[-300:])
    assert "\r" not in tail.rstrip("\r\n")


def test_a_long_run_with_stderr_on_a_pipe_prints_no_progress(fmu_dir, tmp_path):
    proc = _start(tmp_path, fmu_dir, subprocess.PIPE)
    try:
        time.sleep(SHOW_AFTER + 3.0)   # past the time a terminal would have got its first line
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 130
    lines = stderr.decode().splitlines()
    assert len(lines) == 1 and lines[0].startswith("orchestrator: interrupted by SIGINT "), stderr
