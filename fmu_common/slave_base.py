"""The FMI plumbing both FMUs share: checked variables, refusals with a reason, no crash of the host.

What pythonfmu 0.7.0's C++ wrapper allows (docs/fmi-behaviour.md has the details, per FMI call):

- a Python method can make a call return only fmi2OK (it returns), fmi2Discard (do_step returns False) or
  fmi2Fatal (it raises); there is no fmi2Error;
- do_step returning False also makes fmi2GetBooleanStatus(fmi2Terminated) true, so fmpy ends the run early
  as if the FMU had asked to stop: exit status 0 and the rows so far;
- no log message, not even an error, reaches the host unless it turned debug logging on;
- on an exception the wrapper releases its references to the Python instance, its log queue and its class
  (without forgetting them) and releases them again in fmi2FreeInstance: the next call on the instance, or
  the end of the process, may crash the host (seen: segmentation fault in fmi2GetReal);
- and libcosim aborts its whole process on fmi2Fatal from exitInitializationMode (from doStep it does not).

So here:

- a set with a bad value (NaN, infinity, out of range) is refused: the variable keeps its last good value
  and an error naming the variable is logged;
- exitInitializationMode always returns fmi2OK; a parameter refused by then, or a failing `initialize`
  (bad vehicle file, firmware), is logged there and makes every doStep refuse with that reason;
- a refused doStep (that reason, a value still refused, a failure in the step such as a non-finite state or
  a runaway firmware) is fmi2Fatal while no doStep has succeeded -- a run that cannot start must fail, and
  fmpy then exits non-zero -- and fmi2Discard later, with the state as before the step;
- a step size the FMU never takes (not finite, not positive, above the FMU's maximum) is always fmi2Fatal;
- the message of every refused doStep also goes to standard error, once per instance and message: without
  debug logging it is the only way a user of `fmpy simulate` sees why;
- before each deliberate raise one reference to each object the wrapper over-releases is kept for good
  (`_PINNED`): a small leak per failed instance instead of a crash. No other exception leaves a method
  pythonfmu calls: an unexpected one becomes a logged fmi2Fatal the same way;
- in a Python host (fmpy), the wrapper's interpreter guard is released when that interpreter ends
  (`_release_guard_at_exit`): a host that exits with the library still loaded (fmpy after fmi2Fatal does
  not free the instance) would otherwise have the guard freed twice at exit and could abort ("corrupted
  double-linked list": orchestrator.fmu_instance.release_pythonfmu_state has the whole story).
"""

from __future__ import annotations

import atexit
import ctypes
import math
import sys
from abc import abstractmethod
from pathlib import Path

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from fmu_common.errors import ProjectError
from fmu_common.variables import Var, register

# Objects pythonfmu 0.7 releases once too often after an exception (see the module docstring): one
# reference per deliberate raise lives here until the process ends.
_PINNED: list[tuple] = []
_MAX_ECHOES = 10


_GUARDED_BINARIES: set[Path] = set()   # the binaries whose guard is released at exit


def _release_guard_at_exit(resources: str | None) -> None:
    """At the end of a Python host's interpreter, call this FMU binary's finalizePythonInterpreter (what its
    own unload destructor does), so that the C++ static destructor and the ELF destructor that both run at
    exit() find the guard already released (pythonfmu 0.7.0's double release; the whole story in
    orchestrator.fmu_instance.release_pythonfmu_state, which our master calls after each free).

    Only where it is safe: on Linux (the bug is the ELF destructor's; Windows has DllMain) and where Python
    was started as a program (sys.orig_argv not empty), so that the guard never took over the interpreter and
    releasing it never runs Py_Finalize; in a host without Python, pythonfmu's own Py_Initialize leaves
    orig_argv empty and nothing is registered. A binary already gone (our master removes its unpacked folder
    after releasing the guard itself) is left alone."""
    if not (sys.platform.startswith("linux") and sys.orig_argv and resources):
        return
    for binary in sorted((Path(resources).parent / "binaries").glob("linux64/*.so")):
        if binary not in _GUARDED_BINARIES:
            _GUARDED_BINARIES.add(binary)
            atexit.register(_release_guard, binary)


def _release_guard(binary: Path) -> None:
    try:
        library = ctypes.CDLL(str(binary))   # the library loaded from this file: the same handle
        release = library.finalizePythonInterpreter
    except (OSError, AttributeError):
        return   # removed already, or not a pythonfmu binary with that guard
    release.argtypes, release.restype = [], None
    release()


class FmuRefusal(Exception):
    """Raised to pythonfmu on purpose: the call returns fmi2Fatal. The message was logged before."""


def _at(t: float) -> str:
    """Where a doStep message happened (formatted only when there is a message: doStep is the hot path)."""
    return f"doStep at t = {t:.6g} s"


class GuardedSlave(Fmi2Slave):
    """A pythonfmu slave whose subclasses implement `initialize` and `step` and may raise ProjectError."""

    variables_table: tuple[Var, ...] = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        _release_guard_at_exit(self.resources)
        self._refused: dict[str, str] = {}
        self._init_error: str | None = None
        self._fatal: str | None = None
        self._echoed: set[str] = set()
        self._initialized = False
        self._stepped = False  # a doStep has succeeded: a refusal from now on is a discard, not fatal
        self._causality = {v.name: v.causality.value for v in self.variables_table}
        register(self, self.variables_table, self._refuse)
        # value reference -> attribute name, per type, for the fast getters below
        self._names_by_kind = {kind: {vr: v.name for vr, v in self.vars.items() if type(v).__name__ == kind}
                               for kind in ("Real", "Integer", "Boolean", "String")}

    # ----- what a subclass writes -----
    @abstractmethod
    def initialize(self) -> None:
        """Build the model from the parameters (called at exitInitializationMode)."""

    @abstractmethod
    def step(self, current_time: float, step_size: float) -> None:
        """Advance one communication step; raise ProjectError to refuse it (state must be unchanged)."""

    def check_step(self, step_size: float) -> str | None:
        """Why this FMU never takes a step of `step_size` s (finite and > 0 already): a sentence, or None."""
        return None

    # ----- FMI entry points -----
    def exit_initialization_mode(self):
        # Never fatal here: libcosim aborts its process on fmi2Fatal from exitInitializationMode. The
        # reason is logged now and the first doStep fails fatally with it.
        refused = [m for name, m in self._refused.items() if self._causality[name] == "parameter"]
        if refused:
            self._init_error = "start value refused: " + "; ".join(refused)
        else:
            try:
                self.initialize()
                self._initialized = True
            except Exception as exc:  # a ProjectError says what is wrong; anything else is a bug: its type
                self._init_error = f"initialisation failed: {_describe(exc)}"
        if self._init_error is not None:
            self.log_error(self._init_error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._fatal is not None:  # the host went on after fmi2Fatal: refuse, don't raise again
            return self._discard(f"{_at(current_time)} refused: {self._fatal}")
        if self._init_error is not None:
            return self._refuse_step(f"{_at(current_time)} refused: {self._init_error}")
        if not self._initialized:
            return self._refuse_step(f"{_at(current_time)} refused: doStep before exitInitializationMode")
        if not (math.isfinite(step_size) and step_size > 0.0):
            problem = f"communication step {step_size!r} s must be finite and positive"
        elif not math.isfinite(current_time):
            problem = f"communication point {current_time!r} s is not finite"
        else:
            problem = self.check_step(step_size)
        if problem is not None:  # no later call makes this step possible: fatal, not a discard
            self._fail_fatally(f"{_at(current_time)}: {problem}")
        if self._refused:
            return self._refuse_step(f"{_at(current_time)} refused: " + "; ".join(self._refused.values()))
        try:
            self.step(current_time, step_size)
        except Exception as exc:  # a ProjectError says what is wrong; anything else is a bug: its type
            return self._refuse_step(f"{_at(current_time)}: {_describe(exc)}")
        self._stepped = True
        return True

    # Every other method pythonfmu calls: an exception becomes a logged fmi2Fatal (with the references
    # pinned), never a bare one.
    def setup_experiment(self, start_time, stop_time, tolerance):
        self._guarded("setupExperiment", super().setup_experiment, start_time, stop_time, tolerance)

    def enter_initialization_mode(self):
        self._guarded("enterInitializationMode", super().enter_initialization_mode)

    def terminate(self):
        self._guarded("terminate", super().terminate)

    def set_real(self, vrs, values):
        self._set("Real", super().set_real, vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", super().set_integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", super().set_boolean, vrs, values)

    def set_string(self, vrs, values):
        self._set("String", super().set_string, vrs, values)

    def _set(self, kind: str, base, vrs, values):
        # a reference that is not a variable of this type is the host's mistake: say so, not "internal"
        names = self._names_by_kind[kind]
        for vr in vrs:
            if vr not in names:
                self._fail_fatally(f"set{kind}: no {kind} variable has value reference {vr}")
        self._guarded(f"set{kind}", base, vrs, values)

    def _get_fmu_state(self):
        return self._guarded("getFMUstate", self._save_state)

    def _set_fmu_state(self, state):
        if not isinstance(state, dict):  # e.g. undecodable bytes given to fmi2DeSerializeFMUstate
            what = state if isinstance(state, str) else type(state).__name__
            self._fail_fatally(f"setFMUstate: not a state of this FMU ({what})")
        self._guarded("setFMUstate", self._restore_state, state)

    # what a subclass extends to carry its model in the FMU state
    def _save_state(self):
        return Fmi2Slave._get_fmu_state(self)

    def _restore_state(self, state: dict):
        Fmi2Slave._set_fmu_state(self, state)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        try:
            return Fmi2Slave._fmu_state_from_bytes(state)
        except Exception as exc:  # no instance here to pin: hand setFMUstate something it refuses
            return f"undecodable state bytes ({type(exc).__name__})"

    # ----- fast getters: a master reads every output every step -----
    # pythonfmu's get_real checks each variable's class and calls a lambda per value; these look the names
    # up once (profiled: 19 -> ~8 us to read the plant's 18 outputs). An unknown or mistyped reference is
    # a logged fmi2Fatal.
    def _get(self, kind: str, convert, vrs):
        names = self._names_by_kind[kind]
        try:
            return [convert(getattr(self, names[vr])) for vr in vrs]
        except KeyError as exc:
            self._fail_fatally(f"get{kind}: no {kind} variable has value reference {exc.args[0]}")

    def get_real(self, vrs):
        return self._get("Real", float, vrs)

    def get_integer(self, vrs):
        return self._get("Integer", int, vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", bool, vrs)

    def get_string(self, vrs):
        return self._get("String", str, vrs)

    # ----- helpers -----
    def _refuse(self, name: str, message: str | None) -> None:
        if message is None:
            self._refused.pop(name, None)
        else:
            self._refused[name] = message
            self.log_error(f"{message}; value refused, the variable keeps {getattr(self, name)!r}")

    def _guarded(self, call: str, fn, *args):
        try:
            return fn(*args)
        except FmuRefusal:
            raise
        except Exception as exc:
            self._fail_fatally(f"{call}: {_describe(exc)}")

    def _refuse_step(self, message: str) -> bool:
        """Refuse a doStep: fmi2Discard once the run is under way, fmi2Fatal if no step has succeeded
        (fmpy ends a run quietly with exit status 0 on fmi2Discard; a run that cannot start must fail)."""
        if not self._stepped:
            self._fail_fatally(message)
        return self._discard(message)

    def _discard(self, message: str) -> bool:
        """Log and echo `message`; do_step returns False (fmi2Discard, and fmi2Terminated)."""
        self.log_error(message)
        self._echo(message)
        return False

    def _fail_fatally(self, message: str):
        """Log and echo `message`, pin what pythonfmu will over-release, raise: the call returns fmi2Fatal."""
        self._fatal = message
        self.log_error(message)
        self._echo(message)
        _PINNED.append((self, self.log_queue, type(self)))
        raise FmuRefusal(message)

    def _echo(self, message: str) -> None:
        # pythonfmu forwards no log message unless debug logging is on, so the message that ends a run
        # also goes to standard error: once per message, at most _MAX_ECHOES per instance (a host that
        # retries refused steps must not flood the terminal).
        if message in self._echoed or len(self._echoed) > _MAX_ECHOES:
            return
        self._echoed.add(message)
        if len(self._echoed) > _MAX_ECHOES:
            message = "more errors: see the FMU's log (debug logging)"
        try:
            print(f"{type(self).__name__} {self.instance_name!r}: error: {message}", file=sys.stderr,
                  flush=True)
        except Exception:  # no usable stderr (e.g. a GUI host): the log message is all there is
            pass

    def log_error(self, message: str) -> None:
        self.log(message, Fmi2Status.error)


def _describe(exc: Exception) -> str:
    """A ProjectError's message; any other exception is a bug, named with its type."""
    return str(exc) if isinstance(exc, ProjectError) else f"internal error {type(exc).__name__}: {exc}"
