"""One FMI 2.0 co-simulation FMU instance driven through fmpy's low-level API, addressed by variable name.

It keeps the FMU's log messages (so an error can be reported with what the FMU said), converts values by
the variable's declared type, and turns fmpy's FMICallException into an FmuCallError that names the FMU,
the call and the simulation time. A file that is no usable FMU (not a zip archive, no model description,
no binary for this platform, or an FMU that cannot instantiate, e.g. because its Python fails to import)
is an FmuFileError, an input error, with the FMU's own logged reason.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Any, Iterable

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi2 import calloc, free

from fmu_common.errors import InputError, ProjectError


class FmuCallError(ProjectError):
    """An FMI call failed; the message names the FMU instance, the call, the time and the FMU's log."""


class FmuFileError(InputError):
    """A file given as an FMU cannot be used as one; the message names the file and why."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_fmu(path: str | Path, what: str | None = None):
    """The model description of the co-simulation FMU at `path`; FmuFileError naming `what` (default: the
    path) if the file is missing, no zip archive, damaged, without modelDescription.xml or unreadable."""
    path = Path(path)
    what = what or str(path)
    if not path.exists():
        raise FmuFileError(f"{what}: no such file")
    if not path.is_file():
        raise FmuFileError(f"{what}: not a file")
    try:
        with zipfile.ZipFile(path) as z:
            if "modelDescription.xml" not in z.namelist():
                raise FmuFileError(f"{what}: not an FMU: the archive has no modelDescription.xml")
            damaged = z.testzip()  # reads every member: a damaged archive fails here, not half-unpacked
            if damaged is not None:
                raise FmuFileError(f"{what}: damaged FMU: {damaged} fails its CRC check")
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise FmuFileError(f"{what}: not an FMU: not a readable zip archive ({_one_line(exc)}); "
                           f"truncated, or not an FMU file") from None
    try:
        description = read_model_description(str(path))
    except Exception as exc:  # fmpy raises plain Exceptions (XML syntax, schema validation)
        raise FmuFileError(f"{what}: unusable modelDescription.xml: {_one_line(exc)}") from None
    if description.coSimulation is None:
        raise FmuFileError(f"{what}: not a co-simulation FMU")
    return description


class FmuInstance:
    """An instantiated co-simulation FMU. Use as a context manager, or call close()."""

    def __init__(self, fmu_path: str | Path, instance_name: str | None = None, logging_on: bool = True):
        self.path = Path(fmu_path)
        what = f"{instance_name} FMU {self.path}" if instance_name else f"FMU {self.path}"
        self.description = read_fmu(self.path, what)
        self.name = instance_name or self.description.modelName
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.time = 0.0
        self._open = False
        self._fmu = None
        self._unzip = tempfile.mkdtemp(prefix=f"{self.name}-")
        try:
            extract(str(self.path), unzipdir=self._unzip)
            try:
                self._fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self._unzip,
                                      modelIdentifier=self.description.coSimulation.modelIdentifier,
                                      instanceName=self.name)
            except Exception as exc:  # fmpy: no binary for this platform, or it does not load
                raise FmuFileError(f"{what}: cannot load its binary: {_one_line(exc)}") from None
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            try:
                self._fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
            except Exception:  # fmpy raises a plain Exception; the FMU's logger said why
                said = "; ".join(_one_line(m) for s, m in self.messages if s >= 2) or "no log message"
                raise FmuFileError(f"{what}: cannot instantiate: {said}") from None
            self._open = True
        except BaseException:
            self.close()
            raise

    # ----- logging -----
    def _log(self, component, instance_name, status, category, message):
        self.messages.append((int(status), message.decode("utf-8", "replace")))

    def errors(self) -> list[str]:
        """Log messages with status error or fatal."""
        return [m for s, m in self.messages if s >= 3]

    def _call(self, what: str, fn):
        try:
            return fn()
        except FMICallException as exc:
            said = "; ".join(m for s, m in self.messages[-5:] if s >= 2) or "no log message"
            raise FmuCallError(f"{self.name}: {what} at t = {self.time:.6g} s failed ({exc}): {said}") \
                from None

    # ----- values by name -----
    def vr(self, name: str) -> int:
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise FmuCallError(f"{self.name}: no variable named {name!r}") from None

    # FMI type of a variable -> (fmpy method suffix, Python conversion)
    _TYPES = {"Real": ("Real", float), "Integer": ("Integer", int), "Enumeration": ("Integer", int),
              "Boolean": ("Boolean", bool), "String": ("String", str)}

    def _variable(self, name: str):
        var = self.variables.get(name)
        if var is None:
            raise FmuCallError(f"{self.name}: no variable named {name!r}")
        suffix, convert = self._TYPES[var.type]
        return [var.valueReference], suffix, convert

    def set(self, name: str, value: Any) -> None:
        vr, suffix, convert = self._variable(name)
        if suffix == "Boolean" and type(value).__name__ not in ("bool", "bool_"):  # bool("no") is True
            raise FmuCallError(f"{self.name}: {name} is a Boolean; {value!r} is not true or false")
        setter = getattr(self._fmu, f"set{suffix}")
        self._call(f"set{suffix}({name})", lambda: setter(vr, [convert(value)]))

    def get(self, name: str) -> Any:
        vr, suffix, _ = self._variable(name)
        getter = getattr(self._fmu, f"get{suffix}")
        raw = self._call(f"get{suffix}({name})", lambda: getter(vr))[0]
        return raw.decode("utf-8") if isinstance(raw, bytes) else raw

    def get_reals(self, vrs: list[int]) -> list[float]:
        """Fast path: many Real values by value reference in one call."""
        return self._call("getReal", lambda: self._fmu.getReal(vrs))

    def set_reals(self, vrs: list[int], values: Iterable[float]) -> None:
        values = list(values)
        self._call("setReal", lambda: self._fmu.setReal(vrs, values))

    # ----- life cycle -----
    def initialize(self, start_time: float = 0.0, stop_time: float | None = None,
                   parameters: dict[str, Any] | None = None) -> None:
        """setupExperiment, parameters, enterInitializationMode, exitInitializationMode."""
        self.time = start_time
        self._call("setupExperiment", lambda: self._fmu.setupExperiment(startTime=start_time,
                                                                        stopTime=stop_time))
        for name, value in (parameters or {}).items():
            self.set(name, value)
        self._call("enterInitializationMode", self._fmu.enterInitializationMode)
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)

    def do_step(self, time: float, step: float) -> None:
        self.time = time
        self._call("doStep", lambda: self._fmu.doStep(currentCommunicationPoint=time,
                                                      communicationStepSize=step))
        self.time = time + step

    def get_state(self):
        return self._call("getFMUstate", self._fmu.getFMUState)

    def set_state(self, state) -> None:
        self._call("setFMUstate", lambda: self._fmu.setFMUState(state))

    def free_state(self, state) -> None:
        self._call("freeFMUstate", lambda: self._fmu.freeFMUState(state))

    def close(self) -> None:
        if self._open:
            self._open = False
            try:
                self._fmu.terminate()
            except FMICallException:
                pass  # terminating an instance that already failed: nothing more to report
            self._fmu.freeInstance()
            self._fmu = None
        elif self._fmu is not None:
            self._fmu.freeLibrary()  # loaded but never instantiated
            self._fmu = None
        shutil.rmtree(self._unzip, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
