"""The Controller8080 FMU's variables, declared once (names as in docs/CONVENTIONS.md).

The ports, LSBs and clamps the descriptions quote are read from channels.py, the start values from
fmu_common.thesis: this table repeats neither."""

from __future__ import annotations

from controller_fmu import channels as ch
from fmu_common import thesis
from fmu_common.variables import Causality, Kind, Var

P, I, O = Causality.PARAMETER, Causality.INPUT, Causality.OUTPUT
R, N, B, S = Kind.REAL, Kind.INTEGER, Kind.BOOLEAN, Kind.STRING


def _plausible(channel: ch.Channel) -> dict:
    """min/max of an A/D input: beyond them a value is refused (channels.PLAUSIBLE_FACTOR says why)."""
    low, high = channel.plausible
    return {"minimum": low, "maximum": high}


def _adc(channel: ch.Channel, what: str, clamp: tuple[float, float] | None = None) -> str:
    """An A/D input's description: what it is, its port and LSB, and the firmware's clamp if any."""
    where = f"A/D port {channel.port:02X}H"
    if channel.unit != "1" or channel.lsb != 1.0:
        where += f", 1 LSB = {channel.lsb_text}"
    if clamp is None:
        return f"{what} ({where})"
    span = f"{clamp[0]:g}..{clamp[1]:g}"
    return f"{what} {span} ({where}; clamped to {span} by the firmware)"


_WEIGHTS = (ch.C_MIN_COUNTS * ch.WEIGHT_LSB, ch.C_MAX_COUNTS * ch.WEIGHT_LSB)
_SELECTORS = (ch.IW_MIN, ch.IW_MAX)
_DAC_LOW, _DAC_HIGH = ch.STERN.range
_LIMITER_BIT = ch.SWITCH_LIMITER.bit_length() - 1
_HEADING_BIT = ch.SWITCH_HEADING.bit_length() - 1
_TRIM_BIT = ch.SWITCH_TRIM.bit_length() - 1

CONTROLLER_VARIABLES: tuple[Var, ...] = (
    # inputs (A/D channels, quantised at every doStep: channels.py)
    Var("depth", R, I, thesis.TRIM_DEPTH, _adc(ch.DEPTH, "measured depth, positive down"), "m", "ft",
        **_plausible(ch.DEPTH)),
    Var("pitch", R, I, 0.0, _adc(ch.PITCH, "measured pitch, positive bow up"), "rad", "deg",
        **_plausible(ch.PITCH)),
    Var("speed", R, I, thesis.TRIM_SPEED, _adc(ch.SPEED, "measured surge speed"), "m/s", "ft/s",
        **_plausible(ch.SPEED)),
    Var("ordered_depth", R, I, thesis.TRIM_DEPTH, _adc(ch.ORDERED_DEPTH, "ordered depth"), "m", "ft",
        **_plausible(ch.ORDERED_DEPTH)),
    Var("ordered_pitch", R, I, 0.0, _adc(ch.ORDERED_PITCH, "ordered pitch"), "rad", "deg",
        **_plausible(ch.ORDERED_PITCH)),
    Var("c1", R, I, thesis.NOMINAL_CONTROL_WEIGHT, _adc(ch.C1, "control weight of the stern plane,", _WEIGHTS),
        "1", **_plausible(ch.C1)),
    Var("c2", R, I, thesis.NOMINAL_CONTROL_WEIGHT, _adc(ch.C2, "control weight of the bow plane,", _WEIGHTS),
        "1", **_plausible(ch.C2)),
    Var("iw1", N, I, thesis.NOMINAL_WEIGHT_SELECTOR, _adc(ch.IW1, "depth-error weight selector", _SELECTORS)),
    Var("iw2", N, I, thesis.NOMINAL_WEIGHT_SELECTOR, _adc(ch.IW2, "pitch-error weight selector", _SELECTORS)),
    # outputs
    Var("stern_plane_order", R, O, 0.0, f"stern-plane order from the D/A word (1 LSB = {ch.STERN.lsb_text}, "
        f"{_DAC_LOW:g}..{_DAC_HIGH:+.6g} rad), computed from the sample at the start of the step", "rad", "deg"),
    Var("bow_plane_order", R, O, 0.0, f"bow (fairwater) plane order from the D/A word (1 LSB = {ch.BOW.lsb_text})",
        "rad", "deg"),
    Var("cycles", N, O, 0, "T-states of the last control pass (RST 7 to HLT); exact_timing false: the z80 "
        "package's counts (+1 per MOV r,M / MOV M,r / XCHG), true: Intel data-sheet counts", fmi3_type="UInt64"),
    Var("compute_time", R, O, 0.0, "cycles / clock_frequency: the pass's duration on the emulated CPU", "s"),
    Var("overrun", B, O, False, "compute_time > sample period: the pass would not fit between samples"),
    Var("adc_depth", N, O, ch.ZERO_WORD, "depth A/D word of the last sample (offset binary)", fmi3_type="UInt16"),
    Var("adc_pitch", N, O, ch.ZERO_WORD, "pitch A/D word of the last sample", fmi3_type="UInt16"),
    Var("adc_speed", N, O, ch.ZERO_WORD, "speed A/D word of the last sample", fmi3_type="UInt16"),
    Var("dac_stern", N, O, ch.ZERO_WORD, "stern-plane D/A word of the last pass (offset binary)",
        fmi3_type="UInt16"),
    Var("dac_bow", N, O, ch.ZERO_WORD, "bow-plane D/A word of the last pass", fmi3_type="UInt16"),
    Var("clamp_flags", N, O, 0, "what the last pass clamped (bits: 1 speed below table, 2 above, 4 iw1, "
        "8 iw2, 16 c1, 32 c2, 64 depth error limited, 128 pitch error limited, 256 stern D/A saturated, "
        "512 bow D/A saturated, 1024 heading error limited, 2048 rudder D/A saturated, 4096 trim pump at full "
        "flow, 8192 auxiliary tank pump at full flow)", fmi3_type="UInt16"),
    Var("table_index", N, O, 0, "the speed index IU (1..18) the last pass used", fmi3_type="UInt8"),
    # parameters
    Var("clock_frequency", R, P, thesis.CLOCK_FREQUENCY, "8080 clock frequency", "Hz", minimum=1.0),
    Var("error_limiter", B, P, True, f"true: depth and pitch errors are limited to "
        f"+-{thesis.DEPTH_ERROR_LIMIT_FT:g} ft and +-{thesis.PITCH_ERROR_LIMIT_DEG:g} deg (switch port "
        f"{ch.SWITCH_PORT:02X}H bit {_LIMITER_BIT}); false: unlimited (thesis Fig. 11). Tunable: the firmware "
        f"reads the switch at every pass, so it may be thrown during the run", tunable=True),
    Var("firmware", S, P, "", "path to another ROM image (loaded at 0000H, same port/RAM interface); "
        "empty: the bundled ROM chosen by `gains` and `rate_estimator`"),
    Var("sample_period", R, P, thesis.SAMPLE_PERIOD, "sampling interval h: every doStep must be this long; "
        f"sets the derivative scale K = 1/({ch.DERIVATIVE_DIVISOR} h) in RAM {ch.RAM_RATE_SCALE:04X}H", "s",
        minimum=1e-3, maximum=60.0),
    Var("gains", S, P, ch.GainVariant.THESIS.value, "bundled ROM: 'thesis' or 'full' gain-table variant"),
    Var("exact_timing", B, P, False, "false: fast emulation, cycles in the z80 package's counts (+1 T-state "
        "per MOV r,M / MOV M,r / XCHG); true: exact Intel data-sheet T-states (slower)"),
    # last: the value references of the variables before it stay those of the FMUs without it
    Var("rate_estimator", S, P, ch.RateEstimator.LSQ5.value, "bundled ROM: the depth and pitch rates from "
        "'lsq5' (the thesis's 5-point least-squares derivative) or 'kalman' (a steady-state Kalman filter "
        "designed for h = 0.5 s, docs/controller.md)"),
    # appended (issue 20): the heading autopilot and the trim loop; the rows above keep their value references
    Var("heading", R, I, 0.0, _adc(ch.HEADING, "measured heading, positive bow to starboard, any number of "
        "turns (the A/D word wraps: 65536 counts per turn)"), "rad", "deg", **_plausible(ch.HEADING)),
    Var("ordered_heading", R, I, 0.0, _adc(ch.ORDERED_HEADING, "ordered heading (wraps as heading)"), "rad",
        "deg", **_plausible(ch.ORDERED_HEADING)),
    Var("heading_autopilot", B, I, False, f"true: the firmware steers the ordered heading with the rudder "
        f"(switch port {ch.SWITCH_PORT:02X}H bit {_HEADING_BIT}); false: rudder_order stays 0"),
    Var("trim_control", B, I, False, f"true: the firmware's trim loop orders the trim and auxiliary-tank pumps "
        f"(switch port {ch.SWITCH_PORT:02X}H bit {_TRIM_BIT}); false: both pump orders stay 0"),
    Var("rudder_order", R, O, 0.0, f"rudder order from the D/A word (1 LSB = {ch.RUDDER.lsb_text}), positive "
        "bow to port", "rad", "deg"),
    Var("dac_rudder", N, O, ch.ZERO_WORD, "rudder D/A word of the last pass", fmi3_type="UInt16"),
    Var("trim_pump_order", R, O, 0.0, f"trim pump order from the D/A word (1 LSB = {ch.TRIM_PUMP.lsb_text}), "
        "fraction of rated flow, positive moves water from the after to the forward trim tank", "1"),
    Var("ballast_pump_order", R, O, 0.0, f"auxiliary tank pump order from the D/A word (1 LSB = "
        f"{ch.BALLAST_PUMP.lsb_text}), fraction of rated flow, positive floods sea water in", "1"),
    Var("dac_trim_pump", N, O, ch.ZERO_WORD, "trim pump D/A word of the last pass", fmi3_type="UInt16"),
    Var("dac_ballast_pump", N, O, ch.ZERO_WORD, "auxiliary tank pump D/A word of the last pass",
        fmi3_type="UInt16"),
    Var("adc_heading", N, O, ch.ZERO_WORD, "heading A/D word of the last sample (binary angle)",
        fmi3_type="UInt16"),
)

# appended (issue 21): the gain computer, a second 8080 that solves the Riccati equation (gain_computer.py)
CONTROLLER_VARIABLES += (
    Var("gain_source", S, P, "table", "'table': the gains from the ROM's table by speed index (the "
        "thesis); 'computed': from a second 8080 that solves the Riccati equation in fp24 at the measured "
        "speed, c1, c2, iw1, iw2 and posts them into a shared window (docs/controller.md 'The gain computer'; "
        "no gains, so zero depth/pitch plane orders, until the first set is posted: that ROM has no table; "
        "the bundled ROMs, either rate_estimator)"),
    Var("gain_computer_busy", B, O, False, "gain_source 'computed': the gain computer is solving (the control "
        "CPU flies on the previous set)"),
    Var("gain_solutions", N, O, 0, "gain_source 'computed': solutions posted since reset", fmi3_type="UInt64"),
    Var("gain_solution_cycles", N, O, 0, "gain_source 'computed': T-states of the last posted solution, from "
        "reading the inputs to posting (data-sheet counts at the gain computer's 2 MHz)", fmi3_type="UInt64"),
    *(Var(f"gain_{plane}_{i}", R, O, 0.0, f"gain_source 'computed': the posted gain G({i},{j}) in use "
          f"({plane} plane, state {i}: D/A counts per A/D count times c in counts; 0 before the first set "
          f"and with gain_source 'table')", "1")
      for j, plane in ((1, "stern"), (2, "bow")) for i in range(1, 5)),
)
