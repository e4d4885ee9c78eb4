"""VendorAutopilot: a float64 LQR depth-and-pitch controller under another vendor's names, for swap tests.

No variable name in common with SubmarinePlant or Controller8080; units declared (SI). It has no CPU, so
no T-states, compute time or overruns to report. Law as tests/fmus/float_lqr_controller.py (thesis eq. 13,
delta = S^-1 F^T y, y = [z - z_set (ft), w (ft/s), theta - theta_set (rad), q (rad/s)], gains from
resources/gains.json). Map: tests/fmus/vendor_autopilot_map.toml.
"""

from pythonfmu.default_experiment import DefaultExperiment

from controller_fmu.gain_table import GainTable
from fmu_common.slave_base import GuardedSlave
from fmu_common.thesis import DEPTH_ERROR_LIMIT_FT, PITCH_ERROR_LIMIT_DEG, SPEED_STEP_FTPS, TRIM_DEPTH
from fmu_common.units import DEG, FT
from fmu_common.variables import Causality, Kind, Var

R, I, O, P = Kind.REAL, Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
VENDOR_AUTOPILOT_VARIABLES = (
    Var("z_meas", R, I, TRIM_DEPTH, "depth", "m"),
    Var("w_meas", R, I, 0.0, "heave velocity", "m/s"),
    Var("theta_meas", R, I, 0.0, "pitch", "rad"),
    Var("q_meas", R, I, 0.0, "pitch rate", "rad/s"),
    Var("u_meas", R, I, 7.72, "speed", "m/s"),
    Var("z_set", R, I, TRIM_DEPTH, "ordered depth", "m"),
    Var("theta_set", R, I, 0.0, "ordered pitch", "rad"),
    Var("fin_s", R, O, 0.0, "stern plane order", "rad"),
    Var("fin_b", R, O, 0.0, "bow plane order", "rad"),
    Var("clip_errors", Kind.BOOLEAN, P, True, "clip depth error to 4 ft and pitch error to 10 deg"),
)


class VendorAutopilot(GuardedSlave):
    description = "float64 LQR depth/pitch controller under other names (swap tests)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=100.0, step_size=0.5)
    variables_table = VENDOR_AUTOPILOT_VARIABLES

    def initialize(self):
        self._table = GainTable.from_json(f"{self.resources}/gains.json")

    def step(self, t, h):
        iu = min(max(int(self.u_meas / FT / SPEED_STEP_FTPS), 1), 18)   # speed index as the thesis's table
        f = self._table.ff[iu - 1, 2, 2]
        ez = (self.z_meas - self.z_set) / FT
        et = self.theta_meas - self.theta_set
        if self.clip_errors:
            ez = min(max(ez, -DEPTH_ERROR_LIMIT_FT), DEPTH_ERROR_LIMIT_FT)
            et = min(max(et, -PITCH_ERROR_LIMIT_DEG * DEG), PITCH_ERROR_LIMIT_DEG * DEG)
        y = (ez, self.w_meas / FT, et, self.q_meas)
        self.fin_s = sum(f[i][0] * y[i] for i in range(4)) / self._table.c1
        self.fin_b = sum(f[i][1] * y[i] for i in range(4)) / self._table.c2
