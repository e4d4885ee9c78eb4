"""The thesis's operating point and defaults (Dockhorn 1976), each once; stdlib only, it runs in both FMUs.

Each number is given in the thesis's unit (name ending _FT, _FTPS, _DEG) and, where FMUs use it, in SI.
Both FMUs' start values, the orchestrator's default scenario and the gain design read them here, so the
plant, the controller and a scenario cannot disagree on what "trimmed" means.
"""

from __future__ import annotations

from fmu_common.units import FT

# the demonstration speed, 15 kn (15 * SPEED_STEP_FTPS = 25.335 ft/s, which the thesis writes 25.34)
TRIM_SPEED_FTPS = 25.34
TRIM_SPEED = TRIM_SPEED_FTPS * FT           # m/s
# the keel depth at the start of the thesis-like runs (our choice: the thesis gives no start depth)
TRIM_DEPTH_FT = 100.0
TRIM_DEPTH = TRIM_DEPTH_FT * FT             # m

# The gain table's speed step: "1 knot" as the thesis rounds it (the knot is 1.68781 ft/s); the table
# holds u_a = IU * SPEED_STEP_FTPS for IU = 1 .. 18 (section III.A.1).
SPEED_STEP_FTPS = 1.689

SAMPLE_PERIOD = 0.5          # s: the controller's sampling interval h
CLOCK_FREQUENCY = 2.0e6      # Hz: the 8080's clock
RUN_DURATION = 400.0         # s: FINTIME of the thesis's runs (a card deck's default length)

# the operator's nominal settings: control weights c1 = c2 (range 8..12), weight selectors iw1 = iw2 (1..5)
NOMINAL_CONTROL_WEIGHT = 10.0
NOMINAL_WEIGHT_SELECTOR = 3

# the error limiter (switch on): depth and pitch errors are cut to these before the gains apply
DEPTH_ERROR_LIMIT_FT = 4.0
PITCH_ERROR_LIMIT_DEG = 10.0
