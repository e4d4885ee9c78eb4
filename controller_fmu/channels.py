"""The controller's I/O channels, declared once: port, scale (one LSB in SI units), limits and flags.

This module is the single source of every I/O number the firmware, the FMU, the reference law, the tests
and docs/controller.md share: the firmware's EQUs are generated from it (`firmware_equates()`), the FMU
quantises its inputs with it and its variable descriptions quote it, the reference law reads the same
scales. The thesis's numbers behind them (speed step, error limits, sample period) are fmu_common.thesis's.

A/D and D/A words are 16-bit offset binary (8000H = 0, CONVENTIONS.md): word = 8000H + counts,
counts = round(value / lsb) (round half away from zero), saturated to 0000H..FFFFH. An input more than
PLAUSIBLE_FACTOR times beyond its A/D range is refused by the FMU (`Channel.plausible`), like NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum, IntFlag

from fmu_common import thesis
from fmu_common.units import DEG, FT, INCH

ZERO_WORD = 0x8000
# Beyond its range an A/D word saturates, as the hardware does; a value a thousand times beyond (a depth of
# 832 km, a pitch of 2000 rad) comes from no sensor but from a diverged or broken source, and a value near
# 1e308 cannot even be quantised (value / lsb overflows to infinity): the FMU refuses such values.
PLAUSIBLE_FACTOR = 1000.0


@dataclass(frozen=True)
class Channel:
    """One A/D or D/A channel: a 16-bit offset-binary word at `port` (low byte) and port + 1 (high byte)."""

    name: str
    port: int
    lsb: float               # SI value of one count (unit below)
    unit: str
    description: str
    symbol: str              # the firmware's EQU for the port
    wraps: bool = False      # a binary angle: the word is counts modulo 2^16 (a turn), not saturated

    def counts(self, value: float) -> int:
        """Nearest count (half away from zero), unsaturated."""
        scaled = value / self.lsb
        # int() truncates toward zero, so adding 0.5 away from zero rounds half away from zero
        return int(scaled + 0.5) if scaled >= 0.0 else -int(0.5 - scaled)

    def word(self, value: float) -> int:
        """The A/D word for an SI value: rounded to the nearest LSB, saturated to 0000H..FFFFH."""
        w = self.counts(value) + ZERO_WORD
        if self.wraps:
            return w & 0xFFFF
        return 0 if w < 0 else (0xFFFF if w > 0xFFFF else w)

    def value(self, word: int) -> float:
        """The SI value a word stands for."""
        return (word - ZERO_WORD) * self.lsb

    @property
    def lsb_text(self) -> str:
        """One LSB as the thesis writes it: a power of two in the SI unit ("2^-14 rad", "2^-10"), else in
        the thesis's unit ("1 in", "0.001689 ft/s")."""
        exponent = math.frexp(self.lsb)[1] - 1
        if self.lsb == 2.0 ** exponent:
            return f"2^{exponent}" + ("" if self.unit == "1" else f" {self.unit}")
        name, size = _LSB_UNITS[self.unit]
        return f"{self.lsb / size:.6g} {name}"

    @property
    def range(self) -> tuple[float, float]:
        return self.value(0), self.value(0xFFFF)

    @property
    def plausible(self) -> tuple[float, float]:
        """The input values the FMU accepts (SI): PLAUSIBLE_FACTOR times the A/D range either side of 0."""
        low, high = self.range
        return _round6(PLAUSIBLE_FACTOR * low), _round6(PLAUSIBLE_FACTOR * high)  # readable in messages


_LSB_UNITS = {"m": ("in", INCH), "m/s": ("ft/s", FT), "rad": ("deg", DEG)}   # SI unit -> the unit a non-binary LSB is written in


def _round6(x: float) -> float:
    return float(f"{x:.6g}")


# --- A/D inputs (the FMU latches these at every doStep) -----------------------------------------------
DEPTH_LSB = INCH                               # m: thesis, 1 LSB = 1 inch
PITCH_LSB = 2.0 ** -14                         # rad: 6.1e-5 rad = 0.0035 deg, range +-2 rad (+-114.6 deg)
SPEED_LSB = thesis.SPEED_STEP_FTPS / 1000.0 * FT     # m/s: 1/1000 of the table step, so IU = floor(counts / 1000)
WEIGHT_LSB = 2.0 ** -10                        # 1: c = 10 is 10240 counts, range +-32
INDEX_LSB = 1.0                                # 1: iw1, iw2 as plain integers

DEPTH = Channel("depth", 0x00, DEPTH_LSB, "m", "depth (keel), positive down", "PDEPTH")
PITCH = Channel("pitch", 0x02, PITCH_LSB, "rad", "pitch, positive bow up", "PPITCH")
SPEED = Channel("speed", 0x04, SPEED_LSB, "m/s", "surge speed u", "PSPEED")
ORDERED_DEPTH = Channel("ordered_depth", 0x06, DEPTH_LSB, "m", "ordered depth", "PZORD")
ORDERED_PITCH = Channel("ordered_pitch", 0x08, PITCH_LSB, "rad", "ordered pitch", "PTORD")
C1 = Channel("c1", 0x0A, WEIGHT_LSB, "1", "control weight of the stern plane", "PC1")
C2 = Channel("c2", 0x0C, WEIGHT_LSB, "1", "control weight of the bow (fairwater) plane", "PC2")
IW1 = Channel("iw1", 0x0E, INDEX_LSB, "1", "depth-error weight selector", "PIW1")
IW2 = Channel("iw2", 0x10, INDEX_LSB, "1", "pitch-error weight selector", "PIW2")
INPUTS: tuple[Channel, ...] = (DEPTH, PITCH, SPEED, ORDERED_DEPTH, ORDERED_PITCH, C1, C2, IW1, IW2)

SWITCH_PORT = 0x12           # input byte: panel switches
SWITCH_LIMITER = 0x01        # bit 0 set: error-channel limiter on
SWITCH_HEADING = 0x02        # bit 1 set: heading autopilot on (heading.asm drives the rudder)
SWITCH_TRIM = 0x04           # bit 2 set: trim loop on (trim.asm drives the pumps)

# Heading: a binary angle, 65536 counts per turn, so psi - psi_ordered as a 16-bit difference is the error
# wrapped to -180..+180 deg. Not in INPUTS (the nine words of the depth law): the FMU writes them beside.
HEADING_LSB = 2.0 * math.pi / 65536.0          # rad: 9.6e-5 rad = 0.0055 deg
HEADING = Channel("heading", 0x14, HEADING_LSB, "rad", "heading, positive bow to starboard", "PHDG", wraps=True)
ORDERED_HEADING = Channel("ordered_heading", 0x16, HEADING_LSB, "rad", "ordered heading", "PHORD", wraps=True)
HEADING_INPUTS: tuple[Channel, ...] = (HEADING, ORDERED_HEADING)

# --- D/A outputs and status -----------------------------------------------------------------------------
DAC_LSB = 2.0 ** -12         # rad: 2.4e-4 rad = 0.014 deg, range -8 .. +7.99976 rad (-458.4 .. +458.3 deg)
STERN = Channel("stern_plane_order", 0x20, DAC_LSB, "rad", "stern-plane order (D/A)", "PSTERN")
BOW = Channel("bow_plane_order", 0x22, DAC_LSB, "rad", "bow (fairwater) plane order (D/A)", "PBOW")
RUDDER = Channel("rudder_order", 0x28, DAC_LSB, "rad", "rudder order (D/A)", "PRUDDER")
PUMP_LSB = 2.0 ** -15        # 1: fraction of a pump's rated flow, range -1 .. +0.99997
TRIM_PUMP = Channel("trim_pump_order", 0x2A, PUMP_LSB, "1", "trim pump order, + moves water aft to forward "
                    "(D/A)", "PTRIMP")
BALLAST_PUMP = Channel("ballast_pump_order", 0x2C, PUMP_LSB, "1", "auxiliary tank pump order, + floods in "
                       "(D/A)", "PBALP")
OUTPUTS: tuple[Channel, ...] = (STERN, BOW)
AUX_OUTPUTS: tuple[Channel, ...] = (RUDDER, TRIM_PUMP, BALLAST_PUMP)
FLAGS_PORT = 0x24            # output word: ClampFlag bits of the last pass
IU_PORT = 0x26               # output byte: the speed index IU (1..18) the last pass used
STATUS_PORT = 0x2F           # output byte: written last in a pass, the low byte of the pass counter


class ClampFlag(IntFlag):
    """What the last pass had to clamp or limit (output word at FLAGS_PORT, FMU output `clamp_flags`)."""

    SPEED_LOW = 0x0001       # floor(u / SPEED_STEP_FTPS) < 1: IU clamped to 1
    SPEED_HIGH = 0x0002      # floor(u / SPEED_STEP_FTPS) > 18: IU clamped to 18
    IW1 = 0x0004             # iw1 outside 1..5: clamped
    IW2 = 0x0008             # iw2 outside 1..5: clamped
    C1 = 0x0010              # c1 outside 8..12: clamped
    C2 = 0x0020              # c2 outside 8..12: clamped
    DEPTH_LIMITED = 0x0040   # the limiter cut the depth error to +-DEPTH_ERROR_LIMIT_FT
    PITCH_LIMITED = 0x0080   # the limiter cut the pitch error to +-PITCH_ERROR_LIMIT_DEG
    STERN_SATURATED = 0x0100  # the stern D/A word is at 0000H or FFFFH
    BOW_SATURATED = 0x0200    # the bow D/A word is at 0000H or FFFFH
    HEADING_LIMITED = 0x0400  # the heading error was cut to +-HEADING_LIMIT_DEG
    RUDDER_SATURATED = 0x0800  # the rudder D/A word is at 0000H or FFFFH
    TRIM_SATURATED = 0x1000   # the trim pump order is at full flow (D/A word 0000H or FFFFH)
    BALLAST_SATURATED = 0x2000  # the auxiliary tank pump order is at full flow


# --- the law's fixed numbers ----------------------------------------------------------------------------
DEPTH_LIMIT_COUNTS = round(thesis.DEPTH_ERROR_LIMIT_FT * FT / DEPTH_LSB)    # 48: 4.0 ft = 48 in, exact
PITCH_LIMIT_COUNTS = round(thesis.PITCH_ERROR_LIMIT_DEG * DEG / PITCH_LSB)  # 2860 counts = 10.0014 deg
HEADING_LIMIT_DEG = 15.0     # deg: the heading error the law sees at most (always on: docs/gains.md 8)
HEADING_LIMIT_COUNTS = round(HEADING_LIMIT_DEG * DEG / HEADING_LSB)   # 2731 counts = 15.0018 deg
IU_MIN, IU_MAX = 1, 18
IW_MIN, IW_MAX = 1, 5
C_MIN_COUNTS = round(8.0 / WEIGHT_LSB)                     # 8192
C_MAX_COUNTS = round(12.0 / WEIGHT_LSB)                    # 12288
SPEED_COUNTS_PER_IU = 1000

# 5-point least-squares quadratic, derivative at the newest sample (docs/controller.md):
# dy/dt(t_4) = sum(DERIVATIVE_WEIGHTS[k] * y_k) / (DERIVATIVE_DIVISOR * h), y_0 oldest .. y_4 newest.
DERIVATIVE_WEIGHTS = (26, -27, -40, -13, 54)
DERIVATIVE_DIVISOR = 70
HISTORY = 5

# --- RAM the host writes (fixed addresses: part of the firmware's interface, also for other ROMs) -------
RAM_RATE_SCALE = 0x8010      # fp24 K = 1 / (70 h) in 1/s, written by the FMU after reset; reset sets the
                             # K of thesis.SAMPLE_PERIOD (0.5 s)
PASS_BUDGET = 2_000_000      # T-states: a pass that has not halted by then is a runaway (1 s at 2 MHz)
INIT_BUDGET = 200_000        # T-states for reset to the first HLT


def rate_scale(sample_period: float) -> float:
    """K = 1 / (70 h) in 1/s: turns sum(w_k y_k) into counts per second."""
    return 1.0 / (DERIVATIVE_DIVISOR * sample_period)


class GainVariant(Enum):
    """Which bundled ROM (built from which gain-table variant) the FMU runs."""

    THESIS = "thesis"
    FULL = "full"


class RateEstimator(Enum):
    """Which rate estimator the bundled ROM runs (separate ROM images: the 5-point ones stay as they were)."""

    LSQ5 = "lsq5"        # the thesis's 5-point least-squares derivative
    KALMAN = "kalman"    # steady-state Kalman filter (controller_fmu/design/kalman.py)


def rom_name(variant: GainVariant, estimator: RateEstimator) -> str:
    """The bundled ROM file of a gain variant and rate estimator (the 5-point ROMs keep their old names)."""
    suffix = "" if estimator is RateEstimator.LSQ5 else f"_{estimator.value}"
    return f"controller_{variant.value}{suffix}.bin"


def firmware_equates() -> str:
    """EQU lines for the firmware, generated from this module (the assembler source never repeats them)."""
    lines = ["; generated by controller_fmu/channels.py - do not edit"]

    def equ(name: str, value: int, comment: str) -> None:
        lines.append(f"{name:<15} EQU     {value:05X}H  ; {comment}")

    for ch in INPUTS + HEADING_INPUTS + OUTPUTS + AUX_OUTPUTS:
        equ(ch.symbol, ch.port, f"{ch.name} word, LSB {ch.lsb:.6g} {ch.unit}")
    equ("PSWITCH", SWITCH_PORT, "switch byte, bit 0 = error limiter on")
    equ("PFLAGS", FLAGS_PORT, "clamp flags word")
    equ("PIU", IU_PORT, "IU byte of the last pass")
    equ("PSTATUS", STATUS_PORT, "status byte (pass counter), written last")
    equ("SWLIM", SWITCH_LIMITER, "switch bit: limiter on")
    equ("SWHDG", SWITCH_HEADING, "switch bit: heading autopilot on")
    equ("SWTRIM", SWITCH_TRIM, "switch bit: trim loop on")
    equ("HLIM", HEADING_LIMIT_COUNTS, f"heading error limit, counts ({HEADING_LIMIT_DEG:g} deg)")
    for flag in ClampFlag:
        equ("F" + flag.name.replace("_", ""), flag.value, f"clamp flag {flag.name}")
    equ("ZLIM", DEPTH_LIMIT_COUNTS, f"depth error limit, counts ({thesis.DEPTH_ERROR_LIMIT_FT} ft)")
    equ("TLIM", PITCH_LIMIT_COUNTS, f"pitch error limit, counts ({thesis.PITCH_ERROR_LIMIT_DEG:g} deg)")
    equ("IUMIN", IU_MIN, "lowest table speed index")
    equ("IUMAX", IU_MAX, "highest table speed index")
    equ("IWMIN", IW_MIN, "lowest weight selector")
    equ("IWMAX", IW_MAX, "highest weight selector")
    equ("NHIST", HISTORY, "samples in the derivative window")
    equ("CMIN", C_MIN_COUNTS, "c lower clamp, counts (8.0)")
    equ("CMAX", C_MAX_COUNTS, "c upper clamp, counts (12.0)")
    equ("UPERIU", SPEED_COUNTS_PER_IU, f"speed counts per table step ({thesis.SPEED_STEP_FTPS} ft/s)")
    equ("RATEK", RAM_RATE_SCALE, "fp24 K = 1/(70 h), host-written")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class AdcWords:
    """One sample: the nine A/D words (16-bit offset binary) and the limiter switch."""

    depth: int
    pitch: int
    speed: int
    ordered_depth: int
    ordered_pitch: int
    c1: int
    c2: int
    iw1: int
    iw2: int
    limiter: bool = True

    def __post_init__(self) -> None:
        for channel, word in zip(INPUTS, self.sample()[0]):
            if not 0 <= word <= 0xFFFF:
                raise ValueError(f"A/D word {channel.name} = {word} is not in 0..0xFFFF")

    def sample(self) -> tuple[tuple[int, ...], bool]:
        """(the nine words in INPUTS order, limiter): the arguments of ControllerMachine.sample."""
        return (self.depth, self.pitch, self.speed, self.ordered_depth, self.ordered_pitch, self.c1, self.c2,
                self.iw1, self.iw2), self.limiter
