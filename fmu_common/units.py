"""Units and conversions, each defined once (docs/CONVENTIONS.md, "Units"); stdlib only, it runs in both FMUs.

FMU interfaces are SI; the thesis, its scenario cards and our plots use ft, ft/s and deg. A constant named
after a unit is the SI value of one of it (`depth_ft * FT` is in m, `depth_m / FT` in ft). A display factor
turns an SI value into its display unit (display value = factor * SI value).
"""

from __future__ import annotations

import math

FT = 0.3048                   # m: the international foot (exact)
INCH = FT / 12.0              # m
DEG = math.pi / 180.0         # rad (what math.radians multiplies by)
LB = 0.45359237              # kg: one avoirdupois pound (mass, exact)
LBF = LB * 9.80665           # N: one pound-force (the avoirdupois pound at standard gravity)
FT_LBF = FT * LBF             # N m: one foot-pound (force)
PSI = LBF / INCH ** 2         # Pa: one pound-force per square inch
KNOT = 0.514444               # m/s: the international knot (1852 m/h) to six figures, the display unit "kn"

# Every SI unit an FMU variable may declare: the exponents of its base units (modelDescription.xml
# BaseUnit) and its display units {name: factor}; the first display unit is the thesis's.
SI_UNITS: dict[str, tuple[dict[str, int], dict[str, float]]] = {
    "m": ({"m": 1}, {"ft": 1.0 / FT}),
    "s": ({"s": 1}, {}),
    "rad": ({"rad": 1}, {"deg": 1.0 / DEG}),
    "m/s": ({"m": 1, "s": -1}, {"ft/s": 1.0 / FT, "kn": 1.0 / KNOT}),
    "rad/s": ({"rad": 1, "s": -1}, {"deg/s": 1.0 / DEG}),
    "N": ({"kg": 1, "m": 1, "s": -2}, {}),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, {}),
    "kg": ({"kg": 1}, {}),
    "kg/s": ({"kg": 1, "s": -1}, {}),
    "Hz": ({"s": -1}, {}),
    "1": ({}, {}),
}

# SI unit -> (the thesis's unit, display factor), for every SI unit that has one: m -> ft, rad -> deg, ...
THESIS_UNITS: dict[str, tuple[str, float]] = {
    si: next(iter(displays.items())) for si, (_, displays) in SI_UNITS.items() if displays}

# The units a vehicle file may write a quantity in -> (the SI unit it converts to, SI value of one of it).
FILE_UNITS: dict[str, tuple[str, float]] = {
    "1": ("1", 1.0), "s": ("s", 1.0),
    "m": ("m", 1.0), "ft": ("m", FT),
    "kg": ("kg", 1.0), "t": ("kg", 1000.0),
    "N": ("N", 1.0), "kg*m^2": ("kg*m^2", 1.0), "kg/m^3": ("kg/m^3", 1.0), "m/s^2": ("m/s^2", 1.0),
    "rad": ("rad", 1.0), "deg": ("rad", DEG),
    "rad/s": ("rad/s", 1.0), "deg/s": ("rad/s", DEG),
    "kg/s": ("kg/s", 1.0), "t/min": ("kg/s", 1000.0 / 60.0),
    "m^3": ("m^3", 1.0), "Pa": ("Pa", 1.0), "MPa": ("Pa", 1e6), "psi": ("Pa", PSI), "K": ("K", 1.0),
}
