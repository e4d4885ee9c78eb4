"""A run's PNGs drawn beside the run instead of after it: in a process forked before the run, which imports
matplotlib (0.4 s) while the run is simulated and, once given the result, draws half of the PNGs while a
second process forked from it draws the other half (plots.write_plots' shares), then the overview from them,
while this process writes the CSV. Without os.fork (Windows) the PNGs are drawn here, after the run, as before.

    with PlotProcess() as plots:        # forks now: before any FMU is loaded
        result = run(...)
        plots.start(result, out_dir)
        ...                             # the CSV, the summary
        paths = plots.wait()            # the PNGs' paths; a drawing error is raised here

Leaving the block before wait() (an error, Ctrl-C) ends both drawing processes and reaps them before anything
else happens, so nothing writes into out_dir after it; close() does the same inside the block (the command
ends them so before its output folder is cleared). A process that is told nothing (the run failed)
exits when this one closes its end of the pipe or ends, kill -9 too.
"""

from __future__ import annotations

import os
import pickle
import signal
import threading
import time
import traceback
from multiprocessing.connection import Pipe
from pathlib import Path

from fmu_common.errors import ProjectError
from orchestrator.report.plots import overview_title, write_overview, write_plots

_SHARES = 2   # drawing processes: the machines we run on have 2 cores or more; a third adds nothing


class PlotProcess:
    def __init__(self):
        self._pid: int | None = None
        self._conn = None
        self._serial: tuple | None = None
        self._sender: threading.Thread | None = None

    def __enter__(self) -> "PlotProcess":
        if not hasattr(os, "fork"):
            return self
        ours, theirs = Pipe()
        pid = os.fork()
        if pid == 0:   # the drawing process: never returns into the caller's code
            code = 1
            try:
                ours.close()
                os.setpgid(0, 0)   # its own group: killed with its helper at once, not by the terminal's ^C
                signal.signal(signal.SIGINT, signal.SIG_DFL)
                signal.signal(signal.SIGTERM, _end_helpers)
                _serve(theirs)
                code = 0
            finally:
                os._exit(code)   # nothing of the caller's (atexit, buffered output, FMU cleanup) runs here
        theirs.close()
        try:
            os.setpgid(pid, pid)   # as the child does: whichever runs first, _reap's killpg finds the group
        except OSError:
            pass
        self._pid, self._conn = pid, ours
        return self

    def start(self, result, out_dir: Path) -> None:
        """Begin drawing result's PNGs into out_dir."""
        if self._pid is None:
            self._serial = (result, out_dir)
            return
        job = pickle.dumps((result, Path(out_dir)), protocol=pickle.HIGHEST_PROTOCOL)   # an error raises here
        # sent from a thread: until the process has imported matplotlib (a short run) it reads nothing, and
        # this one writes the CSV meanwhile
        self._sender = threading.Thread(target=self._send, args=(job,), daemon=True)
        self._sender.start()

    def _send(self, job: bytes) -> None:
        try:
            self._conn.send_bytes(job)
        except (OSError, ValueError):   # it died, or was killed (the block left): wait() says so, or no one asks
            pass

    def wait(self) -> list[Path]:
        """The paths of the PNGs, once all are written; the drawing's exception, if it failed."""
        if self._pid is None:
            return write_plots(*self._serial)
        try:
            status, value = self._conn.recv()
        except EOFError:
            raise ProjectError(f"the plotting process ended without drawing ({self._reap()})") from None
        self._reap()
        if status == "error":
            raise value
        return value

    def _reap(self) -> str:
        """End the drawing processes (done or not) and reap them; how the first ended. SIGTERM: it kills and
        reaps its helper, then exits (a killed orphan would be reaped by the system only later); SIGKILL to
        both if it has not done so within a second."""
        pid, self._pid = self._pid, None
        os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + 1.0
        while (ended := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
            time.sleep(0.001)
        if ended[0] == 0:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            ended = os.waitpid(pid, 0)
        if self._sender is not None:   # its send fails now, if it had not finished
            self._sender.join()
        self._conn.close()
        return _how(ended[1])

    def close(self) -> None:
        """End the drawing processes and reap them, if they still run (leaving the block does it too)."""
        if self._pid is not None:
            self._reap()

    def __exit__(self, *exc) -> None:
        self.close()


def _how(status: int) -> str:
    if os.WIFSIGNALED(status):
        return f"killed by {signal.Signals(os.WTERMSIG(status)).name}"
    return f"exit status {os.WEXITSTATUS(status)}"


def _serve(conn) -> None:
    try:
        _warm_up()
        failed = None
    except Exception as exc:   # reported once there is something to draw
        failed = exc
    try:
        result, out_dir = pickle.loads(conn.recv_bytes())
    except EOFError:   # the run failed or was interrupted: nothing to draw
        return
    try:
        if failed is not None:
            raise failed
        conn.send(("ok", _draw_in_shares(result, out_dir)))
    except Exception as exc:   # the caller raises it: an OSError as an OSError (a full disk: exit 1)
        conn.send(("error", _picklable(exc)))


def _warm_up() -> None:
    """Import matplotlib and draw a small figure with text, so that the fonts and the PNG writer are
    loaded before the result arrives."""
    import io

    from matplotlib.figure import Figure
    fig = Figure(figsize=(1, 1))
    ax = fig.subplots()
    ax.plot([0.0, 1.0], label="x")
    ax.set_title("x")
    ax.legend()
    fig.savefig(io.BytesIO(), format="png", dpi=20)


_helpers: list[int] = []   # in the drawing process: its helpers' pids


def _end_helpers(signum, frame) -> None:
    """The drawing process's SIGTERM: kill and reap its helpers, then end."""
    for pid in _helpers:
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except OSError:   # it had ended and been reaped just now
            pass
    os._exit(1)


def _draw_in_shares(result, out_dir: Path) -> list[Path]:
    """Shares 1.. in forked helpers, share 0 here, then the overview here; an error of a helper is raised
    here too."""
    helpers = []
    for k in range(1, _SHARES):
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                signal.signal(signal.SIGTERM, signal.SIG_DFL)
                os.close(read)
                try:
                    write_plots(result, out_dir, (k, _SHARES))
                    code = 0
                except Exception as exc:
                    os.write(write, pickle.dumps(_picklable(exc)))
            finally:
                os._exit(code)
        os.close(write)
        helpers.append((pid, read))
        _helpers.append(pid)
    try:
        paths = write_plots(result, out_dir, (0, _SHARES))
        title = overview_title(result)   # while the helpers draw
    finally:
        failures = []
        for pid, read in helpers:
            with os.fdopen(read, "rb") as pipe:
                data = pipe.read()
            _, status = os.waitpid(pid, 0)
            _helpers.remove(pid)
            if status != 0:
                failures.append(pickle.loads(data) if data else
                                RuntimeError(f"a plotting helper process ended without drawing ({_how(status)})"))
    if failures:
        raise failures[0]
    write_overview(result, out_dir, title)   # from the five thesis plots, now that all are written
    return paths


def _picklable(exc: Exception) -> Exception:
    """exc itself if it survives pickling (an OSError keeps its errno and file name), else a RuntimeError
    with its text; the drawing process's traceback as a note either way."""
    try:
        copy = pickle.loads(pickle.dumps(exc))
    except Exception:
        copy = RuntimeError(f"{type(exc).__name__}: {exc}")
    copy.add_note("in the plotting process:\n" + "".join(traceback.format_exception(exc)))
    return copy
