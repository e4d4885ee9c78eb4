"""LinearPlant: the thesis's linear heave-pitch model x' = G x + B u as an FMU, for the swap tests.

Same variable names as SubmarinePlant where they matter (depth, pitch, speed out; stern_plane_order,
bow_plane_order in), so the default connection map couples it with Controller8080. G and B come from
controller_fmu.design.linear_model for the hypothetical-sub at a fixed speed (thesis units inside, SI at the
interface); the state is advanced exactly over each step (matrix exponential, inputs held).
"""

import numpy as np
from pythonfmu.default_experiment import DefaultExperiment
from scipy.linalg import expm

from controller_fmu.design.linear_model import linear_model
from controller_fmu.gain_table import Variant
from fmu_common.slave_base import GuardedSlave
from fmu_common.thesis import TRIM_DEPTH, TRIM_SPEED, TRIM_SPEED_FTPS
from fmu_common.units import FT
from fmu_common.variables import Causality, Kind, Var
from plant_fmu.vehicle import load_vehicle

R, I, O, P = Kind.REAL, Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
LINEAR_PLANT_VARIABLES = (
    Var("stern_plane_order", R, I, 0.0, "stern plane", "rad"),
    Var("bow_plane_order", R, I, 0.0, "bow plane", "rad"),
    Var("depth", R, O, TRIM_DEPTH, "depth", "m"),
    Var("pitch", R, O, 0.0, "pitch", "rad"),
    Var("speed", R, O, TRIM_SPEED, "speed (constant)", "m/s"),
    Var("initial_depth", R, P, TRIM_DEPTH, "depth at the start", "m"),
    Var("speed_ftps", R, P, TRIM_SPEED_FTPS, "the fixed speed of the linearisation (ft/s)", "1"),
    Var("variant", Kind.STRING, P, "full", "linear model: thesis or full"),
)


class LinearPlant(GuardedSlave):
    description = "linear heave-pitch submarine (thesis eq. 2) for swap tests"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=100.0, step_size=0.5)
    variables_table = LINEAR_PLANT_VARIABLES

    def initialize(self):
        self._g, self._b = linear_model(load_vehicle("hypothetical-sub"), self.speed_ftps, Variant.parse(self.variant))
        self._x = np.array([self.initial_depth / FT, 0.0, 0.0, 0.0])
        self._cache = {}
        self.speed = self.speed_ftps * FT
        self._publish()

    def step(self, t, h):
        if h not in self._cache:
            big = np.zeros((6, 6))
            big[:4, :4], big[:4, 4:] = self._g * h, self._b * h
            e = expm(big)
            self._cache[h] = (e[:4, :4], e[:4, 4:])
        phi, gam = self._cache[h]
        self._x = phi @ self._x + gam @ np.array([self.stern_plane_order, self.bow_plane_order])
        self._publish()

    def _publish(self):
        self.depth = float(self._x[0]) * FT
        self.pitch = float(self._x[2])
