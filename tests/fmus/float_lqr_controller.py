"""FloatLqrController: a tiny float64 LQR depth-and-pitch controller FMU for the swap tests.

Deliberately named differently from Controller8080 (so a map file is needed), measuring heave velocity
and pitch rate directly instead of differentiating samples. Law: thesis eq. (13), delta = S^-1 F^T y,
y = [z - z_ordered (ft), w (ft/s), theta - theta_ordered (rad), q (rad/s)], gains from resources/gains.json.
"""

from pythonfmu.default_experiment import DefaultExperiment

from controller_fmu.gain_table import GainTable
from fmu_common.slave_base import GuardedSlave
from fmu_common.thesis import DEPTH_ERROR_LIMIT_FT, PITCH_ERROR_LIMIT_DEG, SPEED_STEP_FTPS, TRIM_DEPTH
from fmu_common.units import DEG, FT
from fmu_common.variables import Causality, Kind, Var

R, I, O, P = Kind.REAL, Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
FLOAT_LQR_VARIABLES = (
    Var("z_measured", R, I, TRIM_DEPTH, "depth", "m"),
    Var("w_measured", R, I, 0.0, "heave velocity", "m/s"),
    Var("theta_measured", R, I, 0.0, "pitch", "rad"),
    Var("q_measured", R, I, 0.0, "pitch rate", "rad/s"),
    Var("u_measured", R, I, 7.72, "speed", "m/s"),
    Var("z_ordered", R, I, TRIM_DEPTH, "ordered depth", "m"),
    Var("theta_ordered", R, I, 0.0, "ordered pitch", "rad"),
    Var("delta_s", R, O, 0.0, "stern plane order", "rad"),
    Var("delta_b", R, O, 0.0, "bow plane order", "rad"),
    Var("limit_errors", Kind.BOOLEAN, P, True, "clip depth error to 4 ft and pitch error to 10 deg"),
)


class FloatLqrController(GuardedSlave):
    description = "float64 LQR depth/pitch controller (thesis eq. 13) for swap tests"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=100.0, step_size=0.5)
    variables_table = FLOAT_LQR_VARIABLES

    def initialize(self):
        self._table = GainTable.from_json(f"{self.resources}/gains.json")

    def step(self, t, h):
        ft_s = self.u_measured / FT
        iu = min(max(int(ft_s / SPEED_STEP_FTPS), 1), 18)
        f = self._table.ff[iu - 1, 2, 2]
        ez = (self.z_measured - self.z_ordered) / FT
        et = self.theta_measured - self.theta_ordered
        if self.limit_errors:
            ez = min(max(ez, -DEPTH_ERROR_LIMIT_FT), DEPTH_ERROR_LIMIT_FT)
            et = min(max(et, -PITCH_ERROR_LIMIT_DEG * DEG), PITCH_ERROR_LIMIT_DEG * DEG)
        y = (ez, self.w_measured / FT, et, self.q_measured)
        self.delta_s = sum(f[i][0] * y[i] for i in range(4)) / self._table.c1
        self.delta_b = sum(f[i][1] * y[i] for i in range(4)) / self._table.c2
