"""VendorSubmarine: our nonlinear plant model under another vendor's names, for the swap tests.

No variable name in common with SubmarinePlant or Controller8080, and no units in its model description
(as pythonfmu writes for a user's own FMU): a master needs a map file with [connections], [signals] and
[units] to run it (tests/fmus/vendor_submarine_map.toml). The physics is plant_fmu's (dynamics,
integrator, vehicle files), so a run with it is comparable with one with SubmarinePlant.
"""

import math
from pathlib import Path

from pythonfmu.default_experiment import DefaultExperiment

from fmu_common.errors import ProjectError
from fmu_common.slave_base import GuardedSlave
from fmu_common.thesis import TRIM_DEPTH, TRIM_SPEED
from fmu_common.variables import Causality, Kind, Var
from plant_fmu.dynamics import PlantModel
from plant_fmu.integrator import ActuatorSettings, PlantState, advance
from plant_fmu.vehicle import load_vehicle

R, B, S = Kind.REAL, Kind.BOOLEAN, Kind.STRING
I, O, P = Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
# no unit on any row: this FMU declares none
VENDOR_SUBMARINE_VARIABLES = (
    Var("fin_stern_cmd", R, I, 0.0, "stern fin order, rad"),
    Var("fin_bow_cmd", R, I, 0.0, "bow fin order, rad"),
    Var("rudder_cmd", R, I, 0.0, "rudder order, rad"),
    Var("prop_speed_cmd", R, I, TRIM_SPEED, "propeller setting as a steady speed, m/s"),
    Var("z", R, O, TRIM_DEPTH, "keel depth, m, down"),
    Var("theta", R, O, 0.0, "trim angle, rad, bow up"),
    Var("u_fwd", R, O, TRIM_SPEED, "forward speed, m/s"),
    Var("w_heave", R, O, 0.0, "heave speed, m/s, down"),
    Var("q_pitch", R, O, 0.0, "trim rate, rad/s"),
    Var("psi", R, O, 0.0, "heading, rad"),
    Var("fin_stern_angle", R, O, 0.0, "stern fin angle, rad"),
    Var("fin_bow_angle", R, O, 0.0, "bow fin angle, rad"),
    Var("rudder_angle", R, O, 0.0, "rudder angle, rad"),
    Var("hull", S, P, "hypothetical-sub", "bundled vehicle name"),
    Var("z_start", R, P, TRIM_DEPTH, "depth at the start, m"),
    Var("u_start", R, P, TRIM_SPEED, "forward speed at the start, m/s"),
    Var("fin_limits_on", B, P, True, "fins stop at the vehicle's deflection limit"),
    Var("substep", R, P, 0.1, "internal RK4 step, s", minimum=1e-5, maximum=10.0),
)


class VendorSubmarine(GuardedSlave):
    description = "plant_fmu's submarine under other names and without units (swap tests)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=100.0, step_size=0.5)
    variables_table = VENDOR_SUBMARINE_VARIABLES

    def initialize(self):
        # bundled vehicles from this FMU's own resources (docs/orchestrator.md, one-process caveat)
        vehicle = load_vehicle(self.hull, Path(self.resources) / "plant_fmu" / "vehicles")
        self._model = PlantModel.from_vehicle(vehicle)
        limit = vehicle.plane_limit if self.fin_limits_on else None
        self._actuators = ActuatorSettings((vehicle.stern_plane_rate, vehicle.bow_plane_rate,
                                            vehicle.rudder_rate), vehicle.dead_zone, limit)
        self._state = PlantState()
        self._state.body[0], self._state.body[8] = self.u_start, self.z_start
        self._publish()

    def step(self, t, h):
        orders = (self.fin_stern_cmd, self.fin_bow_cmd, self.rudder_cmd)
        new = advance(self._state, h, orders, self.prop_speed_cmd, self._model, self._actuators,
                      self.substep, t)
        if not all(math.isfinite(x) for x in new.body):
            raise ProjectError("state became non-finite")
        self._state = new
        self._publish()

    def _publish(self):
        b = self._state.body
        self.u_fwd, self.w_heave, self.q_pitch = b[0], b[2], b[4]
        self.z, self.theta, self.psi = b[8], b[10], b[11]
        self.fin_stern_angle, self.fin_bow_angle, self.rudder_angle = self._state.surfaces
