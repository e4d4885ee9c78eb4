"""The FMI plumbing both FMUs share: checked variables, errors that never cross the FMI boundary.

Why no exceptions reach pythonfmu: pythonfmu 0.7 turns a Python exception into fmi2Fatal, and a second
exception in the same instance has been seen to crash the host at the next call (segmentation fault in
fmi2GetReal, fmpy 0.3.32, Linux). So here nothing raises across the boundary:

- a set with a bad value (NaN, infinity, out of range) is refused: the variable keeps its last good value,
  an error naming the variable is logged, and every doStep returns fmi2Discard (with the message) until a
  good value is set for that variable;
- a failure in exitInitializationMode (e.g. a missing vehicle file) is logged and every later doStep
  returns fmi2Discard with that message;
- a failure inside a step is logged, the step returns fmi2Discard, and the state stays as before the step.
"""

from __future__ import annotations

from abc import abstractmethod

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from fmu_common.errors import ProjectError
from fmu_common.variables import Var, register


class GuardedSlave(Fmi2Slave):
    """A pythonfmu slave whose subclasses implement `initialize` and `step` and may raise ProjectError."""

    variables_table: tuple[Var, ...] = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._refused: dict[str, str] = {}
        self._init_error: str | None = None
        self._initialized = False
        register(self, self.variables_table, self._refuse)
        # value reference -> attribute name, per type, for the fast getters below
        self._names_by_kind = {kind: {vr: v.name for vr, v in self.vars.items() if type(v).__name__ == kind}
                               for kind in ("Real", "Integer", "Boolean")}

    # ----- what a subclass writes -----
    @abstractmethod
    def initialize(self) -> None:
        """Build the model from the parameters (called at exitInitializationMode)."""

    @abstractmethod
    def step(self, current_time: float, step_size: float) -> None:
        """Advance one communication step; raise ProjectError to refuse it (state must be unchanged)."""

    # ----- FMI entry points -----
    def exit_initialization_mode(self):
        try:
            self.initialize()
            self._initialized = True
            self._init_error = None
        except Exception as exc:  # never let an exception reach pythonfmu (see module docstring)
            self._init_error = f"initialisation failed: {exc}"
            self.log_error(self._init_error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._init_error is not None:
            self.log_error(f"doStep at t = {current_time:.6g} s refused: {self._init_error}")
            return False
        if not self._initialized:
            self.log_error("doStep before exitInitializationMode")
            return False
        if self._refused:
            for message in self._refused.values():
                self.log_error(f"doStep at t = {current_time:.6g} s refused: {message}")
            return False
        try:
            self.step(current_time, step_size)
        except ProjectError as exc:
            self.log_error(f"doStep at t = {current_time:.6g} s: {exc}")
            return False
        except Exception as exc:  # a bug: report it with its type rather than crash the host
            self.log_error(f"doStep at t = {current_time:.6g} s: internal error {type(exc).__name__}: {exc}")
            return False
        return True

    # ----- fast getters: a master reads every output every step -----
    # pythonfmu's get_real checks each variable's class and calls a lambda per value; these look the names
    # up once (profiled: 19 -> ~8 us to read the plant's 18 outputs). Unknown or mistyped references
    # still raise TypeError, as pythonfmu's do.
    def _get(self, kind: str, convert, vrs):
        names = self._names_by_kind[kind]
        try:
            return [convert(getattr(self, names[vr])) for vr in vrs]
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not of type {kind}!") from None

    def get_real(self, vrs):
        return self._get("Real", float, vrs)

    def get_integer(self, vrs):
        return self._get("Integer", int, vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", bool, vrs)

    # ----- helpers -----
    def _refuse(self, name: str, message: str | None) -> None:
        if message is None:
            self._refused.pop(name, None)
        else:
            self._refused[name] = message
            self.log_error(f"{message}; value refused, the variable keeps {getattr(self, name)!r}")

    def log_error(self, message: str) -> None:
        self.log(message, Fmi2Status.error)
