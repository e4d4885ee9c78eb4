"""One FMI 2.0 or 3.0 co-simulation FMU instance driven through fmpy's low-level API, addressed by variable name.

`set`/`get` move one value (parameters, commands); a loop makes `transfer(names, "Get")` (or "Set") once and
calls it at every step (`reader`/`writer` wrap one in lists), and do_step goes straight to the C function.
It keeps the FMU's log messages (so an error can be reported with what the FMU said), converts values by the
variable's declared type, and turns a failed FMI call into an FmuCallError that names the FMU, the call and
the simulation time. A file that is no usable FMU (not a zip archive, no model description, a member that
fails its CRC check, no binary for this platform, or an FMU that cannot instantiate, e.g. because its Python
fails to import) is an FmuFileError, an input error, with the FMU's own logged reason.

Setup is one pass over the archive: its entries checked, modelDescription.xml parsed (once per process for
the same content: `_parse`), the members a host here needs unpacked (each CRC-checked as it is read), the
binary loaded with fmpy's function table made once per class (`_CachedFunctions`).
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import threading
import zipfile
import zlib
from ctypes import byref
from pathlib import Path, PurePosixPath
from typing import Any, Callable, Sequence

import fmpy
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi2 import calloc, fmi2Boolean, fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference, fmi2Warning, free
from fmpy.fmi3 import (FMU3Slave, fmi3Boolean, fmi3Float32, fmi3Float64, fmi3Int8, fmi3Int16, fmi3Int32,
                       fmi3Int64, fmi3UInt8, fmi3UInt16, fmi3UInt32, fmi3UInt64, fmi3ValueReference)
from fmpy.model_description import ModelVariable
# What opening an archive and reading its model description import on first use, imported here: an exception a
# signal handler raises while an extension module or a codec is being imported can be lost in their C code (a
# SIGINT at that moment went unheard for the seconds of a large model description's parse after it).
import encodings.cp437  # noqa: E402,F401  zipfile's member names
import fmpy.validation  # noqa: E402,F401  read_model_description's schema check
from lxml import etree  # noqa: E402,F401  read_model_description's parser
import numpy as np

from fmu_common.errors import InputError, ProjectError


class FmuCallError(ProjectError):
    """An FMI call failed; the message names the FMU instance, the call, the time and the FMU's log."""


class FmuFileError(InputError):
    """A file given as an FMU cannot be used as one; the message names the file and why."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_fmu(path: str | Path, what: str | None = None):
    """The model description of the co-simulation FMU at `path`; FmuFileError naming `what` (default: the
    path) if the file is missing, no zip archive, damaged (every member's CRC is checked), without
    modelDescription.xml or unreadable."""
    what = what or str(path)
    archive, description = _open_archive(path, what)
    with archive:
        try:
            damaged = archive.testzip()  # reads every member
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
            raise _unreadable(what, exc) from None
    if damaged is not None:
        raise FmuFileError(f"{what}: damaged FMU: {damaged} fails its CRC check")
    return description


def _unreadable(what: str, exc: BaseException) -> FmuFileError:
    return FmuFileError(f"{what}: not an FMU: not a readable zip archive ({_one_line(exc)}); truncated, or not "
                        f"an FMU file")


def _open_archive(path: str | Path, what: str) -> tuple[zipfile.ZipFile, Any]:
    """The open archive at `path` (the caller closes it) and its co-simulation model description (_parse),
    with the entries checked (_check_entries); FmuFileError naming `what` otherwise."""
    path = Path(path)
    if not path.exists():
        raise FmuFileError(f"{what}: no such file")
    if not path.is_file():
        raise FmuFileError(f"{what}: not a file")
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise _unreadable(what, exc) from None
    try:
        _check_entries(archive.infolist(), what)
        if "modelDescription.xml" not in archive.namelist():
            raise FmuFileError(f"{what}: not an FMU: the archive has no modelDescription.xml")
        xml = archive.getinfo("modelDescription.xml")
        description = _parse((xml.CRC, xml.file_size), path, what)
    except BaseException:
        archive.close()
        raise
    if description.coSimulation is None:
        archive.close()
        raise FmuFileError(f"{what}: not a co-simulation FMU")
    return archive, description


# Parsed model descriptions by the CRC-32 and size the archive declares for modelDescription.xml: an FMU
# loaded again in one process (the CLI's check and its run, `compare`, the trainer's sessions, a benchmark's
# repeats) is read, schema-validated and parsed once (fmpy.read_model_description: 9 ms for the FMI 3.0
# controller with its 3,600 gain-table start values, 6 ms for the FMI 2.0 one, on the 2-core machine of
# docs/orchestrator.md's Cost table). Keyed by content, not by path: a file rebuilt in place is parsed anew.
# The descriptions are shared: never modified after.
_PARSED: dict[tuple[int, int], Any] = {}
_PARSED_KEPT = 16
_PARSED_LOCK = threading.Lock()


def _parse(key: tuple[int, int], path: Path, what: str):
    with _PARSED_LOCK:
        description = _PARSED.get(key)
    if description is not None:
        return description
    try:
        description = read_model_description(str(path))   # reads the member whole: its CRC is checked
    except Exception as exc:  # fmpy raises plain Exceptions (XML syntax, schema validation, a bad CRC)
        raise FmuFileError(f"{what}: unusable modelDescription.xml: {_one_line(exc)}") from None
    description = fmi2_types(description)
    with _PARSED_LOCK:
        if len(_PARSED) >= _PARSED_KEPT:
            _PARSED.pop(next(iter(_PARSED)))
        _PARSED[key] = description
    return description


def _unpack(archive: zipfile.ZipFile, folder: str, needed: Callable[[str], bool], what: str) -> None:
    """The members a host on this machine loads (`needed`), into `folder`, each CRC-checked as it is read;
    FmuFileError naming the member that fails (the caller removes the folder)."""
    for info in archive.infolist():
        if not needed(info.filename):
            continue
        try:
            archive.extract(info, folder)
        except zipfile.BadZipFile as exc:
            if "CRC" in str(exc):
                raise FmuFileError(f"{what}: damaged FMU: {info.filename} fails its CRC check") from None
            raise _unreadable(what, exc) from None
        except (zlib.error, EOFError) as exc:
            raise _unreadable(what, exc) from None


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


class _CachedFunctions:
    """fmpy's slave with its table of C functions (argument and result types from each fmi* method's
    signature, by inspect.signature) made once per class and process, not at every load, where it was most
    of the load's time; a load (dlopen included) now takes 0.5 ms (FMI 2.0) and 0.8 ms (FMI 3.0) on the
    machine of docs/orchestrator.md's Cost table. Each load still binds its own library's functions, and
    one missing from the library fails the load as in fmpy."""

    _TABLES: dict[type, list[tuple]] = {}

    def _loadFunctions(self) -> None:
        table = self._TABLES.get(type(self))
        if table is None:
            super()._loadFunctions()
            self._TABLES[type(self)] = [(name, f.argnames, f.argtypes, f.restype)
                                        for name, f in self._functions.items()]
            return
        for name, argnames, argtypes, restype in table:
            function = getattr(self.dll, name)
            function.argnames, function.argtypes, function.restype = argnames, argtypes, restype
            self._functions[name] = function


class FMU2CachedSlave(_CachedFunctions, FMU2Slave):   # fmpy picks the prefix by the name: "FMU2..."
    pass


class FMU3CachedSlave(_CachedFunctions, FMU3Slave):
    pass


class Transfer:
    """The loop's get (direction "Get") or set ("Set") of a fixed list of variables: one C call per FMI type,
    its arguments made here once, all ctypes objects, through an untyped prototype of the C function
    (ctypes' per-argument checks cost as much as the call; fmpy's wrappers also check and log in Python and
    make new arrays at every call). `slots[i]` is (buffer, index) of names[i]: after a get its value is
    buffer[index], before a set the caller puts it there; `buffers` are the ctypes arrays, one per call."""

    def __init__(self, calls: list[tuple], slots: list[tuple], buffers: list,
                 failed: Callable[[str, FMICallException], FmuCallError]):
        self._calls = tuple(calls)   # (C function, its arguments, the call as messages name it, its C name)
        self.slots = slots
        self.buffers = buffers
        self._failed = failed

    def __call__(self) -> None:
        for function, args, what, c_name in self._calls:   # no enumerate: the Python loop's hot path
            status = function(*args)
            if status > fmi2Warning:   # fmi3Warning too: 1
                raise self._failed(what, FMICallException(c_name, status))

    def failure(self, k: int, status: int) -> FmuCallError:
        """The FmuCallError of call k (of native_calls()) returning `status`, as __call__ raises it."""
        _, _, what, c_name = self._calls[k]
        return self._failed(what, FMICallException(c_name, status))

    def calls_c(self) -> bool:
        """Whether every call is a C function (a ctypes function pointer), as native_calls() needs: not so
        for a stand-in's Transfer of Python functions (benchmarks/plane_chatter.py's float64 controller)."""
        return all(isinstance(function, ctypes._CFuncPtr) for function, _, _, _ in self._calls)

    def native_calls(self) -> list[tuple[int, int, int, int, int]]:
        """Each call's C function, component, value references, count and values buffer as addresses and
        a count, for a loop in C that makes the same calls (orchestrator/coupling.py)."""
        return [(ctypes.cast(function, ctypes.c_void_p).value, args[0].value, ctypes.addressof(args[1]),
                 args[2].value, ctypes.addressof(args[3])) for function, args, _, _ in self._calls]


class FmuInstance:
    """An instantiated co-simulation FMU. Use as a context manager, or call close(). An FMI 3.0 file makes
    an Fmi3Instance (below), with the same methods."""

    def __new__(cls, fmu_path: str | Path, instance_name: str | None = None, *args, **kwargs):
        path = Path(fmu_path)
        what = f"{instance_name} FMU {path}" if instance_name else f"FMU {path}"
        archive, description = _open_archive(path, what)   # one pass: __init__ unpacks and closes it
        if cls is FmuInstance and description.fmiVersion.startswith("3."):
            cls = Fmi3Instance
        self = super().__new__(cls)
        self._archive, self.description, self._what = archive, description, what
        return self

    _SLAVE = FMU2CachedSlave
    _PREFIX = "fmi2"
    _PLATFORM = fmpy.platform   # the binaries/ folder of this machine: linux64, win64...

    def __init__(self, fmu_path: str | Path, instance_name: str | None = None, logging_on: bool = True):
        self.path = Path(fmu_path)
        what, description = self._what, self.description
        self.name = instance_name or description.modelName
        self.variables = {v.name: v for v in description.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.time = 0.0
        self._open = False
        self._fmu = None
        self._step = None   # do_step's C function and arguments, made at the first step
        self._unzip = tempfile.mkdtemp(prefix=f"{self.name}-")
        try:
            with self._archive:
                _unpack(self._archive, self._unzip, self._needed_here, what)
            try:
                with _LOADING:
                    self._fmu = self._SLAVE(guid=description.guid, unzipDirectory=self._unzip,
                                            modelIdentifier=description.coSimulation.modelIdentifier,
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

    def _needed_here(self, name: str) -> bool:
        """Whether an archive member is one a host on this machine loads: not the other platforms'
        binaries, the sources or the documentation (less to unpack and to remove again)."""
        if name.startswith("binaries/"):
            return name.startswith(f"binaries/{self._PLATFORM}/")
        return not name.startswith(("sources/", "documentation/"))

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

    def transfer(self, names: Sequence[str], direction: str,
                 allocate: Callable[[type, list[str]], ctypes.Array] | None = None) -> Transfer:
        """The loop's get ("Get") or set ("Set") of the named numeric and Boolean variables (Transfer);
        FmuCallError for a name the FMU lacks or a String. `allocate(ctype, names of one call)` makes each
        value buffer (default: a new ctypes array): a loop puts them in one block of memory it records in
        one copy, or sets inputs straight from another FMU's output buffer."""
        by_type: dict[str, list[int]] = {}
        for i, name in enumerate(names):
            by_type.setdefault(self._bulk_type(self._variable(name)), []).append(i)
        component = ctypes.c_void_p(self._fmu.component)
        calls, buffers, slots = [], [], [None] * len(names)
        for kind, positions in by_type.items():
            n = len(positions)
            vrs = (self._VR * n)(*(self.variables[names[i]].valueReference for i in positions))
            buf = allocate(self._bulk_ctype(kind), [names[i] for i in positions]) if allocate else \
                (self._bulk_ctype(kind) * n)()
            c_name = f"{self._PREFIX}{direction}{kind}"
            calls.append((_untyped(getattr(self._fmu.dll, c_name)),
                          self._bulk_arguments(component, vrs, ctypes.c_size_t(n), buf),
                          self._call_name(direction, kind), c_name))
            buffers.append(buf)
            for j, i in enumerate(positions):
                slots[i] = (buf, j)
        return Transfer(calls, slots, buffers, self._failed)

    def reader(self, names: Sequence[str]) -> Callable[[], list]:
        """A function that reads the named Real, Integer and Boolean variables and returns their values in
        the order of `names` (FMI 2.0 Booleans as 0 / 1): a Transfer and a list."""
        get = self.transfer(names, "Get")
        slots = get.slots

        def read() -> list:
            get()
            return [buf[i] for buf, i in slots]
        return read

    def writer(self, names: Sequence[str]) -> Callable[[Sequence], None]:
        """A function that sets the named Real, Integer and Boolean variables to values given in the order of
        `names`: the counterpart of reader()."""
        put = self.transfer(names, "Set")
        slots = put.slots

        def write(values: Sequence) -> None:
            for (buf, i), value in zip(slots, values):
                buf[i] = value
            put()
        return write

    # FMI 2.0's bulk types and calls (Fmi3Instance has its own)
    _VR = fmi2ValueReference

    def _bulk_type(self, var) -> str:
        if var.type not in _CTYPES:
            raise FmuCallError(f"{self.name}: {var.name} is a {var.type}; only Real, Integer and Boolean "
                               f"variables are read and written in bulk")
        return _TYPES[var.type][0]

    @staticmethod
    def _bulk_ctype(kind: str):
        return _CTYPES[kind]

    @staticmethod
    def _bulk_arguments(component, vrs, n, buf) -> tuple:
        return component, vrs, n, buf

    @staticmethod
    def _call_name(direction: str, kind: str) -> str:
        return f"{direction.lower()}{kind}"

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
        """fmi2DoStep / fmi3DoStep, straight to the C function with its arguments made at the first step
        (fmpy's wrapper converts and checks each argument in Python: 2 us a call)."""
        if self._step is None:
            self._step = self._step_call()
        function, args, at, length = self._step
        at.value = time
        length.value = step
        status = function(*args)
        if status > fmi2Warning:
            raise self.step_failed(time, status)
        self.time = time + step

    def step_failed(self, time: float, status: int) -> FmuCallError:
        """The FmuCallError of a doStep from `time` returning `status`; the instance's time is then `time`."""
        self.time = time
        return self._failed("doStep", FMICallException(f"{self._PREFIX}DoStep", status))

    def native_step(self) -> tuple[int, int, bool]:
        """(the address of fmi2DoStep or fmi3DoStep, the component's, whether FMI 3.0), for a loop in C that
        calls doStep as do_step does (orchestrator/coupling.py)."""
        if self._step is None:
            self._step = self._step_call()
        function, args, _, _ = self._step
        return ctypes.cast(function, ctypes.c_void_p).value, args[0].value, self._PREFIX == "fmi3"

    def _step_call(self) -> tuple:
        """(untyped fmi2DoStep, its arguments, the c_double of the time, the one of the step)."""
        at, length = fmi2Real(), fmi2Real()
        return (_untyped(self._fmu.dll.fmi2DoStep),
                (ctypes.c_void_p(self._fmu.component), at, length, fmi2Boolean(fmi2True)), at, length)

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


_UNTYPED = ctypes.CFUNCTYPE(ctypes.c_int)   # returns an FMI status; its arguments are passed as given


def _untyped(function) -> Callable:
    """The C function `function` (fmpy's, with argtypes) called without ctypes' argument conversion: every
    argument must then be a ctypes object of the parameter's exact type."""
    return _UNTYPED(ctypes.cast(function, ctypes.c_void_p).value)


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

    _SLAVE = FMU3CachedSlave
    _PREFIX = "fmi3"
    _PLATFORM = fmpy.platform_tuple   # x86_64-linux...
    _VR = fmi3ValueReference

    def _instantiate(self, logging_on: bool) -> None:
        self._fmu.instantiate(loggingOn=logging_on, logMessage=self._log3)

    def _log3(self, environment, status, category, message):
        self.messages.append((int(status), message.decode("utf-8", "replace")))

    def set(self, name: str, value: Any) -> None:
        """One variable in its FMI 3.0 type; an array variable (the controller's gain_table) takes a sequence
        or numpy array of its size, in row-major order (the FMU checks the count)."""
        var = self._variable(name)
        kind = var.fmi3_type
        convert = _FMI3_CONVERT.get(kind, int)
        setter = getattr(self._fmu, f"set{kind}")
        if var.dimensions:
            values = [convert(x) for x in np.asarray(value).reshape(-1).tolist()]
        else:
            if kind == "Boolean" and type(value).__name__ not in ("bool", "bool_"):  # bool("no") is True
                raise FmuCallError(f"{self.name}: {name} is a Boolean; {value!r} is not true or false")
            values = [convert(value)]
        self._call(f"set{kind}({name})", lambda: setter([var.valueReference], values))

    def get(self, name: str) -> Any:
        var = self._variable(name)
        getter = getattr(self._fmu, f"get{var.fmi3_type}")
        return self._call(f"get{var.fmi3_type}({name})", lambda: getter([var.valueReference]))[0]

    def _bulk_type(self, var) -> str:
        if var.fmi3_type not in _FMI3_CTYPES:
            raise FmuCallError(f"{self.name}: {var.name} is a {var.fmi3_type}; only numeric and Boolean "
                               f"variables are read and written in bulk")
        return var.fmi3_type

    @staticmethod
    def _bulk_ctype(kind: str):
        return _FMI3_CTYPES[kind]

    @staticmethod
    def _bulk_arguments(component, vrs, n, buf) -> tuple:
        return component, vrs, n, buf, n   # nValues = nValueReferences: scalars

    @staticmethod
    def _call_name(direction: str, kind: str) -> str:
        return f"fmi3{direction}{kind}"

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

    def _step_call(self) -> tuple:
        """(untyped fmi3DoStep, its arguments, the time's and the step's c_double): its four out-arguments
        made once (no event mode, no early return: they stay false)."""
        at, length = fmi3Float64(), fmi3Float64()
        out = (byref(x) for x in (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()))
        return (_untyped(self._fmu.dll.fmi3DoStep),
                (ctypes.c_void_p(self._fmu.component), at, length, fmi3Boolean(True), *out), at, length)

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
