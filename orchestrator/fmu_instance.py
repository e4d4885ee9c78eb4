"""One FMI 2.0 co-simulation FMU instance driven through fmpy's low-level API, addressed by variable name.

`set`/`get` move one value (parameters, commands); a loop makes `reader(names)` and `writer(names)` once and
calls them at every step. It keeps the FMU's log messages (so an error can be reported with what the FMU
said), converts values by the variable's declared type, and turns a failed FMI call into an FmuCallError
that names the FMU, the call and the simulation time. A file that is no usable FMU (not a zip archive, no model description,
no binary for this platform, or an FMU that cannot instantiate, e.g. because its Python fails to import)
is an FmuFileError, an input error, with the FMU's own logged reason.
"""

from __future__ import annotations

import ctypes
import re
import shutil
import tempfile
import threading
import zipfile
import zlib
from ctypes import byref
from pathlib import Path, PurePosixPath
from typing import Any, Callable, Sequence

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi2 import calloc, fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference, fmi2Warning, free
from fmpy.fmi3 import (FMU3Slave, fmi3Boolean, fmi3Float32, fmi3Float64, fmi3Int8, fmi3Int16, fmi3Int32,
                       fmi3Int64, fmi3UInt8, fmi3UInt16, fmi3UInt32, fmi3UInt64, fmi3ValueReference, fmi3Warning)
from fmpy.model_description import ModelVariable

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
            _check_entries(z.infolist(), what)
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
    return fmi2_types(description)


# What an FMU may unpack to: ours are 0.3-1.3 MB in 29-44 entries (python build.py), a large foreign FMU a few
# hundred MB. The declared sizes bound the work, as zipfile stops each entry at its declared size (and its CRC
# check then fails): a zip bomb is refused before anything is decompressed.
MAX_FMU_ENTRIES = 10_000
MAX_FMU_UNPACKED = 1 << 30   # bytes, all entries together (1 GiB)


def _check_entries(entries: list[zipfile.ZipInfo], what: str) -> None:
    """FmuFileError naming `what` if the archive holds too many entries, would unpack to too much, names an
    entry twice (which one would a reader take?) or has an entry that would unpack outside its folder."""
    if len(entries) > MAX_FMU_ENTRIES:
        raise FmuFileError(f"{what}: not unpacked: {len(entries)} entries; at most {MAX_FMU_ENTRIES}")
    total = sum(e.file_size for e in entries)
    if total > MAX_FMU_UNPACKED:
        raise FmuFileError(f"{what}: not unpacked: its entries would unpack to {total} bytes; at most "
                           f"{MAX_FMU_UNPACKED} (1 GiB)")
    seen = set()
    for entry in entries:
        name = entry.filename
        if name in seen:
            raise FmuFileError(f"{what}: damaged FMU: two entries named {name!r}")
        seen.add(name)
        parts = PurePosixPath(name.replace("\\", "/")).parts
        if name.startswith(("/", "\\")) or ".." in parts or (parts and ":" in parts[0]):
            raise FmuFileError(f"{what}: not unpacked: entry {name!r} would land outside the folder it is "
                               f"unpacked into")


# FMI type of a variable -> (fmpy method suffix, Python conversion)
_TYPES = {"Real": ("Real", float), "Integer": ("Integer", int), "Enumeration": ("Integer", int),
          "Boolean": ("Boolean", bool), "String": ("String", str)}
_CTYPES = {"Real": fmi2Real, "Integer": fmi2Integer, "Enumeration": fmi2Integer, "Boolean": fmi2Boolean}


# fmpy loads a binary between os.chdir(its folder) and os.chdir(back), for the whole process: two threads
# loading at once (the trainer's sessions) could leave the process in a deleted temporary folder. One at a time.
_LOADING = threading.Lock()


class FmuInstance:
    """An instantiated co-simulation FMU. Use as a context manager, or call close(). An FMI 3.0 file makes
    an Fmi3Instance (below), with the same methods."""

    def __new__(cls, fmu_path: str | Path, *args, **kwargs):
        if cls is FmuInstance and fmi_version(fmu_path) == "3.0":
            cls = Fmi3Instance
        return super().__new__(cls)

    # what the FMU's archive is unpacked with (fmpy.extract's include: None, everything) and its fmpy class
    _UNPACK: Callable[[str], bool] | None = None
    _SLAVE = FMU2Slave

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
            extract(str(self.path), unzipdir=self._unzip, include=self._UNPACK)
            try:
                with _LOADING:
                    self._fmu = self._SLAVE(guid=self.description.guid, unzipDirectory=self._unzip,
                                            modelIdentifier=self.description.coSimulation.modelIdentifier,
                                            instanceName=self.name)
            except Exception as exc:  # fmpy: no binary for this platform, or it does not load
                raise FmuFileError(f"{what}: cannot load its binary: {_one_line(exc)}") from None
            try:
                self._instantiate(logging_on)
            except Exception:  # fmpy raises a plain Exception; the FMU's logger said why
                said = "; ".join(_one_line(m) for s, m in self.messages if s >= 2) or "no log message"
                raise FmuFileError(f"{what}: cannot instantiate: {said}") from None
            self._open = True
        except BaseException:
            self.close()
            raise

    def _instantiate(self, logging_on: bool) -> None:
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)

    # ----- logging -----
    def _log(self, component, instance_name, status, category, message):
        self.messages.append((int(status), message.decode("utf-8", "replace")))

    def errors(self) -> list[str]:
        """Log messages with status error or fatal."""
        return [m for s, m in self.messages if s >= 3]

    def _failed(self, what: str, exc: FMICallException) -> FmuCallError:
        said = "; ".join(m for s, m in self.messages[-5:] if s >= 2) or "no log message"
        return FmuCallError(f"{self.name}: {what} at t = {self.time:.6g} s failed ({exc}): {said}")

    def _call(self, what: str, fn):
        try:
            return fn()
        except FMICallException as exc:
            raise self._failed(what, exc) from None

    # ----- values by name -----
    def _variable(self, name: str):
        var = self.variables.get(name)
        if var is None:
            raise FmuCallError(f"{self.name}: no variable named {name!r}")
        return var

    def set(self, name: str, value: Any) -> None:
        """One variable, converted to its declared type (for parameters and scenario commands)."""
        var = self._variable(name)
        suffix, convert = _TYPES[var.type]
        if suffix == "Boolean" and type(value).__name__ not in ("bool", "bool_"):  # bool("no") is True
            raise FmuCallError(f"{self.name}: {name} is a Boolean; {value!r} is not true or false")
        setter = getattr(self._fmu, f"set{suffix}")
        self._call(f"set{suffix}({name})", lambda: setter([var.valueReference], [convert(value)]))

    def get(self, name: str) -> Any:
        var = self._variable(name)
        getter = getattr(self._fmu, f"get{_TYPES[var.type][0]}")
        raw = self._call(f"get{_TYPES[var.type][0]}({name})", lambda: getter([var.valueReference]))[0]
        return raw.decode("utf-8") if isinstance(raw, bytes) else raw

    def reader(self, names: Sequence[str]) -> Callable[[], list]:
        """A function that reads the named Real, Integer and Boolean variables and returns their values in
        the order of `names` (Booleans as 0 / 1). For loops: made once, it costs one fmi2Get per type and
        call into buffers made here, through the FMU's C functions (not fmpy's wrappers, which check and log
        in Python and make new ctypes arrays at every call); a failure is an FmuCallError as elsewhere."""
        groups = self._groups(names, "Get")
        component, failed = ctypes.c_void_p(self._fmu.component), self._failed
        order = [i for *_, positions, _ in groups for i in positions]
        inverse = None if order == list(range(len(names))) else [order.index(i) for i in range(len(names))]

        def read() -> list:
            values: list = []
            for function, vrs, n, buf, _, call in groups:
                status = function(component, vrs, n, buf)
                if status > fmi2Warning:
                    raise failed(call, FMICallException(f"fmi2{call[0].upper()}{call[1:]}", status))
                values += buf[:]
            return values if inverse is None else [values[i] for i in inverse]
        return read

    def writer(self, names: Sequence[str]) -> Callable[[Sequence], None]:
        """A function that sets the named Real, Integer and Boolean variables to values given in the order of
        `names`: the counterpart of reader(), with the same costs and errors."""
        groups = self._groups(names, "Set")
        component, failed = ctypes.c_void_p(self._fmu.component), self._failed

        def write(values: Sequence) -> None:
            for function, vrs, n, buf, positions, call in groups:
                for j, i in enumerate(positions):
                    buf[j] = values[i]
                status = function(component, vrs, n, buf)
                if status > fmi2Warning:
                    raise failed(call, FMICallException(f"fmi2{call[0].upper()}{call[1:]}", status))
        return write

    def _groups(self, names: Sequence[str], direction: str) -> list[tuple]:
        """Per FMI type of `names`: (C function fmi2<direction><type>, value references, count, value
        buffer, positions in `names`, the call's name for messages: "getReal"...); all ctypes objects made
        here, the function untyped (_untyped: ctypes' per-argument checks cost as much as the call)."""
        by_type: dict[str, list[int]] = {}
        for i, name in enumerate(names):
            var = self._variable(name)
            if var.type not in _CTYPES:
                raise FmuCallError(f"{self.name}: {name} is a {var.type}; only Real, Integer and Boolean "
                                   f"variables are read and written in bulk")
            by_type.setdefault(_TYPES[var.type][0], []).append(i)
        groups = []
        for suffix, positions in by_type.items():
            vrs = [self.variables[names[i]].valueReference for i in positions]
            n = len(positions)
            groups.append((_untyped(getattr(self._fmu.dll, f"fmi2{direction}{suffix}")),
                           (fmi2ValueReference * n)(*vrs), ctypes.c_size_t(n), (_CTYPES[suffix] * n)(), positions,
                           f"{direction.lower()}{suffix}"))
        return groups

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

    def reset(self) -> None:
        """fmi2Reset: back to the state after instantiation, for the next run (a sweep worker's reuse)."""
        self.time = 0.0
        self.messages.clear()
        self._call("reset", self._fmu.reset)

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
            self._fmu = None
        elif self._fmu is not None:
            self._fmu.freeLibrary()  # loaded but never instantiated
            self._fmu = None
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


# --- FMI 3.0 ----------------------------------------------------------------------------------------------

# FMI 3.0 type -> the FMI 2.0 name the master, the maps and the scenario checks use
_FMI2_TYPE = {"Float64": "Real", "Float32": "Real", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer",
              "UInt16": "Integer", "Int32": "Integer", "UInt32": "Integer", "Int64": "Integer",
              "UInt64": "Integer", "Boolean": "Boolean", "String": "String", "Enumeration": "Enumeration"}
_FMI3_CTYPES = {"Float64": fmi3Float64, "Float32": fmi3Float32, "Int8": fmi3Int8, "UInt8": fmi3UInt8,
                "Int16": fmi3Int16, "UInt16": fmi3UInt16, "Int32": fmi3Int32, "UInt32": fmi3UInt32,
                "Int64": fmi3Int64, "UInt64": fmi3UInt64, "Boolean": fmi3Boolean}
_FMI3_CONVERT = {"Float64": float, "Float32": float, "Boolean": bool, "String": str}


def _needed_here(name: str) -> bool:
    """Whether an FMI 3.0 archive member is one a host on this machine loads."""
    if name.startswith("binaries/"):
        return name.startswith(f"binaries/{fmpy.platform_tuple}/")
    return not name.startswith(("sources/", "documentation/"))


_UNTYPED = ctypes.CFUNCTYPE(ctypes.c_int)   # returns an FMI status; its arguments are passed as given


def _untyped(function) -> Callable:
    """The C function `function` (fmpy's, with argtypes) called without ctypes' argument conversion: every
    argument must then be a ctypes object of the parameter's exact type."""
    return _UNTYPED(ctypes.cast(function, ctypes.c_void_p).value)


def fmi_version(path: str | Path) -> str | None:
    """The fmiVersion a file's modelDescription.xml declares, or None when it cannot be read (read_fmu then
    says why)."""
    try:
        with zipfile.ZipFile(path) as z:
            head = z.read("modelDescription.xml")[:4096].decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile, zlib.error, EOFError):
        return None
    found = re.search(r"""fmiVersion\s*=\s*["']([^"']+)["']""", head)
    return found.group(1) if found else None


class Fmi3Variable(ModelVariable):
    """An FMI 3.0 variable as the master sees it: `type` in FMI 2.0's name, `fmi3_type` its own."""
    __slots__ = ("fmi3_type",)   # fmpy's variables are slotted (attrs): no new attribute without one


def fmi2_types(description):
    """The description with each FMI 3.0 variable's type named as FMI 2.0 names it (Float64 -> Real, the
    integer types -> Integer), its own type kept as `fmi3_type`: the master, the maps and the scenario checks
    then treat 2.0 and 3.0 units alike. A 2.0 description is returned as it is."""
    if not description.fmiVersion.startswith("3."):
        return description
    variables = []
    for v in description.modelVariables:
        copy = Fmi3Variable.__new__(Fmi3Variable)
        for a in ModelVariable.__attrs_attrs__:
            setattr(copy, a.name, getattr(v, a.name))
        copy.fmi3_type, copy.type = v.type, _FMI2_TYPE.get(v.type, v.type)
        variables.append(copy)
    description.modelVariables = variables
    return description


class Fmi3Instance(FmuInstance):
    """An instantiated FMI 3.0 co-simulation FMU (fmpy's FMU3Slave): FmuInstance's methods and errors, with
    each value moved in its declared FMI 3.0 type."""

    # what a host needs: this platform's binary and the resources (not the other platforms' binaries, the
    # sources, the documentation): less to unzip and to remove again
    _UNPACK = staticmethod(_needed_here)
    _SLAVE = FMU3Slave
    _step = None   # do_step's C function and arguments, made at the first step

    def _instantiate(self, logging_on: bool) -> None:
        self._fmu.instantiate(loggingOn=logging_on, logMessage=self._log3)

    def _log3(self, environment, status, category, message):
        self.messages.append((int(status), message.decode("utf-8", "replace")))

    def set(self, name: str, value: Any) -> None:
        var = self._variable(name)
        kind = var.fmi3_type
        if kind == "Boolean" and type(value).__name__ not in ("bool", "bool_"):  # bool("no") is True
            raise FmuCallError(f"{self.name}: {name} is a Boolean; {value!r} is not true or false")
        setter = getattr(self._fmu, f"set{kind}")
        convert = _FMI3_CONVERT.get(kind, int)
        self._call(f"set{kind}({name})", lambda: setter([var.valueReference], [convert(value)]))

    def get(self, name: str) -> Any:
        var = self._variable(name)
        getter = getattr(self._fmu, f"get{var.fmi3_type}")
        return self._call(f"get{var.fmi3_type}({name})", lambda: getter([var.valueReference]))[0]

    def reader(self, names: Sequence[str]) -> Callable[[], list]:
        """As FmuInstance.reader: one fmi3Get<type> per FMI 3.0 type of `names`, into buffers made here."""
        return self._bulk(names, "Get")

    def writer(self, names: Sequence[str]) -> Callable[[Sequence], None]:
        """As FmuInstance.writer: one fmi3Set<type> per FMI 3.0 type of `names`."""
        return self._bulk(names, "Set")

    def _bulk(self, names: Sequence[str], direction: str):
        """The loop's reader (direction "Get") or writer ("Set"): per FMI 3.0 type one C call with its
        arguments made once, all of them ctypes objects, through an untyped prototype of the C function
        (ctypes' per-argument checks cost as much as a call; fmpy's wrappers also check and log in Python and
        make new arrays at every call), each buffer copied out in one slice. So the controller's five output
        types cost no more per step than FMI 2.0's three (benchmarks/bench_native_pair.py --fmi3)."""
        by_type: dict[str, list[int]] = {}
        for i, name in enumerate(names):
            var = self._variable(name)
            if var.fmi3_type not in _FMI3_CTYPES:
                raise FmuCallError(f"{self.name}: {name} is a {var.fmi3_type}; only numeric and Boolean "
                                   f"variables are read and written in bulk")
            by_type.setdefault(var.fmi3_type, []).append(i)
        component = ctypes.c_void_p(self._fmu.component)
        groups = []
        for kind, positions in by_type.items():
            n = len(positions)
            vrs = (fmi3ValueReference * n)(*(self.variables[names[i]].valueReference for i in positions))
            buf = (_FMI3_CTYPES[kind] * n)()
            count = ctypes.c_size_t(n)
            groups.append((_untyped(getattr(self._fmu.dll, f"fmi3{direction}{kind}")),
                           (component, vrs, count, buf, count), buf, positions, f"fmi3{direction}{kind}"))
        failed = self._failed
        if direction == "Get":
            order = [i for *_, positions, _ in groups for i in positions]
            inverse = None if order == list(range(len(names))) else [order.index(i) for i in range(len(names))]

            def read() -> list:
                values: list = []
                for function, args, buf, _, call in groups:
                    status = function(*args)
                    if status > fmi3Warning:
                        raise failed(call, FMICallException(call, status))
                    values += buf[:]
                return values if inverse is None else [values[i] for i in inverse]
            return read

        def write(values: Sequence) -> None:
            for function, args, buf, positions, call in groups:
                for j, i in enumerate(positions):
                    buf[j] = values[i]
                status = function(*args)
                if status > fmi3Warning:
                    raise failed(call, FMICallException(call, status))
        return write

    def initialize(self, start_time: float = 0.0, stop_time: float | None = None,
                   parameters: dict[str, Any] | None = None) -> None:
        """Parameters (FMI 3.0 sets start values before initialisation mode), enterInitializationMode with
        the experiment, exitInitializationMode."""
        self.time = start_time
        for name, value in (parameters or {}).items():
            self.set(name, value)
        self._call("enterInitializationMode", lambda: self._fmu.enterInitializationMode(startTime=start_time,
                                                                                        stopTime=stop_time))
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)

    def do_step(self, time: float, step: float) -> None:
        """fmi3DoStep, straight to the C function with its four out-arguments made once (no event mode, no
        early return: they stay false)."""
        self.time = time
        if self._step is None:
            self._step = (self._fmu.dll.fmi3DoStep, self._fmu.component,
                          *(byref(x) for x in (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64())))
        function, component, *out = self._step
        status = function(component, time, step, True, *out)
        if status > fmi3Warning:
            raise self._failed("doStep", FMICallException("fmi3DoStep", status))
        self.time = time + step

    def close(self) -> None:
        if self._open:
            self._open = False
            try:
                self._fmu.terminate()
            except FMICallException:
                pass  # terminating an instance that already failed: nothing more to report
            self._fmu.freeInstance()   # fmi3FreeInstance + dlclose
            self._fmu = None
        elif self._fmu is not None:
            self._fmu.freeLibrary()  # loaded but never instantiated
            self._fmu = None
        shutil.rmtree(self._unzip, ignore_errors=True)
