"""The generated parts of the docs: variable tables, the controller's memory map, measured T-states.

    python gendocs.py            # check: exit 1 naming every region that differs from what the code gives
    python gendocs.py --write    # rewrite those regions in place

A region is the text between a line `<!-- generated: NAME -->` and a line `<!-- end generated -->` in one
of the Markdown files in FILES; NAME picks its generator in GENERATORS. The rest of a file is hand-written.
Variable tables come from the FMUs' `Var` tables, addresses from the controller's symbol map (the build's
controller.sym.json), T-states from running the bundled ROMs. tests/test_docs.py runs the check.
"""

from __future__ import annotations

import argparse
import functools
import math
import re
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))

from fmu_common.errors import ProjectError  # noqa: E402

FILES = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "plant_fmu" / "README.md",
         ROOT / "controller_fmu" / "README.md")
COMMAND = "python gendocs.py --write"
_START = re.compile(r"^<!-- generated: (?P<name>[^>]+?) -->$")
_END = "<!-- end generated -->"


class DocsError(ProjectError):
    """A region that cannot be generated: unknown name, no end marker, nested markers."""


# --- generators ---------------------------------------------------------------------------------------------
def plant_variables() -> str:
    from fmu_common.variables import markdown_table
    from plant_fmu.variables import PLANT_VARIABLES
    return markdown_table(PLANT_VARIABLES)


def controller_variables() -> str:
    from controller_fmu.variables import CONTROLLER_VARIABLES
    from fmu_common.variables import markdown_table
    return markdown_table(CONTROLLER_VARIABLES)


@functools.cache
def _roms():
    """(AssemblyResult, {variant: ROM}) from controller_fmu.build.roms, as the FMU build makes them."""
    from controller_fmu.build.roms import build_roms
    with tempfile.TemporaryDirectory(prefix="gendocs-") as tmp:
        return build_roms(Path(tmp))


def _hex(address: int) -> str:
    return f"{address:04X}H"


def _span(first: int, last: int) -> str:
    return _hex(first) if first == last else f"{_hex(first)}–{_hex(last)}"


def controller_memory_map() -> str:
    from controller_fmu.build.roms import FIRMWARE, GAIN_ROWS, ROM_LIMIT
    code, _ = _roms()
    s = code.symbols
    stack = re.search(r"LXI\s+SP,\s*0?([0-9A-F]+)H", (FIRMWARE / "controller.asm").read_text(), re.I)
    scratch = max(a for a in s.values() if s["FPRAM"] <= a < s["RATEK"])
    variables = sorted((a, n) for n, a in s.items() if s["HISTZ"] <= a < s["RAMTOP"])
    rows = [
        ("0000H", "reset: `JMP START`"),
        ("0038H", "RST 7, the sampling interrupt: `JMP PASS`"),
        (_span(s["START"], s["GAINS"] - 1),
         f"code: START {_hex(s['START'])}, PASS {_hex(s['PASS'])}, subroutines, the fp24 library (FADD "
         f"{_hex(s['FADD'])}, FMUL {_hex(s['FMUL'])}), DWTS {_hex(s['DWTS'])} (derivative weights), "
         f"DEFK {_hex(s['DEFK'])} (K for h = 0.5 s), HGAINS {_hex(s['HGAINS'])} (heading gains by IU), TCL "
         f"{_hex(s['TCL'])} (trim loop constants); the library starts at its old page offset (FSUB "
         f"{_hex(s['FSUB'])}), the bytes before it are 00H"),
        (_span(s["GAINS"], s["GEND"] - 1),
         f"GAINS: {GAIN_ROWS} rows (18 × 5 × 5) of 8 fp24 gains = {s['GEND'] - s['GAINS']:,} bytes, the end "
         f"of the ROM image (GEND = {_hex(s['GEND'])})"),
        (_span(s["GEND"], ROM_LIMIT - 1), "free (a bundled ROM must end by "
                                           f"{_hex(ROM_LIMIT - 1)}: roms.ROM_LIMIT)"),
        (_span(s["FPRAM"], scratch), "fp24 scratch (FPRAM, fp24.asm)"),
        (_span(s["RATEK"], s["RATEK"] + 2),
         "RATEK: K = 1/(70 h) (fp24, 1/s), **written by the host** after reset (reset puts h = 0.5 s)"),
        (_span(s["HISTZ"], s["RAMTOP"] - 1),
         "firmware variables: " + ", ".join(f"{n} {_hex(a)}" for a, n in variables)),
        (f"{int(stack.group(1), 16):04X}H", "initial SP (`LXI SP` at START); the stack grows down"),
    ]
    lines = ["| range | use |", "|---|---|"] + [f"| {r} | {u} |" for r, u in rows]
    return "\n".join(lines)


def controller_port_map() -> str:
    from controller_fmu import channels as ch
    from controller_fmu.variables import CONTROLLER_VARIABLES
    from fmu_common.units import SI_UNITS
    from fmu_common.variables import by_name

    variables = by_name(CONTROLLER_VARIABLES)

    def number(value: float) -> str:
        return f"{int(value)}" if value == int(value) else f"{value:.4g}"

    def amount(value: float, channel) -> str:
        unit, shown = channel.unit, variables[channel.name].display
        text = number(value) if unit == "1" else f"{number(value)} {unit}"
        return text + (f" ({number(value * SI_UNITS[unit][1][shown])} {shown})" if shown else "")

    def lsb(channel) -> str:
        exponent = round(math.log2(channel.lsb))
        if channel.lsb == 2.0 ** exponent and exponent != 0:
            return f"2^{exponent}" + ("" if channel.unit == "1" else f" {channel.unit}") + \
                (f" = {amount(channel.lsb, channel)}" if channel.unit != "1" else "")
        return amount(channel.lsb, channel)

    def word_row(channel, direction: str) -> tuple[int, str]:
        low, high = channel.range
        return channel.port, (f"| {channel.port:02X}/{channel.port + 1:02X} | {direction} | `{channel.name}` "
                              f"({channel.symbol}) | {lsb(channel)} | {amount(low, channel)} .. "
                              f"{amount(high, channel)} |")

    bits = ", ".join(f"bit {mask.bit_length() - 1} = {what} (`{name}`)" for mask, what, name in (
        (ch.SWITCH_LIMITER, "error limiter on", "error_limiter"),
        (ch.SWITCH_HEADING, "heading autopilot on", "heading_autopilot"),
        (ch.SWITCH_TRIM, "trim loop on", "trim_control")))
    rows = [word_row(c, "in") for c in ch.INPUTS + ch.HEADING_INPUTS] + \
        [word_row(c, "out") for c in ch.OUTPUTS + ch.AUX_OUTPUTS] + [
        (ch.SWITCH_PORT, f"| {ch.SWITCH_PORT:02X} | in | switches: {bits} | | |"),
        (ch.FLAGS_PORT, f"| {ch.FLAGS_PORT:02X}/{ch.FLAGS_PORT + 1:02X} | out | clamp flags word "
                        f"(`clamp_flags`): " + ", ".join(f"{f.value} {f.name}" for f in ch.ClampFlag) + " | | |"),
        (ch.IU_PORT, f"| {ch.IU_PORT:02X} | out | the speed index IU used (`table_index`) | 1 | "
                     f"{ch.IU_MIN} .. {ch.IU_MAX} |"),
        (ch.STATUS_PORT, f"| {ch.STATUS_PORT:02X} | out | status: low byte of the pass counter, written last "
                         f"| | |"),
    ]
    return "\n".join(["| port | dir | channel (FMU variable, EQU) | 1 LSB | range |", "|---|---|---|---|---|"]
                     + [row for _, row in sorted(rows)])


def controller_pass_t_states() -> str:
    from benchmarks.pass_t_states import CLOCK_HZ, POINTS, SEED, longest, markdown, measure_all
    from fmu_common.thesis import SAMPLE_PERIOD
    with tempfile.TemporaryDirectory() as tmp:
        samples = measure_all(Path(tmp), POINTS, SEED)
    worst = max(int(s.datasheet.max()) for s in samples)
    period = SAMPLE_PERIOD
    return (markdown(samples) + "\n\n"
            f"Longest pass measured at 2 MHz: {longest(samples)};\n"
            f"the longest is 1/{period / (worst / CLOCK_HZ):.0f} of the default {period} s sample period.")


def fp24_costs() -> str:
    from benchmarks.bench_cpu import CLOCK_HZ, routine_costs
    samples = 2000
    lines = [f"Data-sheet T-states from entry to RET (the caller's CALL, 17, not included), {samples:,} random",
             "operands per routine (`python benchmarks/bench_cpu.py` prints the same table):", "",
             "| routine | min | mean | max | mean µs at 2 MHz |", "|---|---:|---:|---:|---:|"]
    for name, lo, mean, hi in routine_costs(samples):
        name = name.replace("|", "\\|")
        lines.append(f"| {name} | {lo:,} | {mean:,.0f} | {hi:,} | {mean / CLOCK_HZ * 1e6:.0f} |")
    return "\n".join(lines)


GENERATORS: dict[str, Callable[[], str]] = {
    "variables SubmarinePlant": plant_variables,
    "variables Controller8080": controller_variables,
    "memory-map Controller8080": controller_memory_map,
    "port-map Controller8080": controller_port_map,
    "pass-t-states Controller8080": controller_pass_t_states,
    "fp24-costs": fp24_costs,
}


@functools.cache
def generated(name: str) -> str:
    return GENERATORS[name]().rstrip("\n") + "\n"


# --- regions ------------------------------------------------------------------------------------------------
def render(text: str, path: Path) -> tuple[str, list[tuple[str, int, bool]]]:
    """The text with every region regenerated, and (name, line, up to date) for each region found."""
    lines = text.splitlines(keepends=True)
    out: list[str] = []
    found: list[tuple[str, int, bool]] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        out.append(line)
        start = _START.match(line.strip())
        i += 1
        if line.strip() == _END:
            raise DocsError(f"{_where(path)}:{i}: '{_END}' without a '<!-- generated: NAME -->' above it")
        if not start:
            continue
        name, first = start["name"], i
        if name not in GENERATORS:
            raise DocsError(f"{_where(path)}:{first}: unknown generated region '{name}' "
                            f"(known: {', '.join(GENERATORS)})")
        body = i
        while i < len(lines) and lines[i].strip() != _END:
            if _START.match(lines[i].strip()):
                raise DocsError(f"{_where(path)}:{i + 1}: region '{name}' (line {first}) is not closed "
                                f"before the next one")
            i += 1
        if i == len(lines):
            raise DocsError(f"{_where(path)}:{first}: region '{name}' has no '{_END}'")
        out.append(generated(name))
        out.append(lines[i])
        found.append((name, first, "".join(lines[body:i]) == generated(name)))
        i += 1
    return "".join(out), found


def _where(path: Path) -> str:
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def check(files: Iterable[Path] | None = None, expect_all: bool = True) -> list[str]:
    """One line per region that differs from its generator; with expect_all, also per unused generator."""
    files = list(FILES if files is None else files)
    problems, used = [], set()
    for path in files:
        _, found = render(path.read_text(encoding="utf-8"), path)
        for name, line, current in found:
            used.add(name)
            if not current:
                problems.append(f"{_where(path)}:{line}: region '{name}' differs from the code")
    if expect_all:
        problems += [f"generator '{name}' has no region in any file of gendocs.FILES"
                     for name in GENERATORS if name not in used]
    return problems


def write(files: Iterable[Path] | None = None) -> list[Path]:
    """Regenerate every region; returns the files that changed."""
    changed = []
    for path in FILES if files is None else files:
        text = path.read_text(encoding="utf-8")
        new, _ = render(text, path)
        if new != text:
            path.write_text(new, encoding="utf-8")
            changed.append(path)
    return changed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the regions that differ")
    args = parser.parse_args(argv)
    try:
        if args.write:
            for path in write():
                print(f"rewrote {_where(path)}")
        problems = check()
    except DocsError as exc:
        print(f"gendocs: error: {exc}", file=sys.stderr)
        return 2
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems and not args.write:
        print(f"run: {COMMAND}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
