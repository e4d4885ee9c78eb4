"""One FMI 2.0 co-simulation FMU instance driven through fmpy's low-level API, addressed by variable name.

It keeps the FMU's log messages (so an error can be reported with what the FMU said), converts values by
the variable's declared type, and turns fmpy's FMICallException into an FmuCallError that names the FMU,
the call and the simulation time.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterable

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi2 import calloc, free

from fmu_common.errors import ProjectError


class FmuCallError(ProjectError):
    """An FMI call failed; the message names the FMU instance, the call, the time and the FMU's log."""


class FmuInstance:
    """An instantiated co-simulation FMU. Use as a context manager, or call close()."""

    def __init__(self, fmu_path: str | Path, instance_name: str | None = None, logging_on: bool = True):
        self.path = Path(fmu_path)
        if not self.path.is_file():
            raise FmuCallError(f"FMU {str(self.path)!r} does not exist")
        self.description = read_model_description(str(self.path))
        if self.description.coSimulation is None:
            raise FmuCallError(f"{self.path}: not a co-simulation FMU")
        self.name = instance_name or self.description.modelName
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.time = 0.0
        self._unzip = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix=f"{self.name}-"))
        self._fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self._unzip,
                              modelIdentifier=self.description.coSimulation.modelIdentifier,
                              instanceName=self.name)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._open = False
        self._call("instantiate", lambda: self._fmu.instantiate(callbacks=self._callbacks,
                                                               loggingOn=logging_on))
        self._open = True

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
            # fmpy's freeInstance() is fmi2FreeInstance + dlclose; the pythonfmu state is released in between
            self._fmu.fmi2FreeInstance(self._fmu.component)
            if (self.description.generationTool or "").startswith("PythonFMU"):
                release_pythonfmu_state(self._fmu.dll)
            self._fmu.freeLibrary()
        shutil.rmtree(self._unzip, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def release_pythonfmu_state(dll: ctypes.CDLL) -> None:
    """Drop a pythonfmu binary's interpreter guard now, so that nothing frees it twice at process exit.

    The bug (pythonfmu 0.6.4 to 0.7.0, the newest, and its master branch; PySlaveInstance.cpp): the library
    keeps `static std::shared_ptr<PyState> pyState` and also has an ELF destructor, onLibraryUnload(), that
    runs `pyState = nullptr` (the exported finalizePythonInterpreter). When dlclose really unloads the library,
    the ELF destructor runs first and all is well. But the first pythonfmu binary loaded in a process defines
    libstdc++'s STB_GNU_UNIQUE symbols for the later ones, so glibc marks it NODELETE: fmpy's dlclose leaves
    it loaded, and at exit() the C++ static destructor of pyState runs first (frees the 128-byte
    PyState block, leaves the pointer in place), then _dl_fini calls onLibraryUnload(), which decrements the
    use count inside the freed block. Where the block sits in glibc's unsorted bin that decrement hits its
    free-list pointer, and a later free() aborts with "corrupted double-linked list" (valgrind: "Invalid read
    of size 4 in finalizePythonInterpreter ... inside a block of size 128 free'd" on every run).

    Calling finalizePythonInterpreter() ourselves after the instance is freed does what the unload
    destructor would do, while the shared_ptr is still alive: the PyState is destroyed once and pyState is
    left empty, so both destructors at exit are no-ops. It is safe here because this process is Python:
    PyState's helper thread found the interpreter initialised, did not take it over and has already
    returned, so releasing it never calls Py_Finalize; pythonfmu instances do not hold the PyState (createInstance
    stores it in a copy), and each FmuInstance loads its own copy of the library (its own unzip folder), whose
    only instance has just been freed. A later fmi2Instantiate on the same copy would make a new PyState.
    """
    try:
        release = dll.finalizePythonInterpreter
    except AttributeError:
        return  # not a pythonfmu binary with that guard (older pythonfmu, or another generator)
    release.argtypes = []
    release.restype = None
    release()
