"""The Controller8080 FMU's variables, declared once (names as in shared/CONVENTIONS.md; scales: channels.py)."""

from __future__ import annotations

from controller_fmu import channels as ch
from fmu_common.variables import Causality, Kind, Var

DEFAULT_DEPTH = 100.0 * ch.FT          # m: 100 ft, the plant's default start depth
DEFAULT_SPEED = 25.34 * ch.FT          # m/s: the thesis's 15 kn demonstration speed

P, I, O = Causality.PARAMETER, Causality.INPUT, Causality.OUTPUT


def _plausible(channel: ch.Channel) -> dict:
    """min/max of an A/D input: beyond them a value is refused (channels.PLAUSIBLE_FACTOR says why)."""
    low, high = channel.plausible
    return {"minimum": low, "maximum": high}

R, N, B, S = Kind.REAL, Kind.INTEGER, Kind.BOOLEAN, Kind.STRING

CONTROLLER_VARIABLES: tuple[Var, ...] = (
    # inputs (A/D channels, quantised at every doStep: channels.py)
    Var("depth", R, I, DEFAULT_DEPTH, "measured depth, positive down (A/D port 00H, 1 LSB = 1 in)", "m", "ft",
        **_plausible(ch.DEPTH)),
    Var("pitch", R, I, 0.0, "measured pitch, positive bow up (A/D port 02H, 1 LSB = 2^-14 rad)", "rad", "deg",
        **_plausible(ch.PITCH)),
    Var("speed", R, I, DEFAULT_SPEED, "measured surge speed (A/D port 04H, 1 LSB = 0.001689 ft/s)",
        "m/s", "ft/s", **_plausible(ch.SPEED)),
    Var("ordered_depth", R, I, DEFAULT_DEPTH, "ordered depth (A/D port 06H, 1 LSB = 1 in)", "m", "ft",
        **_plausible(ch.ORDERED_DEPTH)),
    Var("ordered_pitch", R, I, 0.0, "ordered pitch (A/D port 08H, 1 LSB = 2^-14 rad)", "rad", "deg",
        **_plausible(ch.ORDERED_PITCH)),
    Var("c1", R, I, 10.0, "control weight of the stern plane, 8..12 (A/D port 0AH, 1 LSB = 2^-10; "
        "clamped to 8..12 by the firmware)", "1", **_plausible(ch.C1)),
    Var("c2", R, I, 10.0, "control weight of the bow plane, 8..12 (A/D port 0CH, 1 LSB = 2^-10; "
        "clamped to 8..12 by the firmware)", "1", **_plausible(ch.C2)),
    Var("iw1", N, I, 3, "depth-error weight selector 1..5 (A/D port 0EH; clamped to 1..5 by the firmware)"),
    Var("iw2", N, I, 3, "pitch-error weight selector 1..5 (A/D port 10H; clamped to 1..5 by the firmware)"),
    # outputs
    Var("stern_plane_order", R, O, 0.0, "stern-plane order from the D/A word (1 LSB = 2^-12 rad, "
        "-8..+7.99976 rad), computed from the sample at the start of the step", "rad", "deg"),
    Var("bow_plane_order", R, O, 0.0, "bow (fairwater) plane order from the D/A word (1 LSB = 2^-12 rad)",
        "rad", "deg"),
    Var("cycles", N, O, 0, "T-states of the last control pass (RST 7 to HLT); exact_timing false: the z80 "
        "package's counts (+1 per MOV r,M / MOV M,r / XCHG), true: Intel data-sheet counts"),
    Var("compute_time", R, O, 0.0, "cycles / clock_frequency: the pass's duration on the emulated CPU", "s"),
    Var("overrun", B, O, False, "compute_time > sample period: the pass would not fit between samples"),
    Var("adc_depth", N, O, ch.ZERO_WORD, "depth A/D word of the last sample (offset binary)"),
    Var("adc_pitch", N, O, ch.ZERO_WORD, "pitch A/D word of the last sample"),
    Var("adc_speed", N, O, ch.ZERO_WORD, "speed A/D word of the last sample"),
    Var("dac_stern", N, O, ch.ZERO_WORD, "stern-plane D/A word of the last pass (offset binary)"),
    Var("dac_bow", N, O, ch.ZERO_WORD, "bow-plane D/A word of the last pass"),
    Var("clamp_flags", N, O, 0, "what the last pass clamped (bits: 1 speed below table, 2 above, 4 iw1, "
        "8 iw2, 16 c1, 32 c2, 64 depth error limited, 128 pitch error limited, 256 stern D/A saturated, "
        "512 bow D/A saturated)"),
    Var("table_index", N, O, 0, "the speed index IU (1..18) the last pass used"),
    # parameters
    Var("clock_frequency", R, P, 2.0e6, "8080 clock frequency", "Hz", minimum=1.0),
    Var("error_limiter", B, P, True, "true: depth and pitch errors are limited to +-4 ft and +-10 deg "
        "(switch port 12H bit 0); false: unlimited (thesis Fig. 11)"),
    Var("firmware", S, P, "", "path to another ROM image (loaded at 0000H, same port/RAM interface); "
        "empty: the bundled ROM chosen by `gains`"),
    Var("sample_period", R, P, ch.DEFAULT_SAMPLE_PERIOD, "sampling interval h: every doStep must be this "
        "long; sets the derivative scale K = 1/(70 h) in RAM 8010H", "s", minimum=1e-3, maximum=60.0),
    Var("gains", S, P, ch.GainVariant.THESIS.value, "bundled ROM: 'thesis' or 'full' gain-table variant"),
    Var("exact_timing", B, P, False, "false: fast emulation, cycles in the z80 package's counts (+1 T-state "
        "per MOV r,M / MOV M,r / XCHG); true: exact Intel data-sheet T-states (slower)"),
)
