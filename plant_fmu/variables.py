"""The SubmarinePlant FMU's variables, declared once (names and units as in docs/CONVENTIONS.md)."""

from __future__ import annotations

import math

from fmu_common.thesis import TRIM_DEPTH, TRIM_SPEED
from fmu_common.variables import Causality, Kind, Var

# s: internal RK4 step. Over a 300 s plane-and-rudder manoeuvre, 0.1 s differs from 0.01 s by 1.4e-10
# (relative) for the hypothetical-sub and 1.5e-8 for the 5.3 m SDV (docs/plant.md).
DEFAULT_STEP = 0.1
# rad: the largest order accepted. Above the controller's D/A full scale (+-8 rad), so a saturated order
# passes; an order beyond it can only come from a broken or unconnected source.
MAX_ORDER = 10.0
# m/s: the largest speed accepted (58 kn; the fastest submarine built made about 23 m/s). The propulsion
# force grows with the speed squared: a command speed of 1e10 m/s makes the state NaN within a step.
MAX_SPEED = 30.0

# m: the start depths accepted (positive down). 11,000 m: the deepest ocean (Challenger Deep, 10,935 m);
# -50 m: the CG that far above the mean surface, the boat clear of the water (the bundled boats are under
# 10 m high) even in the highest sea accepted (significant_wave_height <= 30 m). 1e300 m was accepted.
MIN_DEPTH = -50.0
MAX_DEPTH = 11_000.0
# rad: a start heading or wave direction, +-one full turn (as a scenario's sea_heading, -360..360 deg)
MAX_TURN = 2 * math.pi
# rad: a plane or rudder limit or dead zone, at most at right angles to the flow
MAX_DEFLECTION = math.pi / 2
# rad/s: a plane or rudder rate, at most a full turn per second (the bundled boats: 10 deg/s)
MAX_RATE = 2 * math.pi

# m, rad: the largest sensor noise (standard deviation) or bias accepted; beyond that the "measurement" would
# say nothing about the boat (the bundled runs change depth by 18 m and pitch by a few degrees).
MAX_DEPTH_ERROR = 100.0
MAX_PITCH_ERROR = 1.0

# kg/s: the fastest flooding accepted, a 1 m^2 hole at 1000 m (Torricelli: rho A sqrt(2 g d) = 1.4e5 kg/s)
MAX_FLOODING_RATE = 2e5
# N, N m: the largest initial out-of-trim weight and moment accepted (the hypothetical-sub weighs 2.7e8 N):
# the weight of a 100,000 t boat, and that weight at 100 m
MAX_EXCESS_WEIGHT = 1e9
MAX_EXCESS_MOMENT = 1e11

# 1: the largest sea_cutoff accepted. A component attenuated to 1 % of its surface value is left out at
# most; a larger cutoff would drop components the hull feels (docs/plant.md gives the errors measured).
MAX_SEA_CUTOFF = 0.01

P, I, O = Causality.PARAMETER, Causality.INPUT, Causality.OUTPUT
R, B, S, N = Kind.REAL, Kind.BOOLEAN, Kind.STRING, Kind.INTEGER

PLANT_VARIABLES: tuple[Var, ...] = (
    # inputs
    Var("stern_plane_order", R, I, 0.0, "ordered stern-plane deflection (positive: bow-down moment)",
        "rad", "deg", minimum=-MAX_ORDER, maximum=MAX_ORDER),
    Var("bow_plane_order", R, I, 0.0, "ordered bow (fairwater) plane deflection (positive: bow-up moment)",
        "rad", "deg", minimum=-MAX_ORDER, maximum=MAX_ORDER),
    Var("rudder_order", R, I, 0.0, "ordered rudder deflection (positive: bow to port for bundled vehicles)",
        "rad", "deg", minimum=-MAX_ORDER, maximum=MAX_ORDER),
    Var("command_speed", R, I, TRIM_SPEED, "command speed u_c: the steady speed the propeller setting "
        "gives in straight flight (n' = u_c / u)", "m/s", "ft/s", minimum=0.0, maximum=MAX_SPEED),
    # outputs
    Var("depth", R, O, TRIM_DEPTH, "depth of the CG, earth z, positive down", "m", "ft"),
    Var("pitch", R, O, 0.0, "pitch angle theta, positive bow up", "rad", "deg"),
    Var("speed", R, O, TRIM_SPEED, "surge speed u (what the controller measures as speed)",
        "m/s", "ft/s"),
    Var("heave_velocity", R, O, 0.0, "heave velocity w, body z, positive down", "m/s", "ft/s"),
    Var("pitch_rate", R, O, 0.0, "pitch rate q", "rad/s", "deg/s"),
    Var("roll", R, O, 0.0, "roll angle phi, positive starboard down", "rad", "deg"),
    Var("heading", R, O, 0.0, "heading psi, positive bow to starboard (not wrapped)", "rad", "deg"),
    Var("north", R, O, 0.0, "earth x position", "m", "ft"),
    Var("east", R, O, 0.0, "earth y position", "m", "ft"),
    Var("u", R, O, TRIM_SPEED, "body surge velocity", "m/s", "ft/s"),
    Var("v", R, O, 0.0, "body sway velocity", "m/s", "ft/s"),
    Var("w", R, O, 0.0, "body heave velocity", "m/s", "ft/s"),
    Var("p", R, O, 0.0, "roll rate", "rad/s", "deg/s"),
    Var("q", R, O, 0.0, "pitch rate", "rad/s", "deg/s"),
    Var("r", R, O, 0.0, "yaw rate", "rad/s", "deg/s"),
    Var("stern_plane", R, O, 0.0, "actual stern-plane deflection", "rad", "deg"),
    Var("bow_plane", R, O, 0.0, "actual bow-plane deflection", "rad", "deg"),
    Var("rudder", R, O, 0.0, "actual rudder deflection", "rad", "deg"),
    # parameters
    Var("vehicle", S, P, "hypothetical-sub", "bundled vehicle name (hypothetical-sub, healey-lienard-sdv) "
        "or path to a vehicle TOML file"),
    Var("initial_depth", R, P, TRIM_DEPTH, "depth at the start", "m", "ft", minimum=MIN_DEPTH, maximum=MAX_DEPTH),
    Var("initial_speed", R, P, TRIM_SPEED, "surge speed at the start (straight, level flight)",
        "m/s", "ft/s", minimum=0.0, maximum=MAX_SPEED),
    Var("initial_heading", R, P, 0.0, "heading at the start", "rad", "deg", minimum=-MAX_TURN, maximum=MAX_TURN),
    Var("plane_limits", B, P, True, "true: surfaces stop at +-plane_limit (thesis runs); "
        "false: no deflection limit (thesis Fig. 11)"),
    Var("plane_limit", R, P, -1.0, "deflection limit of planes and rudder; negative: the vehicle "
        "file's value (hypothetical-sub: 36 deg)", "rad", "deg", maximum=MAX_DEFLECTION),
    Var("dead_zone", R, P, -1.0, "actuator dead zone; negative: the vehicle file's value "
        "(hypothetical-sub: 0.5 deg)", "rad", "deg", maximum=MAX_DEFLECTION),
    Var("plane_rate", R, P, -1.0, "stern- and bow-plane rate; negative: the vehicle file's values "
        "(hypothetical-sub: 10 deg/s)", "rad/s", "deg/s", maximum=MAX_RATE),
    Var("rudder_rate", R, P, -1.0, "rudder rate; negative: the vehicle file's value", "rad/s", "deg/s",
        maximum=MAX_RATE),
    Var("integration_step", R, P, DEFAULT_STEP, "internal fixed RK4 step (each doStep is cut into equal "
        "substeps no longer than this)", "s", minimum=1e-5, maximum=10.0),
    # the sea (plant_fmu.seaway, docs/plant.md "The sea"): appended, so the value references above stay
    Var("wave_elevation", R, O, 0.0, "sea surface elevation above the mean level at the boat's position "
        "(north, east), positive up", "m", "ft"),
    Var("sea_state", N, P, 0, "sea state code: 0 calm; 2-8 H_1/3 and modal period of the North Atlantic "
        "(Bales 1983); overridden by a positive significant_wave_height", minimum=0, maximum=8),
    Var("significant_wave_height", R, P, 0.0, "H_1/3 = 4 sqrt(m0) of the sea; 0: from sea_state", "m", "ft",
        minimum=0.0, maximum=30.0),
    Var("peak_period", R, P, 0.0, "modal (peak) period of the spectrum, with significant_wave_height",
        "s", minimum=0.0, maximum=30.0),
    Var("wave_direction", R, P, 0.0, "direction the waves come FROM, clockwise from north (heading = "
        "wave_direction: head sea)", "rad", "deg", minimum=-MAX_TURN, maximum=MAX_TURN),
    Var("wave_seed", N, P, 1, "seed of the realisation (random frequencies in their bins and phases)",
        minimum=0, maximum=2147483647),
    Var("spectrum", S, P, "pierson-moskowitz", "wave spectrum: pierson-moskowitz or jonswap"),
    Var("jonswap_gamma", R, P, 3.3, "JONSWAP peak-enhancement factor gamma (spectrum = jonswap)", "1",
        minimum=1.0, maximum=10.0),
    # the sensors (plant_fmu.sensors, docs/plant.md "Sensors"): appended, so the value references above stay
    Var("measured_depth", R, O, TRIM_DEPTH, "depth as the depth sensor gives it: depth + depth_bias + "
        "depth_noise * N(0, 1) (the controller's depth input)", "m", "ft"),
    Var("measured_pitch", R, O, 0.0, "pitch as the pitch sensor gives it: pitch + pitch_bias + "
        "pitch_noise * N(0, 1) (the controller's pitch input)", "rad", "deg"),
    Var("depth_noise", R, P, 0.0, "standard deviation of the depth sensor's noise; 0: none", "m", "ft",
        minimum=0.0, maximum=MAX_DEPTH_ERROR),
    Var("pitch_noise", R, P, 0.0, "standard deviation of the pitch sensor's noise; 0: none", "rad", "deg",
        minimum=0.0, maximum=MAX_PITCH_ERROR),
    Var("depth_bias", R, P, 0.0, "constant error of the depth sensor", "m", "ft",
        minimum=-MAX_DEPTH_ERROR, maximum=MAX_DEPTH_ERROR),
    Var("pitch_bias", R, P, 0.0, "constant error of the pitch sensor", "rad", "deg",
        minimum=-MAX_PITCH_ERROR, maximum=MAX_PITCH_ERROR),
    Var("noise_seed", N, P, 1, "seed of the sensor noise (each channel its own stream)",
        minimum=0, maximum=2147483647),
)

# variable weight (plant_fmu.ballast, docs/plant.md "Variable weight") and plane jams: appended, so the value
# references above stay
PLANT_VARIABLES += (
    Var("trim_pump_order", R, I, 0.0, "trim pump order, a fraction of its rated flow (positive: water from "
        "the after to the forward trim tank, bow heavier)", "1", minimum=-1.0, maximum=1.0),
    Var("ballast_pump_order", R, I, 0.0, "auxiliary tank pump order, a fraction of its rated flow (positive: "
        "floods sea water in, heavier; negative: pumps out)", "1", minimum=-1.0, maximum=1.0),
    Var("stern_plane_jammed", B, I, False, "true: the stern planes stop where they are and ignore their order"),
    Var("bow_plane_jammed", B, I, False, "true: the bow planes stop where they are and ignore their order"),
    Var("rudder_jammed", B, I, False, "true: the rudder stops where it is and ignores its order"),
    Var("flooding_rate", R, I, 0.0, "sea water entering the flooding compartment (until it is full)", "kg/s",
        minimum=0.0, maximum=MAX_FLOODING_RATE),
    Var("main_ballast_blow", B, I, False, "true: the blow valves are open, air from the high-pressure banks "
        "expels water from the main ballast tanks"),
    Var("forward_trim_tank", R, O, 0.0, "water in the forward trim tank", "kg"),
    Var("after_trim_tank", R, O, 0.0, "water in the after trim tank", "kg"),
    Var("auxiliary_tank", R, O, 0.0, "water in the auxiliary tank", "kg"),
    Var("flooded_water", R, O, 0.0, "water in the flooding compartment", "kg"),
    Var("main_ballast_water", R, O, 0.0, "water in the main ballast tanks (full when submerged)", "kg"),
    Var("blow_air_remaining", R, O, 0.0, "air left in the high-pressure air banks", "kg"),
    Var("excess_weight", R, O, 0.0, "weight minus buoyancy, all variable weight included (positive heavy)",
        "N"),
    Var("excess_moment", R, O, 0.0, "moment of weight and buoyancy about the centre of buoyancy, boat level "
        "(positive bow heavy)", "N.m"),
    Var("initial_excess_weight", R, P, 0.0, "out-of-trim weight at the start, acting at the centre of "
        "buoyancy (positive heavy)", "N", minimum=-MAX_EXCESS_WEIGHT, maximum=MAX_EXCESS_WEIGHT),
    Var("initial_excess_moment", R, P, 0.0, "out-of-trim moment at the start, a longitudinal weight couple "
        "(positive bow heavy)", "N.m", minimum=-MAX_EXCESS_MOMENT, maximum=MAX_EXCESS_MOMENT),
)

# the sea's cost (docs/plant.md "The sea", cost): appended, so the value references above stay
PLANT_VARIABLES += (
    Var("sea_cutoff", R, P, 0.0, "approximation: while no section can emerge, the wave components whose "
        "attenuation e^(-k d) at the hull's shallowest section is below this are left out of the flow; 0: "
        "every component (the exact model)", "1", minimum=0.0, maximum=MAX_SEA_CUTOFF),
)
