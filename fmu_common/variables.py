"""One table of FMU variables: name, type, causality, unit and start value, declared once.

Each FMU keeps a tuple of :class:`Var` rows (plant_fmu/variables.py, controller_fmu/variables.py). The same
rows register the variables with pythonfmu and check every value set (`register`), drive the
`modelDescription.xml` patch (units, display units, min/max, InitialUnknowns: fmu_common.model_description)
and give the variable table in each FMU's README (`markdown_table`, written by `python gendocs.py --write`
and compared by tests/test_docs.py). The orchestrator pairs equal names as the built FMUs declare them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any, Callable

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String

from fmu_common.errors import InputError


class Kind(Enum):
    REAL = "Real"
    INTEGER = "Integer"
    BOOLEAN = "Boolean"
    STRING = "String"


class Causality(Enum):
    PARAMETER = "parameter"
    INPUT = "input"
    OUTPUT = "output"


@dataclass(frozen=True)
class Var:
    """One FMU variable. `unit` is an SI unit of fmu_common.units.SI_UNITS; `display` one of its display
    units there."""

    name: str
    kind: Kind
    causality: Causality
    start: Any
    description: str
    unit: str | None = None
    display: str | None = None
    tunable: bool = False  # parameters only: may change during the run
    minimum: float | None = None
    maximum: float | None = None
    # FMI 3.0 builds only: the integer width where the value has one (the 8080's words "UInt16", its cycle
    # counts "UInt64", ...); None: Float64 / Int32 / Boolean / String by `kind` (fmu_common/build/fmi3.py)
    fmi3_type: str | None = None

    @property
    def variability(self) -> Fmi2Variability:
        if self.causality is Causality.PARAMETER:
            return Fmi2Variability.tunable if self.tunable else Fmi2Variability.fixed
        if self.kind is Kind.REAL:
            return Fmi2Variability.continuous
        return Fmi2Variability.discrete

    def check(self, value: Any) -> Any:
        """The value converted to the variable's type, or an InputError naming the variable."""
        if self.kind is Kind.REAL:
            value = float(value)
            if not math.isfinite(value):
                raise InputError(f"{self.causality.value} '{self.name}' must be finite, got {value!r}")
            unit = f" {self.unit}" if self.unit not in (None, "1") else ""  # no "= 12.0 1 is above"
            if self.minimum is not None and value < self.minimum:
                raise InputError(f"{self.causality.value} '{self.name}' = {value!r}{unit} "
                                 f"is below its minimum {self.minimum!r}{unit}")
            if self.maximum is not None and value > self.maximum:
                raise InputError(f"{self.causality.value} '{self.name}' = {value!r}{unit} "
                                 f"is above its maximum {self.maximum!r}{unit}")
            return value
        if self.kind is Kind.INTEGER:
            return int(value)
        if self.kind is Kind.BOOLEAN:
            return bool(value)
        return str(value)


_PYTHONFMU_TYPE = {Kind.REAL: Real, Kind.INTEGER: Integer, Kind.BOOLEAN: Boolean, Kind.STRING: String}
_PYTHONFMU_CAUSALITY = {Causality.PARAMETER: Fmi2Causality.parameter, Causality.INPUT: Fmi2Causality.input,
                        Causality.OUTPUT: Fmi2Causality.output}


def register(slave, table: tuple[Var, ...], refuse: Callable[[str, str | None], None]) -> None:
    """Register every row of `table` on a pythonfmu slave whose attributes carry the same names.

    Inputs and parameters are checked on every set. A bad value is refused: the attribute keeps its last
    good value and `refuse(name, message)` is called; a good value calls `refuse(name, None)`. Nothing is
    raised (see fmu_common.slave_base for why).
    """
    for var in table:
        setattr(slave, var.name, var.start)
        setter = None
        if var.causality is not Causality.OUTPUT:
            setter = _checked_setter(slave, var, refuse)
        cls = _PYTHONFMU_TYPE[var.kind]
        slave.register_variable(cls(var.name, causality=_PYTHONFMU_CAUSALITY[var.causality],
                                    variability=var.variability, description=var.description,
                                    setter=setter))


def _checked_setter(slave, var: Var, refuse: Callable[[str, str | None], None]):
    def setter(value):
        try:
            checked = var.check(value)
        except (InputError, TypeError, ValueError) as exc:
            refuse(var.name, str(exc))
            return
        setattr(slave, var.name, checked)
        refuse(var.name, None)
    return setter


def by_name(table: tuple[Var, ...]) -> dict[str, Var]:
    return {v.name: v for v in table}


def markdown_table(table: tuple[Var, ...]) -> str:
    """The variable table as Markdown, for the docs (gendocs.py)."""
    lines = ["| name | causality | type | unit | start | range | description |",
             "|---|---|---|---|---|---|---|"]
    for v in table:
        unit = v.unit or ""
        if v.display:
            unit += f" (shown in {v.display})"
        if v.minimum is not None and v.maximum is not None:
            bounds = f"{v.minimum!r} .. {v.maximum!r}"
        elif v.minimum is not None:
            bounds = f">= {v.minimum!r}"
        elif v.maximum is not None:
            bounds = f"<= {v.maximum!r}"
        else:
            bounds = ""
        cells = [f"`{v.name}`", v.causality.value, v.kind.value, unit, repr(v.start), bounds, v.description]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)
