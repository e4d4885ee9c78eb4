"""The nonlinear six-degree-of-freedom submarine: a pure function of time, state, inputs and vehicle.

Equations: the Gertler-Hagen standard submarine equations as the thesis gives them (Dockhorn 1976,
Appendix A1-A2; Gertler & Hagen, NSRDC report 2510, 1967), written about body axes with the origin at the
centre of gravity, solved as A * DOT = Z:

- A: rigid-body mass and inertia plus the added-mass derivatives (constant, inverted once);
- Z: the remaining terms - the hydrodynamic terms rho/2 L^k C' (products) of the table plant_fmu.terms;
  propulsion (Fx)_P = rho/2 L^2 (a1 u^2 + a2 u u_c + a3 u_c^2), the thesis's rho/2 L^2 u^2 (a1 + a2 n' +
  a3 n'^2); strip-theory cross-flow drag; hydrostatics (weight at the CG, buoyancy at r_B); rigid-body
  terms m(vr - wq), ..., -omega x (I omega) moved to the right-hand side;
- earth-fixed kinematics with Euler angles (z-y-x: heading, pitch, roll).

Forward motion only (u > 0), as the thesis's propulsion data.

The sea and the free surface (plant_fmu.wave_forces, docs/plant.md "The sea") are not part of these
equations: `derivatives` adds their generalised forces after them, and only when the model carries them.
`PlantModel.from_vehicle` is the one place a model is assembled (equations, free surface, sea).

State x (SI): [u, v, w, p, q, r, north, east, depth, roll, pitch, heading].
Inputs: (stern_plane, bow_plane, rudder) actual deflections in rad and command speed u_c in m/s.

Speed: per vehicle the equations are printed as the source of one Python function with the vehicle's
constants inlined and its zero terms left out (plant_fmu.equations.python_source, the statements the C
back end prints too), compiled once (`PlantModel.from_vehicle`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from plant_fmu.equations import python_source
from plant_fmu.seaway import Seaway
from plant_fmu.vehicle import Vehicle
from plant_fmu.wave_forces import FreeSurface, SeaForces

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "north", "east", "depth", "roll", "pitch", "heading")
N_STATES = len(STATE_NAMES)


def _compile(source: str, label: str) -> Callable:
    namespace = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "abs": abs}   # EXPRESSION_FUNCTIONS
    exec(compile(source, label, "exec"), namespace)
    return namespace["rhs"]


@dataclass(frozen=True)
class PlantModel:
    """A vehicle's equations compiled for `derivatives`: built once, called millions of times."""

    vehicle: Vehicle
    source: str = field(repr=False)                       # python_source(vehicle), to read or print
    rhs: Callable = field(repr=False, compare=False)      # the compiled source: (state, inputs) -> d(state)/dt
    # the sea (None: calm): added after the calm equations, so a calm run computes exactly what it did
    # before the sea existed
    sea: SeaForces | None = field(default=None, repr=False, compare=False)
    # the calm surface's lost buoyancy of emerged sections (a sea carries its own), or None: a vehicle
    # without cross-flow stations has no sections to emerge
    surface: FreeSurface | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle, seaway: Seaway | None = None) -> "PlantModel":
        """The model of this vehicle, calm (seaway None) or in that sea."""
        source = python_source(vehicle)
        surface = FreeSurface(vehicle) if vehicle.cross_flow is not None else None
        sea = SeaForces(vehicle, seaway) if seaway is not None else None
        return cls(vehicle, source, _compile(source, f"<plant equations of {vehicle.name}>"), sea=sea,
                   surface=surface)


def derivatives(t: float, state, inputs, model: PlantModel) -> list[float]:
    """d(state)/dt for state [u v w p q r north east depth roll pitch heading] (SI) at time t (s).

    In a calm the equations do not depend on t explicitly; the sea (model.sea) does.
    """
    if model.sea is None:
        d = model.rhs(state, inputs)
        return d if model.surface is None else model.surface.add(state, d)
    return model.sea.add(t, state, model.rhs(state, inputs))
