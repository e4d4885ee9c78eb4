"""The native plant core: C generated from the term table and the vehicle files, built into a shared library.

    python -m plant_fmu.build.native_plant generate OUTDIR [--vehicle FILE.toml ...]
    python -m plant_fmu.build.native_plant build OUTDIR [--vehicle FILE.toml ...] [--cc gcc] [--platform P]

`generate` writes three files into OUTDIR/generated/, each with a banner saying so:
- plant_model.c: per vehicle one derivative function, plant_fmu.equations.statements(vehicle) printed in
  C by the printer below (the Python back end prints the same statements with equations.python_source),
  so C and Python compute the same floating-point operations in the same order; per vehicle the sea's hull
  constants (wave_forces.HullStrips); the vehicle table (name, actuator data, hull, g); the output table
  (the FMU's outputs in the variable table's order, each an index into the flat state);
- plant_generated.h: the bounds the Python slave checks (plant_fmu.variables, plant_fmu.integrator),
  the parameters' start values, the equations' named constants, the sea's table (plant_fmu.seaway) and
  SplitMix64's constants (plant_fmu.splitmix);
- plant_params.h: the PlantParams struct of plant.h's API and the list of its fields (PLANT_PARAMETERS),
  from the variable table's parameters.
`build` also compiles them with the hand-written core (plant_fmu/native/*.c: integrator, actuators, C API
plant.h) into OUTDIR/libsubmarine_plant.so (.dll with --platform x86_64-windows).

Constants are inlined per vehicle, as in the generated Python: the zero terms disappear, the compiler sees
numbers, and each literal is Python's repr of the very double the Python back end multiplies by (repr
round-trips), so the two back ends cannot differ in a constant. Every bundled vehicle is compiled in and
selected at run time by name; a user's vehicle file is compiled in by --vehicle (selected by its file
name without .toml), since the core reads no file at run time.
"""

from __future__ import annotations

import argparse
import ast
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from fmu_common.build.platforms import TARGETS, Target, host_target
from fmu_common.errors import ProjectError
from fmu_common.files import atomic_write
from fmu_common.variables import Causality, Kind, Var
from plant_fmu import ballast, seaway, sensors, splitmix
from plant_fmu.dynamics import STATE_NAMES
from plant_fmu.equations import (
    CONSTANTS, EXPRESSION_FUNCTIONS, Add, Comment, Let, Result, Scope, Sum, When, statements,
)
from plant_fmu.integrator import MAX_STEP, MAX_SUBSTEPS
from plant_fmu.terms import EQUATIONS
from plant_fmu.variables import PLANT_VARIABLES
from plant_fmu.vehicle import DEFAULT_VEHICLE, VEHICLE_DIR, Vehicle, bundled_vehicles, load_vehicle
from plant_fmu.wave_forces import HullStrips

NATIVE_DIR = Path(__file__).resolve().parents[1] / "native"
HAND_WRITTEN = ("actuators.c", "ballast.c", "format.c", "integrator.c", "plant.c", "seaway.c", "sensors.c")
LIBRARY = "libsubmarine_plant.so"
# The generated files go into this folder of the output (and of a native FMU's sources/); every #include
# names a file relative to the sources' root, so the hand-written files include "generated/...".
GENERATED_DIR = "generated"
# -std=c99 and -ffp-contract=off: gcc must not fuse a * b + c into one multiply-add (its GNU default may), the C
# rounds after every operation as Python does. -fvisibility=hidden: only plant.h's API is exported, so an
# internal name cannot be bound to a same-named function of another library in the process.
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-ffp-contract=off", "-fvisibility=hidden", "-Wall", "-Wextra")

# The flat state of the C core: the 12 body states, the 3 surface positions, the ballast's 6 stores.
FLAT_STATE = STATE_NAMES + ("stern_plane", "bow_plane", "rudder") + ballast.STORE_NAMES
# Outputs the slave publishes under another name (SubmarinePlant._publish).
OUTPUT_ALIASES = {"speed": "u", "heave_velocity": "w", "pitch_rate": "q"}


class NativeBuildError(ProjectError):
    """The native plant cannot be generated or compiled; the message says why."""


def c_number(x: float) -> str:
    """A double as a C literal that reads back as the same double (Python's repr round-trips)."""
    x = float(x)
    if not math.isfinite(x):
        raise NativeBuildError(f"constant {x!r} cannot be written as a C literal")
    return repr(x)


def c_macro_number(x: float) -> str:
    """c_number in parentheses when negative, for a macro's body."""
    text = c_number(x)
    return f"({text})" if text.startswith("-") else text


def c_string(text: str) -> str:
    """A C string literal for text (printable ASCII as is, everything else escaped)."""
    out = []
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 32 <= byte < 127 and ch != "?":  # '?' escaped against trigraphs
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def c_comment(text: str) -> str:
    """Text safe inside /* */."""
    return text.replace("*/", "* /")


def c_identifier(name: str) -> str:
    return "".join(ch if ch.isalnum() and ch.isascii() else "_" for ch in name)


# ------------------------------------------------------------------ the C printer of plant_fmu.equations

_C_RENAMED = {"abs": "fabs"}   # the C name of an equations.EXPRESSION_FUNCTIONS function, where it differs
_C_BINARY = {ast.Add: ("+", 1), ast.Sub: ("-", 1), ast.Mult: ("*", 2), ast.Div: ("/", 2)}
_C_COMPARE = {ast.Gt: ">", ast.GtE: ">=", ast.Lt: "<", ast.LtE: "<="}
_ATOM, _UNARY = 4, 3   # precedences above the binary operators'


def c_expression(text: str) -> str:
    """An expression of plant_fmu.equations in C, parenthesised so that C groups every operation as Python
    does (both are left-associative with the same precedences); a construct of another kind is refused."""
    return _c_node(ast.parse(text, mode="eval").body)[0]


def _c_node(node: ast.expr) -> tuple[str, int]:
    """(C text, its precedence)."""
    if isinstance(node, ast.Constant) and type(node.value) is float:
        return c_number(node.value), _ATOM
    if isinstance(node, ast.Name):
        return (f"PLANT_{node.id}" if node.id in CONSTANTS else node.id), _ATOM
    if (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and isinstance(node.slice, ast.Constant)
            and type(node.slice.value) is int):
        return f"{node.value.id}[{node.slice.value}]", _ATOM
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in EXPRESSION_FUNCTIONS
            and len(node.args) == 1 and not node.keywords):
        return f"{_C_RENAMED.get(node.func.id, node.func.id)}({_c_node(node.args[0])[0]})", _ATOM
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        text, prec = _c_node(node.operand)
        return "-" + (text if prec >= _UNARY and not text.startswith("-") else f"({text})"), _UNARY
    if isinstance(node, ast.BinOp) and type(node.op) in _C_BINARY:
        symbol, prec = _C_BINARY[type(node.op)]
        left, lp = _c_node(node.left)
        right, rp = _c_node(node.right)
        left = left if lp >= prec else f"({left})"
        right = right if rp > prec else f"({right})"   # a - (b - c): the right operand keeps its parentheses
        return f"{left} {symbol} {right}", prec
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _C_COMPARE:
        return f"{_c_node(node.left)[0]} {_C_COMPARE[type(node.ops[0])]} {_c_node(node.comparators[0])[0]}", 0
    if isinstance(node, ast.IfExp):
        return f"({_c_node(node.test)[0]} ? {_c_node(node.body)[0]} : {_c_node(node.orelse)[0]})", _ATOM
    raise NativeBuildError(f"no C form for the expression {ast.unparse(node)!r}")


def _sum(lhs: str, parts: list[tuple[str, str]], indent: str) -> list[str]:
    """`lhs = a + b + ...` one term a line, each with its comment; "0.0" when there is none."""
    if not parts:
        return [f"{indent}{lhs} = 0.0;"]
    width = max(len(p) for p, _ in parts)
    lines = [f"{indent}{lhs} ="]
    for i, (part, comment) in enumerate(parts):
        lead = "      " if i == 0 else "    + "
        end = ";" if i == len(parts) - 1 else ""
        lines.append(f"{indent}{lead}{part}{end}{' ' * (width - len(part) + (1 if end else 2))}/* {c_comment(comment)} */")
    return lines


def c_statements(body, indent: str = "    ") -> list[str]:
    """plant_fmu.equations statements as C: a Let is a const local, a Sum a local later statements add to,
    the Result is written into dot[]."""
    lines = []
    for s in body:
        if isinstance(s, Comment):
            lines += ["", f"{indent}/* {c_comment(s.text)} */"]
        elif isinstance(s, Let):
            lines.append(f"{indent}const double {s.name} = {c_expression(s.expr)};")
        elif isinstance(s, Sum):
            lines += _sum(f"double {s.name}", [(c_expression(p), c) for p, c in s.parts], indent)
        elif isinstance(s, Add):
            lines.append(f"{indent}{s.target} {s.op}= {c_expression(s.expr)};")
        elif isinstance(s, When):
            lines += [f"{indent}if ({c_expression(s.test)}) {{", *c_statements(s.body, indent + "    "), f"{indent}}}"]
        elif isinstance(s, Scope):
            lines += [f"{indent}{{", *c_statements(s.body, indent + "    "), f"{indent}}}"]
        elif isinstance(s, Result):
            lines += [f"{indent}dot[{i}] = {c_expression(e)};" for i, e in enumerate(s.exprs)]
        else:
            raise NativeBuildError(f"not a plant statement: {s!r}")
    return lines


def vehicle_rhs(vehicle: Vehicle, ident: str) -> list[str]:
    """The C derivative function of one vehicle: plant_fmu.equations.statements(vehicle) printed in C."""
    return [
        f"/* {c_comment(vehicle.name)}: {c_comment(vehicle.description)}",
        f" * generated from {c_comment(vehicle.path.name)} */",
        f"static void rhs_{ident}(const double state[PLANT_N_BODY], const double inputs[PLANT_N_INPUTS],",
        f"{' ' * (len(ident) + 17)}double dot[PLANT_N_BODY])",
        "{",
        *c_statements(statements(vehicle))[1:],   # no blank line after the brace
        "}",
    ]


def vehicle_hull(vehicle: Vehicle, ident: str) -> list[str]:
    """The sea's constants of one vehicle's hull (wave_forces.HullStrips, the very doubles the Python
    plant uses) as `static const PlantHull hull_<ident>`; nothing for a vehicle without cross-flow data."""
    if vehicle.cross_flow is None:
        return []
    hull = HullStrips(vehicle)
    line = hull.line
    gaps = line.spacings

    def numbers(name: str, values) -> str:
        return f"static const double {name}_{ident}[] = {{{', '.join(c_number(v) for v in values)}}};"

    def integers(name: str, values) -> str:
        return f"static const int {name}_{ident}[] = {{{', '.join(str(v) for v in values)}}};"

    inverse = [[0.0] * 6 for _ in range(6)]
    for i, row in enumerate(hull.inverse_mass):
        for c, n in row:
            inverse[i][EQUATIONS.index(n)] = c
    lines = [
        f"/* {c_comment(vehicle.name)}: the sea's hull constants (plant_fmu/wave_forces.py HullStrips) */",
        numbers("hull_x", hull.x), numbers("hull_cx", hull.cx), numbers("hull_cy", hull.cy),
        numbers("hull_cz", hull.cz),
        numbers("hull_drag_cy", [cy for _, cy, _ in hull.drag]), numbers("hull_drag_cz", [cz for _, _, cz in hull.drag]),
        numbers("hull_mean", hull.mean_weights),
        integers("hull_up", line.ascending[0]),
        integers("hull_up_gap", [-1] + [gaps.index(g) for g in line.ascending[1][1:]]),
        integers("hull_down", line.descending[0]),
        integers("hull_down_gap", [-1] + [gaps.index(g) for g in line.descending[1][1:]]),
        numbers("hull_gaps", gaps or [0.0]),
        numbers("hull_buoyancy", hull.buoyancy), numbers("hull_semi_height", hull.semi_height),
        f"static const PlantHull hull_{ident} = {{",
        f"    {len(hull.x)}, hull_x_{ident}, hull_cx_{ident}, hull_cy_{ident}, hull_cz_{ident},",
        f"    hull_drag_cy_{ident}, hull_drag_cz_{ident}, hull_mean_{ident},",
        "    " + ", ".join(c_number(hull.lift[n]) for n in ("Yv", "Nv", "Zw", "Mw")) + ",",
        "    {" + ", ".join("{" + ", ".join(c_number(c) for c in row) + "}" for row in inverse) + "},",
        f"    hull_up_{ident}, hull_up_gap_{ident}, hull_down_{ident}, hull_down_gap_{ident},",
        f"    {len(gaps)}, hull_gaps_{ident},",
        f"    {c_number(hull.centre_z)}, hull_buoyancy_{ident}, hull_semi_height_{ident},",
        f"    {c_number(hull.reach)}, {c_number(hull.top)},",
        "};",
        "",
    ]
    return lines


def vehicle_ballast(vehicle: Vehicle, ident: str) -> list[str]:
    """The ballast constants of one vehicle (ballast.Ballast's attributes, the very doubles the Python
    plant uses) as `static const PlantBallast ballast_<ident>`."""
    b = ballast.Ballast(vehicle)
    n = len(b.tanks)
    tanks = [f"{{{c_number(t.x)}, {c_number(t.y)}, {c_number(t.z)}, {c_number(t.capacity)}, {c_number(t.trimmed)}}}"
             for t in b.tanks] or ["{0.0, 0.0, 0.0, 0.0, 0.0}"]
    system = ([b.bank_pressure_per_kg, b.rated_drive, b.air_per_water_pascal, b.sea_pressure_per_m]
              if n else [0.0, 0.0, 0.0, 0.0])
    rows = b.inverse_mass
    coef = ["{" + ", ".join(c_number(c) for c, _ in row) + "}" if row else "{0.0}" for row in rows]
    eqs = ["{" + ", ".join(str(EQUATIONS.index(e)) for _, e in row) + "}" if row else "{0}" for row in rows]
    return [
        f"/* {c_comment(vehicle.name)}: the ballast constants (plant_fmu/ballast.py Ballast) */",
        f"static const PlantBallast ballast_{ident} = {{",
        f"    {n}, {{{', '.join(tanks)}}},",
        "    " + ", ".join(c_number(r) for r in b.rates) + ",",
        "    " + ", ".join(c_number(v) for v in system) + ",",
        "    {" + ", ".join(c_number(s) for s in b.start) + "},",
        "    " + ", ".join(c_number(v) for v in (b.g, b.xb, b.yb, b.zb, b.own_weight, b.own_moment)) + ",",
        "    {" + ", ".join(str(len(row)) for row in rows) + "},",
        "    {" + ", ".join(coef) + "},",
        "    {" + ", ".join(eqs) + "},",
        "};",
        "",
    ]


def vehicle_files(extra: tuple[str | Path, ...] = ()) -> list[tuple[str, Path]]:
    """(name, file) of the vehicles to compile in: every bundled one, then each extra file by its stem."""
    chosen = [(name, VEHICLE_DIR / f"{name}.toml") for name in bundled_vehicles()]
    for spec in extra:
        path = Path(spec).expanduser()
        if not path.is_file():
            raise NativeBuildError(f"--vehicle {str(spec)!r}: no such file")
        name = path.stem
        if name in {n for n, _ in chosen}:
            raise NativeBuildError(f"--vehicle {str(spec)!r}: a vehicle named {name!r} is already compiled in; "
                                   f"rename the file")
        chosen.append((name, path.resolve()))
    return chosen


def model_source(vehicles: list[tuple[str, Vehicle]]) -> str:
    """plant_model.c for these (name, vehicle) pairs."""
    body = [
        "/* GENERATED by plant_fmu/build/native_plant.py from plant_fmu/equations.py and the vehicle files:",
        " * do not edit. Each derivative function prints equations.statements(vehicle) in C, as",
        " * equations.python_source prints them in Python, so both back ends round the same operations the",
        " * same way. */",
        "#include <math.h>",
        "#include <stddef.h>",
        "",
        '#include "generated/plant_generated.h"',
        '#include "model.h"',
        "",
    ]
    idents = []
    for name, vehicle in vehicles:
        ident = c_identifier(name) + f"_{len(idents)}"
        idents.append(ident)
        body += vehicle_rhs(vehicle, ident) + [""] + vehicle_hull(vehicle, ident) + vehicle_ballast(vehicle, ident)
    body += ["/* name, vehicle file, derivatives; stern-plane, bow-plane and rudder rate (rad/s), dead zone and",
             "   plane limit (rad): the file's actuator data, which the parameters may override; the sea's hull",
             "   constants (NULL: no cross-flow stations) and gravity (m/s^2); the ballast constants */",
             "const PlantVehicle plant_vehicles[] = {"]
    for (name, v), ident in zip(vehicles, idents):
        body += [f"    {{{c_string(name)}, {c_string(v.path.name)}, rhs_{ident},",
                 f"     {c_number(v.stern_plane_rate)}, {c_number(v.bow_plane_rate)}, {c_number(v.rudder_rate)}, "
                 f"{c_number(v.dead_zone)}, {c_number(v.plane_limit)},",
                 f"     {'&hull_' + ident if v.cross_flow is not None else 'NULL'}, {c_number(v.g)}, &ballast_{ident}}},"]
    outputs = output_table()
    body += [
        "};",
        f"const int plant_vehicles_count = {len(vehicles)};",
        f"const char *const plant_default_vehicle_name = {c_string(DEFAULT_VEHICLE)};",
        "",
        "/* The FMU's outputs in plant_fmu/variables.py's order; the index is into (body, surfaces). */",
        "const char *const plant_output_names[] = {",
        *[f"    {c_string(n)}," for n, _ in outputs],
        "};",
        "const int plant_output_index[] = {" + ", ".join(str(i) for _, i in outputs) + "};",
        f"const int plant_outputs_count = {len(outputs)};",
    ]
    return "\n".join(body) + "\n"


# Outputs the FMU glue (plant_fmu.c) publishes itself: the sensors need the count of completed doSteps, which
# the glue keeps (plant_sensor_measure computes them).
SENSOR_OUTPUTS = {"measured_depth": "depth", "measured_pitch": "pitch"}   # output: the sensors.CHANNELS name
NOT_FROM_CORE = tuple(SENSOR_OUTPUTS)
# Outputs the core computes rather than copies from the state: index -1, -2, -3 in the output table.
COMPUTED_OUTPUTS = ("wave_elevation", "excess_weight", "excess_moment")


# Parameters the FMU glue keeps itself rather than passing to the core in PlantParams: the vehicle (a name,
# plant_create's own argument) and the sensors' (the glue draws the measured outputs).
GLUE_PARAMETERS = ("vehicle", "depth_noise", "pitch_noise", "depth_bias", "pitch_bias", "noise_seed")
# The C type of each kind of parameter in PlantParams; a String is a char array of PARAM_STRING_SIZE.
PARAM_C_TYPES = {Kind.REAL: "double", Kind.INTEGER: "int", Kind.BOOLEAN: "int"}
PARAM_STRING_SIZE = 32


def core_parameters() -> list[Var]:
    """The variable table's parameters the core takes (PlantParams), in the table's order."""
    return [v for v in PLANT_VARIABLES if v.causality is Causality.PARAMETER and v.name not in GLUE_PARAMETERS]


def params_header() -> str:
    """plant_params.h: the PlantParams struct (plant.h's API) and PLANT_PARAMETERS, the list of its fields
    by kind as an X-macro (plant.c fills the defaults and checks the bounds with it)."""
    fields = []
    for v in core_parameters():
        unit = f"{v.unit}: " if v.unit not in (None, "1") else ""
        comment = f"/* {c_comment(unit + v.description)} */"
        if v.kind is Kind.STRING:
            fields.append(f"    char {v.name}[{PARAM_STRING_SIZE}];   {comment}")
        else:
            fields.append(f"    {PARAM_C_TYPES[v.kind]} {v.name};   {comment}")
    by_kind = " \\\n".join(f"    {v.kind.name}({v.name})" for v in core_parameters())
    lines = [
        "/* GENERATED by plant_fmu/build/native_plant.py from plant_fmu/variables.py: do not edit. */",
        "#ifndef PLANT_PARAMS_H",
        "#define PLANT_PARAMS_H",
        "",
        "/* The FMU's parameters except the vehicle and the sensors' (native_plant.GLUE_PARAMETERS), in the",
        " * variable table's order; a string holds at most PLANT_PARAM_STRING_SIZE - 1 characters. */",
        "typedef struct {",
        *fields,
        "} PlantParams;",
        f"#define PLANT_PARAM_STRING_SIZE {PARAM_STRING_SIZE}",
        "",
        "/* Each field by kind: PLANT_PARAMETERS(REAL, INTEGER, BOOLEAN, STRING) expands to KIND(name) per field. */",
        "#define PLANT_PARAMETERS(REAL, INTEGER, BOOLEAN, STRING) \\",
        by_kind,
        "",
        "#endif",
    ]
    return "\n".join(lines) + "\n"


def output_table() -> list[tuple[str, int]]:
    """(output name, index into FLAT_STATE, -1 for COMPUTED_OUTPUTS) in the variable table's order,
    NOT_FROM_CORE left out."""
    out = []
    for var in PLANT_VARIABLES:
        if var.causality is Causality.OUTPUT and var.name not in NOT_FROM_CORE:
            if var.name in COMPUTED_OUTPUTS:
                out.append((var.name, -1 - COMPUTED_OUTPUTS.index(var.name)))
                continue
            source = OUTPUT_ALIASES.get(var.name, var.name)
            if source not in FLAT_STATE:
                raise NativeBuildError(f"output {var.name!r} of plant_fmu/variables.py is not a state of the native "
                                       f"plant: add it to native_plant.OUTPUT_ALIASES")
            out.append((var.name, FLAT_STATE.index(source)))
    return out


def generated_header() -> str:
    """plant_generated.h: the Python slave's bounds and start values, the generator's and the sea's constants,
    so the C cannot drift from the Python."""
    lines = [
        "/* GENERATED by plant_fmu/build/native_plant.py from plant_fmu/variables.py, integrator.py, splitmix.py,",
        " * sensors.py, seaway.py and equations.py (its named constants): do not edit. */",
        "#ifndef PLANT_GENERATED_H",
        "#define PLANT_GENERATED_H",
        "",
        "#include <math.h>",
        "",
        f"#define PLANT_MAX_STEP {c_number(MAX_STEP)}        /* s, integrator.MAX_STEP */",
        f"#define PLANT_MAX_SUBSTEPS {int(MAX_SUBSTEPS)}     /* integrator.MAX_SUBSTEPS */",
        "",
        "/* the named constants of the equations (plant_fmu.equations.CONSTANTS) */",
        *(f"#define PLANT_{name} {c_macro_number(value)}" for name, value in CONSTANTS.items()),
        "",
        "/* plant_fmu/ballast.py */",
        f"#define PLANT_P_ATMOSPHERE {c_number(ballast.P_ATMOSPHERE)}   /* Pa */",
        "",
        "/* plant_fmu/splitmix.py and plant_fmu/sensors.py */",
        f"#define PLANT_SPLITMIX_GAMMA {splitmix.GAMMA:#x}ULL",
        f"#define PLANT_SPLITMIX_MIX1 {splitmix.MIX1:#x}ULL",
        f"#define PLANT_SPLITMIX_MIX2 {splitmix.MIX2:#x}ULL",
        f"#define PLANT_SPLITMIX_UNIT {c_number(splitmix.UNIT)}",
        f"#define PLANT_TAU {c_number(math.tau)}   /* math.tau */",
        *(f"#define PLANT_CHANNEL_{name.upper()} {i}" for i, name in enumerate(sensors.CHANNELS)),
        "",
    ]
    states = sorted(seaway.SEA_STATES)
    if states != list(range(states[0], states[-1] + 1)):
        raise NativeBuildError("seaway.SEA_STATES must be consecutive codes for the C table")
    lines += [
        "/* plant_fmu/seaway.py */",
        f"#define PLANT_PI {c_number(math.pi)}   /* math.pi */",
        f"#define PLANT_SEA_COMPONENTS {int(seaway.N_COMPONENTS)}",
        f"#define PLANT_SEA_W_LOW {c_number(seaway.W_LOW)}",
        f"#define PLANT_SEA_W_HIGH {c_number(seaway.W_HIGH)}",
        f"#define PLANT_JONSWAP_SIGMA_LOW {c_number(seaway.JONSWAP_SIGMA[0])}",
        f"#define PLANT_JONSWAP_SIGMA_HIGH {c_number(seaway.JONSWAP_SIGMA[1])}",
        f"#define PLANT_SEA_STATE_FIRST {states[0]}",
        f"#define PLANT_SEA_STATE_LAST {states[-1]}",
        "#define PLANT_SEA_STATES {" + ", ".join(
            f"{{{c_number(seaway.SEA_STATES[c][0])}, {c_number(seaway.SEA_STATES[c][1])}}}" for c in states) + "}",
        "",
    ]
    lines.append("/* name, unit, minimum, maximum of each real parameter and input (HUGE_VAL: no bound) */")
    starts = []
    for var in PLANT_VARIABLES:
        if var.causality is Causality.OUTPUT:
            continue
        if var.kind is Kind.STRING:
            starts.append(f"#define PLANT_START_{var.name} {c_string(var.start)}")
            continue
        if var.kind is Kind.BOOLEAN:
            starts.append(f"#define PLANT_START_{var.name} {int(bool(var.start))}")
            continue
        unit = var.unit if var.unit not in (None, "1") else ""
        lo = "(-HUGE_VAL)" if var.minimum is None else c_macro_number(var.minimum)
        hi = "HUGE_VAL" if var.maximum is None else c_macro_number(var.maximum)
        lines.append(f"#define PLANT_BOUNDS_{var.name} {c_string(var.name)}, {c_string(unit)}, {lo}, {hi}")
        if var.causality is Causality.PARAMETER:
            starts.append(f"#define PLANT_START_{var.name} {c_macro_number(var.start)}")
    lines += ["", "/* the parameters' start values */", *starts, "", "#endif"]
    return "\n".join(lines) + "\n"


def generate(outdir: str | Path, extra_vehicles: tuple[str | Path, ...] = ()) -> list[Path]:
    """Write plant_model.c, plant_generated.h and plant_params.h into outdir/GENERATED_DIR; the vehicle
    files are loaded and checked as the Python plant loads them."""
    folder = Path(outdir) / GENERATED_DIR
    vehicles = [(name, load_vehicle(path)) for name, path in vehicle_files(tuple(extra_vehicles))]
    return [atomic_write(folder / "plant_model.c", model_source(vehicles)),
            atomic_write(folder / "plant_generated.h", generated_header()),
            atomic_write(folder / "plant_params.h", params_header())]


def c_sources(outdir: str | Path, extra_vehicles: tuple[str | Path, ...] = ()) -> list[Path]:
    """Every C file of the core, generated into outdir and hand-written: what a native FMU compiles (and
    ships in its sources/), the headers first."""
    generated = generate(outdir, extra_vehicles)
    hand = sorted(NATIVE_DIR.glob("*.h")) + [NATIVE_DIR / name for name in HAND_WRITTEN]
    return [g for g in generated if g.suffix == ".h"] + hand + [g for g in generated if g.suffix == ".c"]


def build(outdir: str | Path, extra_vehicles: tuple[str | Path, ...] = (), cc: str | None = None,
          platform: Target | None = None) -> Path:
    """Generate the model into outdir and compile it with the hand-written core into outdir/LIBRARY, or for
    another `platform` (fmu_common/build/platforms.py) into outdir/LIBRARY with that platform's suffix."""
    platform = platform or host_target()
    outdir = Path(outdir)
    sources = [str(p) for p in c_sources(outdir, extra_vehicles) if p.suffix == ".c"]
    compiler = cc or (os.environ.get("CC") if not platform.cross else None) or platform.c_compilers[0]
    if shutil.which(compiler) is None:
        raise NativeBuildError(f"C compiler {compiler!r} not found (set CC or pass --cc)")
    target = outdir / (Path(LIBRARY).stem + platform.suffix)
    # plant.h's default PLANT_API (ELF visibility) means nothing to a DLL: there it is dllexport
    api = (f"-DPLANT_API={platform.export_attribute}",) if platform.windows else ()

    def compile_to(tmp: Path) -> None:
        # linked under its final name: a DLL records its file name, and a program linked to it loads that name
        with tempfile.TemporaryDirectory(prefix=".link-", dir=outdir) as folder:
            built = Path(folder) / target.name
            cmd = [compiler, *platform.compile_flags(CFLAGS), *api, f"-I{NATIVE_DIR}", f"-I{outdir}", *sources,
                   "-o", str(built), *platform.link_flags(("-shared",)), "-lm"]
            done = subprocess.run(cmd, capture_output=True, text=True)
            if done.returncode != 0:
                raise NativeBuildError(f"{' '.join(cmd)} failed:\n{done.stderr.strip()}")
            if done.stderr.strip():  # warnings: the generated code must compile cleanly
                raise NativeBuildError(f"{' '.join(cmd)} warned:\n{done.stderr.strip()}")
            os.replace(built, tmp)

    return atomic_write(target, compile_to)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m plant_fmu.build.native_plant",
                                     description="Generate and build the native plant core (C).")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in (("generate", "write plant_model.c and plant_generated.h"),
                       ("build", f"generate and compile {LIBRARY}")):
        p = sub.add_parser(name, help=text)
        p.add_argument("outdir", type=Path)
        p.add_argument("--vehicle", action="append", default=[], metavar="FILE.toml",
                       help="also compile in this vehicle file (selected by its name without .toml)")
        if name == "build":
            p.add_argument("--cc", default=None, help="C compiler (default: $CC or gcc)")
            p.add_argument("--platform", choices=sorted(TARGETS), default=None,
                           help="cross-compile for this platform (default: this machine)")
    args = parser.parse_args(argv)
    try:
        if args.command == "generate":
            for path in generate(args.outdir, tuple(args.vehicle)):
                print(path)
        else:
            platform = TARGETS[args.platform] if args.platform else None
            print(build(args.outdir, tuple(args.vehicle), args.cc, platform))
    except ProjectError as exc:
        print(f"native_plant: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
