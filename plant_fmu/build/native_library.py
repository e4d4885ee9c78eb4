"""The native plant core (plant_fmu/native/plant.h) from Python through ctypes: for tests and benchmarks.

    lib = NativeLibrary(native_plant.build(outdir))
    plant = lib.create("hypothetical-sub", integration_step=0.1)
    plant.step(t, 0.5, (stern_order, bow_order, rudder_order, command_speed))
    plant.outputs()  # {name: value} in the variable table's order

A refusal of the core is a NativePlantError with its status and message; nothing here checks a value
itself, so a test of a refusal tests the C.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from fmu_common.errors import ProjectError
from fmu_common.variables import Kind
from plant_fmu.build.native_plant import PARAM_STRING_SIZE, core_parameters

N_BODY, N_STATE, N_INPUTS, N_COMMANDS = 12, 21, 4, 7
MESSAGE_SIZE = 1024
STATUS = {0: "PLANT_OK", 1: "PLANT_BAD_ARGUMENT", 2: "PLANT_BAD_STEP", 3: "PLANT_NONFINITE"}


class NativePlantError(ProjectError):
    """The core refused a call; `status` is the PlantStatus name (PLANT_BAD_ARGUMENT, ...)."""

    def __init__(self, status: str, message: str):
        super().__init__(message)
        self.status = status


# the ctypes twin of native_plant.PARAM_C_TYPES
_CTYPES = {Kind.REAL: ctypes.c_double, Kind.INTEGER: ctypes.c_int, Kind.BOOLEAN: ctypes.c_int,
           Kind.STRING: ctypes.c_char * PARAM_STRING_SIZE}
PARAM_KINDS = {v.name: v.kind for v in core_parameters()}


class PlantParams(ctypes.Structure):
    """plant_params.h's struct, from the same table (native_plant.core_parameters)."""
    _fields_ = [(v.name, _CTYPES[v.kind]) for v in core_parameters()]


_Doubles = ctypes.POINTER(ctypes.c_double)


class NativeLibrary:
    """The shared library built by plant_fmu.build.native_plant.build."""

    def __init__(self, path: str | Path):
        lib = ctypes.CDLL(str(path))
        sig = {
            "plant_default_params": (None, [ctypes.POINTER(PlantParams)]),
            "plant_create": (ctypes.c_void_p, [ctypes.c_char_p, ctypes.POINTER(PlantParams), ctypes.c_char_p,
                                               ctypes.c_size_t]),
            "plant_free": (None, [ctypes.c_void_p]),
            "plant_step": (ctypes.c_int, [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, _Doubles,
                                          ctypes.c_char_p, ctypes.c_size_t]),
            "plant_set_commands": (ctypes.c_int, [ctypes.c_void_p, _Doubles, ctypes.c_char_p, ctypes.c_size_t]),
            "plant_outputs": (None, [ctypes.c_void_p, _Doubles]),
            "plant_output_count": (ctypes.c_int, []),
            "plant_output_name": (ctypes.c_char_p, [ctypes.c_int]),
            "plant_get_state": (None, [ctypes.c_void_p, _Doubles]),
            "plant_set_state": (ctypes.c_int, [ctypes.c_void_p, _Doubles, ctypes.c_char_p, ctypes.c_size_t]),
            "plant_derivatives": (None, [ctypes.c_void_p, _Doubles, _Doubles, _Doubles]),
            "plant_derivatives_at": (None, [ctypes.c_void_p, ctypes.c_double, _Doubles, _Doubles, _Doubles]),
            "plant_vehicle_count": (ctypes.c_int, []),
            "plant_vehicle_name": (ctypes.c_char_p, [ctypes.c_int]),
            "plant_default_vehicle": (ctypes.c_char_p, []),
            "plant_sensor_measure": (ctypes.c_double, [ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                                       ctypes.c_long, ctypes.c_int, ctypes.c_ulonglong]),
        }
        for name, (restype, argtypes) in sig.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = restype, argtypes
        self.lib = lib
        self.output_names = tuple(lib.plant_output_name(i).decode() for i in range(lib.plant_output_count()))
        self.vehicles = tuple(lib.plant_vehicle_name(i).decode() for i in range(lib.plant_vehicle_count()))
        self.default_vehicle = lib.plant_default_vehicle().decode()

    def sensor_measure(self, true: float, std: float, bias: float, seed: int, channel: int, index: int) -> float:
        """plant_sensor_measure: the C twin of plant_fmu.sensors.Sensor.measure."""
        return self.lib.plant_sensor_measure(true, std, bias, seed, channel, index)

    def default_params(self) -> PlantParams:
        params = PlantParams()
        self.lib.plant_default_params(ctypes.byref(params))
        return params

    def create(self, vehicle: str | None = None, **params) -> "NativePlant":
        """A plant; keyword arguments override the default parameters (plane_limits as a bool, spectrum a
        str, sea_state and wave_seed integers)."""
        p = self.default_params()
        for key, value in params.items():
            if key not in PARAM_KINDS:
                raise TypeError(f"unknown parameter {key!r}")
            kind = PARAM_KINDS[key]
            if kind is Kind.STRING:
                value = value.encode()
            elif kind is Kind.REAL:
                value = float(value)
            else:
                value = int(value)
            setattr(p, key, value)
        msg = ctypes.create_string_buffer(MESSAGE_SIZE)
        handle = self.lib.plant_create(None if vehicle is None else vehicle.encode(), ctypes.byref(p), msg,
                                       MESSAGE_SIZE)
        if not handle:
            raise NativePlantError("NULL", msg.value.decode())
        return NativePlant(self, handle)


class NativePlant:
    """One instance of the core; freed by close() or when collected."""

    def __init__(self, library: NativeLibrary, handle: int):
        self._lib = library.lib
        self._names = library.output_names
        self._handle = ctypes.c_void_p(handle)
        self._msg = ctypes.create_string_buffer(MESSAGE_SIZE)
        self._orders = (ctypes.c_double * N_INPUTS)()
        self._out = (ctypes.c_double * len(self._names))()

    def close(self) -> None:
        if self._handle:
            self._lib.plant_free(self._handle)
            self._handle = None

    def __del__(self):
        self.close()

    def _check(self, status: int) -> None:
        if status != 0:
            raise NativePlantError(STATUS.get(status, str(status)), self._msg.value.decode())

    def step(self, t: float, h: float, inputs) -> None:
        """One communication step with (stern, bow, rudder order, command speed) held."""
        self._orders[:] = [float(x) for x in inputs]
        self._check(self._lib.plant_step(self._handle, t, h, self._orders, self._msg, MESSAGE_SIZE))

    def set_commands(self, trim_pump: float = 0.0, ballast_pump: float = 0.0, flooding_rate: float = 0.0,
                     blow: bool = False, jammed: tuple[bool, bool, bool] = (False, False, False)) -> None:
        """plant_set_commands: the ballast orders and the jams held from now on."""
        buf = (ctypes.c_double * N_COMMANDS)(trim_pump, ballast_pump, flooding_rate, float(blow),
                                             *(float(j) for j in jammed))
        self._check(self._lib.plant_set_commands(self._handle, buf, self._msg, MESSAGE_SIZE))

    def output_values(self) -> list[float]:
        self._lib.plant_outputs(self._handle, self._out)
        return list(self._out)

    def outputs(self) -> dict[str, float]:
        return dict(zip(self._names, self.output_values()))

    def get_state(self) -> list[float]:
        buf = (ctypes.c_double * N_STATE)()
        self._lib.plant_get_state(self._handle, buf)
        return list(buf)

    def set_state(self, state) -> None:
        buf = (ctypes.c_double * N_STATE)(*[float(x) for x in state])
        self._check(self._lib.plant_set_state(self._handle, buf, self._msg, MESSAGE_SIZE))

    def derivatives(self, body, inputs, t: float | None = None) -> list[float]:
        """The calm equations (t None: plant_derivatives), or with the sea at time t (plant_derivatives_at)."""
        x = (ctypes.c_double * N_BODY)(*[float(v) for v in body])
        u = (ctypes.c_double * N_INPUTS)(*[float(v) for v in inputs])
        dot = (ctypes.c_double * N_BODY)()
        if t is None:
            self._lib.plant_derivatives(self._handle, x, u, dot)
        else:
            self._lib.plant_derivatives_at(self._handle, float(t), x, u, dot)
        return list(dot)
