"""The master's coupling loop in C (orchestrator/native/coupling.c): Stepper's steps without Python between them.

With both FMUs native, most of the master's own cost per step was ctypes' per call (six transfers and two
doSteps a step, ~0.9 us each); the C loop makes the same calls in the same order through the same C
functions, so a run gives the same bits. run_instances drives it segment by segment (master.py):
CouplingLoop(stepper, records).run(n0, n1) steps n0 .. n1 - 1, or fewer when SEGMENT_BUDGET of wall time
has gone by, and returns the communication point reached.

The library is compiled once per source (the file name carries the hash of the source and the flags) with
the system C compiler ($CC, else gcc, cc or clang: fmu_common.build.platforms) into build/coupling/ (or the
user's cache folder where the tree is read-only), written under a temporary name and renamed, so a parallel
process never loads half a library. `python build.py` compiles it; a run compiles it on first use. Without a
compiler, or where it does not load, the master runs the Python loop (`unavailable()` says why), and
ORCHESTRATOR_LOOP=python (or run(..., loop="python")) chooses the Python loop to compare; Result.loop says
which loop ran.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import threading
from pathlib import Path

from fmu_common.errors import InputError, ProjectError

SOURCE = Path(__file__).resolve().parent / "native" / "coupling.c"
# -ffp-contract=off: t_n = n * h and t_n + h rounded as Python rounds them, never fused
FLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra")
LOOP_VARIABLE = "ORCHESTRATOR_LOOP"   # "python": the Python loop; "c" or unset: the C loop where it loads
LOOPS = ("auto", "c", "python")
SEGMENT_BUDGET = 0.05   # s of wall time a segment may take: should_stop is heard within this (and a step)

_ROOT = Path(__file__).resolve().parent.parent

# coupling.c's kinds: the ctypes type of a value buffer -> its number there
_FLOAT = {"d": 0, "f": 1}
_BOOL = 2
_INTEGER = {(1, True): 3, (1, False): 4, (2, True): 5, (2, False): 6, (4, True): 7, (4, False): 8,
            (8, True): 9, (8, False): 10}
_INTEGER_CODES = "bBhHiIlLqQ"
_CALL_KINDS = ("set", "doStep", "get")


class _Call(ctypes.Structure):
    _fields_ = [("function", ctypes.c_void_p), ("component", ctypes.c_void_p), ("vrs", ctypes.c_void_p),
                ("n", ctypes.c_size_t), ("values", ctypes.c_void_p)]


class _Copy(ctypes.Structure):
    _fields_ = [("to", ctypes.c_void_p), ("frm", ctypes.c_void_p), ("to_kind", ctypes.c_int32),
                ("from_kind", ctypes.c_int32)]


class _SideArgs(ctypes.Structure):
    _fields_ = [("fmi3", ctypes.c_int32), ("n_copies", ctypes.c_int32), ("n_sets", ctypes.c_int32),
                ("n_gets", ctypes.c_int32), ("do_step", ctypes.c_void_p), ("component", ctypes.c_void_p),
                ("copies", ctypes.POINTER(_Copy)), ("sets", ctypes.POINTER(_Call)),
                ("gets", ctypes.POINTER(_Call)), ("busy", ctypes.c_double), ("time", ctypes.c_double)]


class _Coupling(ctypes.Structure):
    _fields_ = [("ctrl", _SideArgs), ("plant", _SideArgs), ("jacobi", ctypes.c_int32), ("h", ctypes.c_double),
                ("budget", ctypes.c_double), ("block", ctypes.c_void_p), ("row_bytes", ctypes.c_size_t),
                ("records", ctypes.c_void_p), ("io", ctypes.c_double), ("failed_step", ctypes.c_int64),
                ("failed_side", ctypes.c_int32), ("failed_call", ctypes.c_int32),
                ("failed_index", ctypes.c_int32), ("failed_status", ctypes.c_int32)]


def library_path() -> Path:
    """Where the library of this source and these flags is (or goes)."""
    digest = hashlib.sha256(SOURCE.read_bytes() + "\0".join(FLAGS).encode()).hexdigest()[:16]
    name = f"coupling-{digest}.so"
    folder = _ROOT / "build" / "coupling"
    if (folder / name).is_file() or os.access(folder if folder.is_dir() else _ROOT, os.W_OK):
        return folder / name
    from fmu_common.build.platforms import cache_dir   # an installed package: the user's cache
    return cache_dir() / "coupling" / name


def build() -> Path:
    """The compiled library (compiled now if it is not there yet); ProjectError saying why if it cannot be
    built (no compiler found, or the compiler's output)."""
    path = library_path()
    if path.is_file():
        return path
    from fmu_common.build.native import NativeSkipped   # their imports take a third of a second: only here
    from fmu_common.build.platforms import host_target
    from fmu_common.files import atomic_write
    try:
        compiler = host_target().c_compiler()
    except NativeSkipped as exc:
        raise ProjectError(str(exc)) from None

    def compile_to(tmp: Path) -> None:
        done = subprocess.run([*compiler.split(), *FLAGS, str(SOURCE), "-o", str(tmp)], capture_output=True,
                              text=True, timeout=120)
        if done.returncode != 0 or done.stderr.strip():
            raise ProjectError(f"{SOURCE.name}: {compiler} {' '.join(FLAGS)} failed or warned:\n"
                               f"{done.stderr.strip()}")
    return atomic_write(path, compile_to)


_LOCK = threading.Lock()
_LOADED: dict[str, object] = {}   # "run": coupling_run, or "why": the reason it is unavailable


def _function():
    """coupling_run of the loaded library, or None (the reason kept for unavailable())."""
    with _LOCK:
        if not _LOADED:
            try:
                run = ctypes.CDLL(str(build())).coupling_run   # CDLL: the GIL is released while it runs
                run.argtypes = [ctypes.POINTER(_Coupling), ctypes.c_int64, ctypes.c_int64]
                run.restype = ctypes.c_int64
                _LOADED["run"] = run
            except (ProjectError, OSError, subprocess.SubprocessError, AttributeError) as exc:
                _LOADED["why"] = f"the C coupling loop is unavailable: {exc}"
        return _LOADED.get("run")


def unavailable() -> str | None:
    """Why the C loop cannot run here, or None."""
    return None if _function() is not None else str(_LOADED["why"])


def choose(loop: str = "auto") -> str:
    """The loop a run takes: "c" or "python". `loop` "auto" (the default): $ORCHESTRATOR_LOOP, else the C
    loop where it loads; "c" demands it (ProjectError naming why it cannot run), "python" the Python loop."""
    if loop not in LOOPS:
        raise InputError(f"loop {loop!r}: use one of {', '.join(LOOPS)}")
    if loop == "auto":
        wanted = os.environ.get(LOOP_VARIABLE, "c").strip().lower() or "c"
        if wanted not in ("c", "python"):
            raise InputError(f"${LOOP_VARIABLE}={os.environ[LOOP_VARIABLE]!r}: use c or python")
        if wanted == "python":
            return "python"
        return "c" if _function() is not None else "python"
    if loop == "c" and _function() is None:
        raise ProjectError(unavailable())
    return loop


def _kind(ctype: type) -> int | None:
    code = ctype._type_
    if code in _FLOAT:
        return _FLOAT[code]
    if code == "?":
        return _BOOL
    if code in _INTEGER_CODES:
        return _INTEGER[(ctypes.sizeof(ctype), code.islower())]
    return None


def _copied_in_c(a: int, b: int) -> bool:
    """Whether ctypes' `to[j] = frm[i]` between these kinds is one coupling.c makes: Real to Real, Integer or
    Boolean to Integer or Boolean (the maps connect nothing else: connections.resolve)."""
    return (a in _FLOAT.values()) == (b in _FLOAT.values())


def copy_row(to: ctypes.Array, j: int, frm: ctypes.Array, i: int) -> tuple | None:
    """coupling.c's element_copy of `to[j] = frm[i]` (addresses and kinds), or None if it makes no such copy."""
    to_kind, from_kind = _kind(type(to)._type_), _kind(type(frm)._type_)
    if to_kind is None or from_kind is None or not _copied_in_c(to_kind, from_kind):
        return None
    return (ctypes.addressof(to) + j * ctypes.sizeof(type(to)._type_),
            ctypes.addressof(frm) + i * ctypes.sizeof(type(frm)._type_), to_kind, from_kind)


class Unsupported(ProjectError):
    """The C loop does not make one of this run's copies: the Python loop runs it."""


def loop_for(stepper, records, loop: str = "auto") -> "CouplingLoop | None":
    """The C loop for this run of `stepper` (records: run_instances' rows), or None for the Python loop;
    `loop` as choose() takes it ("c": ProjectError rather than None)."""
    if choose(loop) == "python":
        return None
    try:
        return CouplingLoop(stepper, records)
    except Unsupported:
        if loop == "c":
            raise
        return None


class CouplingLoop:
    """One run's arguments of coupling_run, made once from a Stepper (its sides' Transfers, copies and
    doSteps, its output block and ordering) and the run's records (rows of stepper.outputs.view())."""

    def __init__(self, stepper, records):
        """ProjectError if the C loop cannot run this pair (unavailable(), or a copy it does not make)."""
        self._run = _function()
        if self._run is None:
            raise ProjectError(unavailable())
        self._stepper = stepper
        self._sides = (stepper.sides["controller"], stepper.sides["plant"])
        self._keep = []   # the ctypes arrays the structure points into
        c = self._args = _Coupling()
        for args, side in zip((c.ctrl, c.plant), self._sides):
            self._fill(args, side)
        c.jacobi = stepper.ordering.value == "jacobi"
        c.h = stepper.h
        c.budget = SEGMENT_BUDGET
        view = stepper.outputs.view()
        c.block = view.ctypes.data
        c.row_bytes = len(view)
        if records.shape[1] != len(view) or not records.flags.c_contiguous:
            raise ProjectError("the records are not rows of the output block")
        c.records = records.ctypes.data
        self._records = records

    def _fill(self, args: _SideArgs, side) -> None:
        # a stand-in with an FmuInstance's interface in Python (benchmarks/plane_chatter.py's float64
        # controller: its Transfers call Python functions) has no C functions to call
        transfers = [t for t in (side.inputs, side.outputs) if t is not None]
        if not hasattr(side.fmu, "native_step") or not all(t.calls_c() for t in transfers):
            raise Unsupported(f"{side.role}: {type(side.fmu).__name__} is not an FMU whose C functions the C "
                              f"loop can call")
        do_step, component, fmi3 = side.fmu.native_step()
        args.fmi3, args.do_step, args.component = fmi3, do_step, component
        copies = [copy_row(*copy) for copy in side.copies]
        if None in copies:
            raise Unsupported(f"{side.role}: a copy of its inputs is not one the C loop makes")
        args.copies, args.n_copies = self._array(_Copy, copies)
        sets = side.inputs.native_calls() if side.inputs is not None else []
        args.sets, args.n_sets = self._array(_Call, sets)
        args.gets, args.n_gets = self._array(_Call, side.outputs.native_calls())

    def _array(self, struct: type, rows: list[tuple]) -> tuple:
        array = (struct * max(1, len(rows)))(*(struct(*row) for row in rows))
        self._keep.append(array)
        return ctypes.cast(array, ctypes.POINTER(struct)), len(rows)

    def run(self, n0: int, n1: int) -> int:
        """Steps n0 .. n1 - 1 (fewer once SEGMENT_BUDGET has gone by), each recorded in row n + 1: the
        communication point reached. The Stepper's n, each FMU's time, busy and the io time follow as
        Stepper.step leaves them; a failed call raises the FmuCallError Stepper.step would."""
        c, stepper = self._args, self._stepper
        for args, side in zip((c.ctrl, c.plant), self._sides):
            args.time = side.fmu.time
        reached = self._run(ctypes.byref(c), n0, n1)
        for args, side in zip((c.ctrl, c.plant), self._sides):
            side.fmu.time = args.time
            side.busy += args.busy
            args.busy = 0.0
        stepper.io_time += c.io
        c.io = 0.0
        if reached < 0:
            stepper.n = c.failed_step
            side = self._sides[c.failed_side]
            kind = _CALL_KINDS[c.failed_call]
            if kind == "doStep":
                raise side.fmu.step_failed(c.failed_step * stepper.h, c.failed_status)
            transfer = side.inputs if kind == "set" else side.outputs
            raise transfer.failure(c.failed_index, c.failed_status)
        stepper.n = reached
        return reached
