"""One FMU through fmpy's low-level FMU2Slave, by variable name, keeping every log message.

The native-FMU tests call the raw FMI functions to see each status (orchestrator.fmu_instance.FmuInstance
turns a failed call into an exception, and would hide the status): this is that thin wrapper, once for both.
"""

from __future__ import annotations

from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE


def value_references(table) -> tuple[dict[str, int], dict[str, str]]:
    """({name: value reference}, {name: FMI type}) of a variable table (references are table positions)."""
    return {v.name: i for i, v in enumerate(table)}, {v.name: v.kind.value for v in table}


class LoggingSlave:
    """An instance of `fmu`; a subclass sets `table`, the FMU's variable table. The native FMUs log errors
    without loggingOn, so every message is kept (with the host's %% doubling undone)."""

    table: tuple = ()
    _dirs: dict[Path, str] = {}   # one unzipped copy per FMU file for the whole session

    def __init__(self, fmu: Path, name: str = "s", resource_uri: str | None = None):
        self.vr, self.kind = value_references(self.table)
        md = read_model_description(str(fmu))
        if fmu not in self._dirs:
            self._dirs[fmu] = extract(str(fmu))
        self.messages: list[str] = []
        self._callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, cat, msg: self.messages.append(msg.decode().replace("%%", "%")))
        self._callbacks.logger = self._logger
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dirs[fmu],
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        if resource_uri is not None:  # fmpy always passes Path.as_uri(); other hosts spell it differently
            original = self.fmu.fmi2Instantiate
            self.fmu.fmi2Instantiate = lambda n, k, g, r, *rest: original(n, k, g, resource_uri.encode(), *rest)
        self.fmu.instantiate(callbacks=self._callbacks)

    def start(self, **parameters) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**parameters)
        self.fmu.exitInitializationMode()

    def set(self, **values) -> None:
        for name, value in values.items():
            getattr(self.fmu, "set" + self.kind[name])([self.vr[name]], [value])

    def get(self, name):
        return getattr(self.fmu, "get" + self.kind[name])([self.vr[name]])[0]

    def outputs(self) -> tuple:
        return tuple(self.get(v.name) for v in self.table if v.causality.value == "output")

    def step(self, t: float, h: float = 0.5) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self) -> None:
        self.fmu.freeInstance()
