"""Where a Controller8080 control pass spends its time: per instruction class and per firmware routine, over the
passes of a closed-loop run (default the thesis's 60 ft depth change, 800 passes).

    python benchmarks/pass_profile.py [--scenario thesis-depth-60ft] [--fmus fmus/native] [--repeat 3]

1. The run, through our master with the pair in --fmus (the native pair by default: fast), records the words
   the controller sampled (its adc_* outputs) and what it answered (dac_stern, dac_bow, cycles).
2. Each pass is replayed on the z80 package's core (controller_fmu.firmware_runner, the pythonfmu FMU's
   machine) one instruction at a time, on the ROM the FMU carries for the scenario (its gains and rate
   estimator, rebuilt by controller_fmu.build.roms): each instruction's opcode, its T-states (controller_fmu.i8080's
   data-sheet table, taken or not taken from where it went; +1 in the z80 package's counts for MOV r,M, MOV M,r,
   XCHG) and the routine it belongs to. The replay must give every pass's two D/A words and T-state count
   as the run recorded them, bit for bit, or the tool stops: the profile is of the passes the run made.
3. Routines (routine_entries: the labels the firmware's sources CALL or name in a section header), named
   from the assembler's symbol table, and the pass itself (the RST 7 vector and the body it jumps to). An
   instruction's T-states count (self) for the routine whose frame it runs in, a frame begun by a CALL or by a
   JMP to a routine (a tail call: PTERM's JMP FADD, FMUL's JMP FRND), and (inclusive) for every routine on the
   call stack; "calls" counts both ways in.
4. Time per class: the core's own speed per opcode, measured on blocks of the same instruction repeated
   (--repeat timings, the fastest), averaged over the class with the pass's counts; opcodes a block cannot
   repeat (RET and the conditional returns, RST, PCHL, HLT) are not timed. The block times weighted by the
   pass's counts are set beside the pass's measured time at full speed (ControllerMachine.sample): how much of
   the pass's time straight-line speed explains.
The native FMU runs the same core (the z80 package's C++ header, controller_fmu/native/), so the counts
hold for it as they are and the time shares approximately. Not a test: times vary with load.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import z80  # noqa: E402

from controller_fmu import channels as ch  # noqa: E402
from controller_fmu.build.roms import build_roms  # noqa: E402
from controller_fmu.controller8080_fmu import adc_words  # noqa: E402
from controller_fmu.cpu import _OFF_HALTED, HLT, RST_T_STATES, SAMPLING_RST, Timing  # noqa: E402
from controller_fmu.firmware_runner import ControllerMachine  # noqa: E402
from controller_fmu.i8080 import EMULATOR_EXTRA_T_STATE, OPCODES  # noqa: E402
from orchestrator.connections import default_map  # noqa: E402
from orchestrator.master import run  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402

CLASSES = ("loads/moves", "arithmetic/logic", "rotates", "jumps", "calls/returns", "stack", "I/O",
           "machine control")


def instruction_class(code: int) -> str:
    """The class of an 8080 opcode, from its mnemonic (controller_fmu.i8080.OPCODES)."""
    word = OPCODES[code].mnemonic.split()[0]
    if word in ("MOV", "MVI", "LXI", "LDA", "STA", "LHLD", "SHLD", "LDAX", "STAX", "XCHG"):
        return "loads/moves"
    if word in ("RLC", "RRC", "RAL", "RAR"):
        return "rotates"
    if word == "JMP" or word == "PCHL" or (word[0] == "J" and len(word) <= 3):
        return "jumps"
    if word in ("CALL", "RET") or word.startswith("RST") or (word[0] in "CR" and word[1:] in
                                                              ("NZ", "Z", "NC", "C", "PO", "PE", "P", "M")):
        return "calls/returns"
    if word in ("PUSH", "POP", "XTHL", "SPHL"):
        return "stack"
    if word in ("IN", "OUT"):
        return "I/O"
    if word in ("EI", "DI", "NOP", "HLT"):
        return "machine control"
    return "arithmetic/logic"   # ADD..CMP, the immediates, INR/DCR, INX/DCX, DAD, DAA, CMA, STC, CMC


_CALLS = frozenset(c for c, op in OPCODES.items() if instruction_class(c) == "calls/returns" and op.length == 3)
_RETURNS = frozenset(c for c, op in OPCODES.items() if instruction_class(c) == "calls/returns" and op.length == 1
                     and not op.mnemonic.startswith("RST"))
_JMP = next(c for c, op in OPCODES.items() if op.mnemonic.startswith("JMP"))
_JUMPS = frozenset(c for c in OPCODES if instruction_class(c) == "jumps" and OPCODES[c].length == 3)
FIRMWARE = ROOT / "controller_fmu" / "firmware"


def routine_entries(symbols: dict[str, int]) -> set[int]:
    """Addresses of the firmware's routines, from its sources: every label a CALL names, and the labels a
    section header names (the comment line after a '; ----' rule: "; FSUB / FADD", "; FRND: round ...").
    A JMP to one of them is a tail call (PTERM's JMP FADD, FMUL's JMP FRND)."""
    names = set()
    for source in sorted(FIRMWARE.glob("*.asm")):
        lines = source.read_text().splitlines()
        for i, line in enumerate(lines):
            names.update(re.findall(r"^\s*(?:[A-Z0-9_]+:)?\s*C(?:ALL|NZ|Z|NC|C|PO|PE|P|M)\s+([A-Z][A-Z0-9_]*)",
                                    line))
            if line.startswith("; ---") and i + 1 < len(lines) and lines[i + 1].startswith("; "):
                head = lines[i + 1][2:].split(":")[0]
                names.update(w.strip() for w in head.split("/"))
    return {symbols[name] for name in names if name in symbols}


class Profile:
    """Counts over the traced passes."""

    def __init__(self):
        self.passes = 0
        self.count = Counter()          # opcode -> instructions executed
        self.datasheet = Counter()      # opcode -> data-sheet T-states
        self.z80 = Counter()            # opcode -> z80 package T-states
        self.self_t = Counter()         # routine entry -> z80 T-states of the instructions run in its frame
        self.inclusive_t = Counter()    # routine entry -> z80 T-states while it is on the call stack
        self.calls = Counter()          # routine entry -> calls
        self.vector = self.body = -1    # the RST 7 vector's address, the pass body's
        self.acknowledge = 0            # T-states of the RST 7 acknowledges (no instruction of the ROM)


def trace_pass(cm: ControllerMachine, words, limiter: bool, profile: Profile, routines: set[int]
               ) -> tuple[int, int, int]:
    """One pass, one instruction at a time; (stern word, bow word, T-states in the z80 package's counts).
    `routines`: the entry addresses a JMP to which is a tail call."""
    m = cm.machine
    cm.present_words(words, limiter)
    if not m.interrupt(SAMPLING_RST):
        raise SystemExit("the ROM refused the sampling interrupt")
    m._pending_t_states = 0     # the acknowledge, counted here instead
    total = RST_T_STATES
    profile.acknowledge += RST_T_STATES
    memory, step = m.memory, z80.I8080Machine.run
    count, datasheet, z80_t, self_t = profile.count, profile.datasheet, profile.z80, profile.self_t
    pc = vector = m.pc
    profile.vector = vector
    # the call stack: (routine entry, T-states when it was entered, SP holding its return address). A
    # return ends the frames whose return address it pops: robust to code that adjusts the stack itself.
    frames = [(vector, 0, m.sp)]
    while True:
        code = memory[pc]
        op = OPCODES[code]
        sp_before = m.sp if code in _RETURNS else 0
        if code == HLT:
            m.ticks_to_stop = 1000
            m.step_over_breakpoint()
        else:
            m.ticks_to_stop = 1   # one instruction: the core stops at the first instruction boundary
            step(m)
        next_pc = m.pc
        taken = next_pc != (pc + op.length) & 0xFFFF
        t = op.t_states if taken else op.t_states_not_taken
        t_z80 = t + (code in EMULATOR_EXTRA_T_STATE)
        total += t_z80
        count[code] += 1
        datasheet[code] += t
        z80_t[code] += t_z80
        self_t[frames[-1][0]] += t_z80
        if taken and code in _CALLS:
            profile.calls[next_pc] += 1
            frames.append((next_pc, total - t_z80, m.sp))
        elif taken and code in _JUMPS and next_pc in routines and next_pc != frames[-1][0] and len(frames) > 1:
            entry, start, sp = frames.pop()      # a tail call: the routine jumped to returns for the caller
            profile.inclusive_t[entry] += total - t_z80 - start
            profile.calls[next_pc] += 1
            frames.append((next_pc, total - t_z80, sp))
        elif taken and code in _RETURNS:
            while len(frames) > 1 and frames[-1][2] <= sp_before:
                entry, start, _ = frames.pop()
                profile.inclusive_t[entry] += total - start
        elif pc == vector and code == _JMP:
            profile.body = next_pc          # the pass body the vector jumps to: the name of the root frame
        if code == HLT:
            break
        pc = next_pc
    for entry, start, _ in frames:
        profile.inclusive_t[entry] += total - start
    profile.passes += 1
    return m.output_word(ch.STERN.port), m.output_word(ch.BOW.port), total


def closed_loop(scenario_name: str, fmus: Path):
    """The run's passes: (words, limiter) per step and what the controller answered (stern, bow, cycles)."""
    sc = load_scenario(scenario_name)
    r = run(sc, fmus / "SubmarinePlant.fmu", fmus / "Controller8080.fmu", default_map())
    passes = []
    for n in range(len(r.time) - 1):
        t = r.time[n]
        cmd = sc.commands_at(t)
        sampled = [int(r[f"controller.adc_{name}"][n + 1]) for name in ("depth", "pitch", "speed")]
        others = adc_words(0.0, 0.0, 0.0, cmd["ordered_depth"], cmd["ordered_pitch"], cmd["c1"], cmd["c2"],
                           cmd["iw1"], cmd["iw2"])[3:]
        answered = tuple(int(r[f"controller.{name}"][n + 1]) for name in ("dac_stern", "dac_bow", "cycles"))
        passes.append((sampled + others, sc.error_limiter, answered))
    return sc, passes


def _block(code: int, repeat: int) -> tuple[bytes, int] | None:
    """`repeat` copies of the instruction at 0100H with operands that keep it repeatable, then HLT; None for
    an opcode a block cannot repeat."""
    op = OPCODES[code]
    if code in _RETURNS or op.mnemonic.startswith("RST") or op.mnemonic in ("PCHL", "HLT"):
        return None
    origin = 0x0100
    out = bytearray()
    for _ in range(repeat):
        here = origin + len(out)
        if op.length == 1:
            out.append(code)
        elif op.length == 2:
            out += bytes((code, 0x40))      # IN/OUT port 40H, immediates 40H
        elif instruction_class(code) in ("jumps", "calls/returns"):
            nxt = here + 3                  # a jump or call to the next instruction: taken or not, it goes on
            out += bytes((code, nxt & 0xFF, nxt >> 8))
        else:
            out += bytes((code, 0x00, 0x90))  # LDA/STA/LHLD/SHLD/LXI 9000H: RAM
    out.append(HLT)
    return bytes(out), origin


def time_opcodes(codes, repeat: int, copies: int = 4000) -> dict[int, float]:
    """Seconds per instruction of the core at full speed, per opcode (the fastest of `repeat` timings, less
    a block of HLT alone)."""
    from controller_fmu.cpu import Machine8080

    def timed(image: bytes, origin: int) -> float:
        best = float("inf")
        for _ in range(repeat):
            m = Machine8080(image, origin=origin, timing=Timing.EMULATOR)
            start = time.perf_counter()
            for _ in range(20):
                m.pc, m.sp, m.hl, m.de, m.bc = origin, 0xC000, 0x9000, 0x9100, 0x9200
                m.run(1_000_000)
                m._state[_OFF_HALTED] = 0     # out of the halt state for the next round
            best = min(best, (time.perf_counter() - start) / 20)
        return best

    empty = timed(bytes((HLT,)), 0x0100)
    out = {}
    for code in codes:
        block = _block(code, copies)
        if block is not None:
            out[code] = max(0.0, timed(*block) - empty) / copies
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="thesis-depth-60ft")
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus" / "native", help="the pair that runs it")
    parser.add_argument("--repeat", type=int, default=3, help="timings per opcode block and of the pass")
    args = parser.parse_args(argv)
    for name in ("SubmarinePlant.fmu", "Controller8080.fmu"):
        if not (args.fmus / name).is_file():
            print(f"{args.fmus / name} is missing: run python build.py", file=sys.stderr)
            return 2
    sc, passes = closed_loop(args.scenario, args.fmus)
    estimator = ch.RateEstimator(sc.controller_parameters.get("rate_estimator", sc.rate_estimator))
    variant = ch.GainVariant(sc.controller_parameters.get("gains", ch.GainVariant.THESIS.value))
    with tempfile.TemporaryDirectory() as tmp:
        code, images = build_roms(Path(tmp), estimator)
    names = defaultdict(list)
    for name, address in code.symbols.items():
        names[address].append(name)

    routines = routine_entries(code.symbols)
    traced, plain = (ControllerMachine(images[variant], sc.sample_period, Timing.EMULATOR) for _ in range(2))
    profile = Profile()
    for i, (words, limiter, answered) in enumerate(passes):
        got = trace_pass(traced, words, limiter, profile, routines)
        if got != answered:
            raise SystemExit(f"pass {i}: the replay gives (stern, bow, T-states) {got}, the run recorded "
                             f"{answered}: not the run's passes")
    # the pass at full speed, on the same inputs (for the share the per-opcode times explain)
    best = float("inf")
    for _ in range(args.repeat):
        state = plain.save()
        start = time.perf_counter()
        for words, limiter, _ in passes:
            plain.sample(words, limiter)
        best = min(best, time.perf_counter() - start)
        plain.restore(state)
    per_pass = best / len(passes)
    seconds = time_opcodes(sorted(profile.count), args.repeat)

    n = profile.passes
    total_z80 = sum(profile.z80.values()) + profile.acknowledge
    total_ds = sum(profile.datasheet.values()) + profile.acknowledge
    print(f"{sc.name}: {n} passes replayed bit for bit ({variant.value} gains, {estimator.value}); per pass "
          f"{sum(profile.count.values()) / n:,.0f} instructions, {total_z80 / n:,.0f} T-states (z80 counts; "
          f"{total_ds / n:,.0f} data sheet), {per_pass * 1e6:,.0f} us on the z80 package's core at full speed "
          f"({per_pass / (total_z80 / n) * 1e9:.1f} ns per T-state)")
    print()
    print("| class | instructions / pass | share | T-states / pass (z80 counts) | share | ns per instruction on "
          "a block |")
    print("|---|---:|---:|---:|---:|---:|")
    by_class = {c: [0, 0, 0.0, 0] for c in CLASSES}   # instructions, T-states, timed seconds, timed instructions
    for op, k in profile.count.items():
        row = by_class[instruction_class(op)]
        row[0] += k
        row[1] += profile.z80[op]
        if op in seconds:
            row[2] += seconds[op] * k
            row[3] += k
    instructions = sum(profile.count.values())
    for c, (k, t, s, timed_k) in by_class.items():
        if k == 0:
            continue
        speed = f"{s / timed_k * 1e9:.1f}" + ("" if timed_k == k else f" ({timed_k / k:.0%} of them timed)") \
            if timed_k else "not timed"
        print(f"| {c} | {k / n:,.0f} | {k / instructions:.1%} | {t / n:,.0f} | {t / total_z80:.1%} | {speed} |")
    print(f"| RST 7 acknowledge | | | {profile.acknowledge / n:,.0f} | {profile.acknowledge / total_z80:.1%} | |")
    timed_total = sum(row[2] for row in by_class.values())
    print(f"\nAt their block speeds the timed instructions would take {timed_total / n * 1e6:,.0f} us of the "
          f"pass's {per_pass * 1e6:,.0f} us ({timed_total / n / per_pass:.0%}); not timed: "
          f"{', '.join(sorted({OPCODES[op].mnemonic for op in profile.count if op not in seconds}))}")
    print()
    print("| routine | calls / pass | self T-states / pass | share | inclusive T-states / pass | share |")
    print("|---|---:|---:|---:|---:|---:|")
    for entry, t in sorted(profile.self_t.items(), key=lambda kv: -kv[1]):
        if entry == profile.vector:
            name = "/".join(sorted(names.get(profile.body, ["?"]))) + " (the pass, from the RST 7 vector)"
        else:
            name = "/".join(sorted(names.get(entry, [f"{entry:04X}H"])))
        print(f"| {name} | {profile.calls[entry] / n:,.1f} | {t / n:,.0f} | {t / total_z80:.1%} | "
              f"{profile.inclusive_t[entry] / n:,.0f} | {profile.inclusive_t[entry] / total_z80:.1%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
