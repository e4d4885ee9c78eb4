"""SubmarinePlant: the nonlinear Gertler-Hagen submarine with its actuators, as a pythonfmu slave.

This file is the FMU's slave script (its module name must differ from every other FMU's, or two FMUs
cannot load in one process). The physics lives in plant_fmu.dynamics/integrator; this class only moves
values between the FMI interface and the integrator and keeps the state restorable. Error handling
(refused values, fmi2Discard or fmi2Fatal with the reason, no crash of the host): fmu_common.slave_base and
docs/fmi-behaviour.md.
"""

from __future__ import annotations

import math
from pathlib import Path

from pythonfmu.default_experiment import DefaultExperiment

from fmu_common.errors import ProjectError
from fmu_common.slave_base import GuardedSlave
from fmu_common.thesis import SAMPLE_PERIOD
from plant_fmu.ballast import STORE_NAMES, Ballast, Orders
from plant_fmu.dynamics import PlantModel
from plant_fmu.integrator import ActuatorSettings, PlantState, advance, step_problem
from plant_fmu.seaway import Seaway, sea_spec
from plant_fmu.sensors import Sensor
from plant_fmu.variables import PLANT_VARIABLES
from plant_fmu.vehicle import VEHICLE_DIR, Vehicle, load_vehicle


class SubmarinePlant(GuardedSlave):
    """Nonlinear 6-DOF submarine (Gertler-Hagen), plane/rudder actuators (thesis PLGEN) and propulsion."""

    author = "submarine-autopilot-fmus"
    description = ("Nonlinear six-degree-of-freedom submarine (Gertler-Hagen standard equations as in "
                   "Dockhorn 1976, App. A), PLGEN plane and rudder actuators, propulsion (Fx)_P")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=300.0, step_size=SAMPLE_PERIOD)
    variables_table = PLANT_VARIABLES

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._model: PlantModel | None = None
        self._actuators: ActuatorSettings | None = None
        self._ballast: Ballast | None = None
        self._state = PlantState()
        self._time = 0.0   # s: the time of self._state (for the wave elevation)
        self._steps = 0    # doSteps completed since initialisation: the sensor noise's draw number

    def initialize(self) -> None:
        # bundled vehicles from this FMU's own resources (see plant_fmu.vehicle.resolve_vehicle_path)
        vehicle_dir = Path(self.resources) / "plant_fmu" / "vehicles" if self.resources else VEHICLE_DIR
        vehicle = load_vehicle(self.vehicle, vehicle_dir)
        spec = sea_spec(self.sea_state, self.significant_wave_height, self.peak_period, self.wave_direction,
                        self.wave_seed, self.spectrum, self.jonswap_gamma)
        # calm (spec None): no sea object at all, the calm equations alone
        self._model = PlantModel.from_vehicle(
            vehicle, None if spec is None else Seaway.from_spec(spec, vehicle.g, cutoff=self.sea_cutoff))
        self._actuators = self._actuator_settings(vehicle)
        self._ballast = Ballast(vehicle, self.initial_excess_weight, self.initial_excess_moment)
        state = PlantState(stores=self._ballast.initial_stores())
        state.body[0] = self.initial_speed
        state.body[8] = self.initial_depth
        state.body[11] = self.initial_heading
        self._state = state
        self._steps = 0
        self._publish()

    def check_step(self, step_size: float) -> str | None:
        return step_problem(step_size, self.integration_step)

    def step(self, current_time: float, step_size: float) -> None:
        orders = (self.stern_plane_order, self.bow_plane_order, self.rudder_order)
        ballast_orders = Orders(self.trim_pump_order, self.ballast_pump_order, self.flooding_rate,
                                bool(self.main_ballast_blow))
        jammed = (bool(self.stern_plane_jammed), bool(self.bow_plane_jammed), bool(self.rudder_jammed))
        new = advance(self._state, step_size, orders, self.command_speed, self._model, self._actuators,
                      self.integration_step, current_time, self._ballast, ballast_orders, jammed)
        if not all(math.isfinite(x) for x in new.body):
            raise ProjectError("the state became non-finite; the step is discarded and the state left "
                               "as it was")
        self._state = new
        self._time = current_time + step_size
        self._steps += 1
        self._publish()

    # ----- state get/set: the integrator state travels with the variables -----
    def _save_state(self):
        state = super()._save_state()
        state["_plant_body"] = list(self._state.body)
        state["_plant_surfaces"] = list(self._state.surfaces)
        state["_plant_stores"] = list(self._state.stores)
        state["_plant_time"] = self._time
        state["_plant_steps"] = self._steps
        return state

    def _restore_state(self, state):
        state = dict(state)
        body = state.pop("_plant_body", None)
        surfaces = state.pop("_plant_surfaces", None)
        stores = state.pop("_plant_stores", None)
        time = state.pop("_plant_time", None)
        steps = state.pop("_plant_steps", None)
        super()._restore_state(state)
        if body is not None:
            self._state = PlantState(list(body), list(surfaces),
                                     list(stores) if stores is not None else list(self._state.stores))
            self._time = self._time if time is None else time
            self._steps = self._steps if steps is None else steps
            self._publish()

    # ----- helpers -----
    def _actuator_settings(self, vehicle: Vehicle) -> ActuatorSettings:
        def chosen(parameter: float, from_file: float) -> float:
            return from_file if parameter < 0 else parameter
        rates = (chosen(self.plane_rate, vehicle.stern_plane_rate),
                 chosen(self.plane_rate, vehicle.bow_plane_rate),
                 chosen(self.rudder_rate, vehicle.rudder_rate))
        limit = chosen(self.plane_limit, vehicle.plane_limit) if self.plane_limits else None
        return ActuatorSettings(rates, chosen(self.dead_zone, vehicle.dead_zone), limit)

    def _publish(self) -> None:
        b = self._state.body
        self.u, self.v, self.w, self.p, self.q, self.r = b[0], b[1], b[2], b[3], b[4], b[5]
        self.north, self.east, self.depth = b[6], b[7], b[8]
        self.roll, self.pitch, self.heading = b[9], b[10], b[11]
        self.speed, self.heave_velocity, self.pitch_rate = b[0], b[2], b[4]
        self.stern_plane, self.bow_plane, self.rudder = self._state.surfaces
        for name, value in zip(STORE_NAMES, self._state.stores):
            setattr(self, name, value)
        if self._ballast is not None:
            self.excess_weight, self.excess_moment = self._ballast.excess(self._state.stores)
        sea = self._model.sea if self._model is not None else None
        self.wave_elevation = 0.0 if sea is None else sea.elevation(self._time, b[6], b[7])
        self.measured_depth = Sensor.of("depth", self.depth_noise, self.depth_bias, self.noise_seed).measure(
            b[8], self._steps)
        self.measured_pitch = Sensor.of("pitch", self.pitch_noise, self.pitch_bias, self.noise_seed).measure(
            b[10], self._steps)
