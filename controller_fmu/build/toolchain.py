"""Build-time 8080 toolchain: Intel-mnemonic source -> ROM image, listing with T-states, JSON symbol map.

The assembler is um80 (MACRO-80 compatible; labels, EQU, ORG, DB/DW/DS, expressions, HIGH/LOW, line-numbered
errors). It is GPL, so it runs as a separate process (`python -m um80.um80`, then `python -m um80.ul80` to link)
and none of its code is imported. um80 silently truncates out-of-range operands (MVI A,300 gives 2CH,
LXI H,70000 gives 1170H), so this module adds a range guard:

* every 8-bit operand (MVI, the immediate ALU group, IN, OUT, DB items) is re-assembled as `DW (expr)` in a
  shadow copy of the source, with `$` replaced by the address of its line, and its 16-bit value must lie in
  -128..255;
* a numeric literal above 0FFFFH anywhere in an operand is an error (16-bit arithmetic overflow inside an
  expression such as 0FFFFH+2 is not detected).

The guard parses lines itself, so macros, conditional assembly and INCLUDE are refused.

Outputs (in out_dir, written through a temp file and renamed, so a failed build leaves no partial image):
  NAME.bin        the image from `origin` (default 0x0000) to the last byte the source emits (DS areas are
                  not filled), the ROM the Machine8080 loads at `origin`
  NAME.lst        address, bytes, data-sheet T-states and source line for every line
  NAME.sym.json   {"SYMBOL": address} for every label and EQU (upper case, as MACRO-80 folds names)
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from collections.abc import Sequence
from pathlib import Path

from controller_fmu.i8080 import OPCODES
from fmu_common.errors import InputError, ProjectError
from fmu_common.files import MAX_TEXT_INPUT, atomic_write, read_bounded


class ToolchainError(ProjectError):
    """Base of the toolchain's errors; itself: the toolchain misread its own output (listing, Intel HEX)."""


class AssemblyError(ToolchainError, InputError):
    """The source does not assemble; the message reads `file:line: problem`."""


@dataclass(frozen=True)
class ListingLine:
    line: int | None        # source line number; None for a continuation line of a long DB/DW
    address: int | None
    data: bytes
    source: str


@dataclass(frozen=True)
class AssemblyResult:
    image: bytes
    origin: int
    symbols: dict[str, int]
    image_path: Path
    listing_path: Path
    symbols_path: Path


IMM8_FIRST = frozenset(("ADI", "ACI", "SUI", "SBI", "ANI", "XRI", "ORI", "CPI", "IN", "OUT"))
UNSUPPORTED = frozenset(("MACRO", "REPT", "IRP", "IRPC", "INCLUDE", "MACLIB", "IF", "IFE", "IFT", "IFF", "IF1",
                         "IF2", "IFDEF", "IFNDEF", "IFB", "IFNB", "IFIDN", "IFDIF", ".Z80", "COND"))
DATA_DIRECTIVES = frozenset(("DB", "DW", "DS", "DEFB", "DEFW", "DEFS", "DC"))
_ERROR_RE = re.compile(r"^(?:Error|Warning) at line (\d+): (.*)$", re.MULTILINE)
# um80 prints an address past FFFFH with five digits; the toolchain refuses such lines (_check_top)
_LISTING_RE = re.compile(r"^([ \d]{5})  ([0-9A-F]{4,5}|    )  (.{0,12})(?:  (.*))?$")
_NUMBER_RE = re.compile(r"(?<![\w$?@'])([0-9][0-9A-F]*[HhOoQqBbDd]?)(?![\w$?@])", re.IGNORECASE)
_DOLLAR_RE = re.compile(r"(?<![\w$?@])\$(?![\w$?@])")


@dataclass(frozen=True)
class _Statement:
    line: int
    mnemonic: str      # upper case, "" for label-only / comment lines
    operands: list[str]


def _strip_comment(text: str) -> str:
    quote = None
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == ";":
            return text[:i]
    return text


def _split_operands(text: str) -> list[str]:
    parts, depth, quote, current = [], 0, None, []
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(current).strip())
            current = []
            continue
        current.append(ch)
    tail = "".join(current).strip()
    if tail or parts:
        parts.append(tail)
    return parts


def _parse(text: str) -> list[_Statement]:
    statements = []
    for number, raw in enumerate(text.splitlines(), start=1):
        body = _strip_comment(raw).strip()
        body = re.sub(r"^[A-Za-z_.?@$][\w.?@$]*::?\s*", "", body)   # label with colon
        words = body.split(None, 1)
        if not words:
            statements.append(_Statement(number, "", []))
            continue
        first, rest = words[0].upper(), (words[1] if len(words) > 1 else "")
        second = rest.split(None, 1)
        if second and second[0].upper() == "MACRO":  # NAME MACRO args
            statements.append(_Statement(number, "MACRO", []))
            continue
        if second and second[0].upper() in ("EQU", "SET", "DEFL", "=", "ASET"):  # NAME EQU expr
            statements.append(_Statement(number, second[0].upper(),
                                         [second[1].strip()] if len(second) > 1 else []))
            continue
        statements.append(_Statement(number, first, _split_operands(rest)))
    return statements


def _is_string(operand: str) -> bool:
    return len(operand) >= 2 and operand[0] in "'\"" and operand[-1] == operand[0] \
        and operand[0] not in operand[1:-1]


def _literal_value(token: str) -> int | None:
    t = token.upper()
    for suffix, base in (("H", 16), ("O", 8), ("Q", 8), ("B", 2), ("D", 10)):
        if t.endswith(suffix):
            try:
                return int(t[:-1], base)
            except ValueError:
                pass
    try:
        return int(t, 10)
    except ValueError:
        return None


def _eight_bit_operands(st: _Statement) -> list[str]:
    if st.mnemonic == "MVI" and len(st.operands) == 2:
        return [st.operands[1]]
    if st.mnemonic in IMM8_FIRST and st.operands:
        return [st.operands[0]]
    if st.mnemonic in ("DB", "DEFB"):
        return [op for op in st.operands if op and not _is_string(op)]
    return []


def _pre_scan(path: Path, statements: list[_Statement]) -> None:
    for st in statements:
        if st.mnemonic in UNSUPPORTED:
            raise AssemblyError(f"{path}:{st.line}: {st.mnemonic} is not supported (the range guard reads "
                                "plain statements only)")
        for operand in st.operands:
            if st.mnemonic in ("EQU", "SET", "DEFL", "=", "ASET", "DB", "DEFB") and _is_string(operand):
                continue
            for token in _NUMBER_RE.findall(re.sub(r"'[^']*'|\"[^\"]*\"", "", operand)):
                value = _literal_value(token)
                if value is not None and value > 0xFFFF:
                    raise AssemblyError(f"{path}:{st.line}: number {token} does not fit in 16 bits")


def _run_tool(module: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, capture_output=True, text=True,
                          check=False)


def _um80(path: Path, text: str, work: Path, stem: str) -> list[ListingLine]:
    """Assemble `text` (reported as `path`) in `work`; return the parsed listing."""
    src = work / f"{stem}.mac"
    src.write_text(text)
    proc = _run_tool("um80.um80", ["--aseg", "-g", "-o", f"{stem}.rel", "-l", f"{stem}.prn", src.name], work)
    messages = _ERROR_RE.findall(proc.stdout + proc.stderr)
    if proc.returncode != 0 or any(m for m in proc.stderr.splitlines() if m.startswith("Error")):
        if messages:
            raise AssemblyError("\n".join(f"{path}:{line}: {msg.strip()}" for line, msg in messages))
        raise AssemblyError(f"{path}: um80 failed: {(proc.stderr or proc.stdout).strip()}")
    return _parse_listing((work / f"{stem}.prn").read_text())


def _parse_listing(text: str) -> list[ListingLine]:
    lines = []
    for raw in text.splitlines():
        m = _LISTING_RE.match(raw)
        if not m:
            raise ToolchainError(f"unexpected um80 listing line: {raw!r}")
        number, addr, cells, source = m.groups()
        data = bytes(int(cell[:2], 16) for cell in cells.split())
        lines.append(ListingLine(int(number) if number.strip() else None,
                                 int(addr, 16) if addr.strip() else None, data, source or ""))
    return lines


def _check_top(path: Path, listing: list[ListingLine]) -> None:
    """Code must end at FFFFH: um80 goes on counting past it and the linker would emit bytes at 10000H+."""
    line = None
    for ln in listing:
        line = ln.line if ln.line is not None else line
        if ln.address is not None and ln.address + len(ln.data) > 0x10000:
            raise AssemblyError(f"{path}:{line}: code runs past FFFFH (to {ln.address + len(ln.data) - 1:X}H)")


def _check_ranges(path: Path, text: str, statements: list[_Statement], listing: list[ListingLine],
                  work: Path) -> None:
    address_of = {ln.line: ln.address for ln in listing if ln.line is not None and ln.address is not None}
    checks = []  # (line, operand)
    for st in statements:
        for operand in _eight_bit_operands(st):
            here = address_of.get(st.line, 0)
            checks.append((st.line, operand, _DOLLAR_RE.sub(f"0{here:04X}H", operand)))
    if not checks:
        return
    body = [line for line, st in zip(text.splitlines(), statements) if st.mnemonic != "END"]
    first_check = len(body) + 1
    body += [f"\tDW\t({expr})" for _, _, expr in checks] + ["\tEND"]
    shadow = _um80(path, "\n".join(body) + "\n", work, "shadow")
    values = {ln.line: ln.data for ln in shadow if ln.line is not None and ln.line >= first_check}
    for index, (line, operand, _) in enumerate(checks):
        data = values[first_check + index]
        value = data[0] | data[1] << 8
        if not (value <= 0xFF or value >= 0xFF80):
            raise AssemblyError(f"{path}:{line}: operand {operand!r} = {value} ({value:#06x}) "
                                "does not fit in 8 bits (-128..255)")


def _parse_hex(text: str) -> dict[int, int]:
    memory: dict[int, int] = {}
    for record in text.split():
        if not record.startswith(":"):
            raise ToolchainError(f"bad Intel HEX record {record!r}")
        raw = bytes.fromhex(record[1:])
        if sum(raw) & 0xFF:
            raise ToolchainError(f"Intel HEX checksum error in {record!r}")
        count, address, kind = raw[0], raw[1] << 8 | raw[2], raw[3]
        if kind == 1:
            break
        if kind == 0:
            for i, value in enumerate(raw[4:4 + count]):
                memory[address + i] = value
    return memory


def _link(path: Path, work: Path) -> tuple[dict[int, int], dict[str, int]]:
    proc = _run_tool("um80.ul80", ["-x", "--no-ds-zeros", "-p", "0", "-S", "main.sym", "-o", "main.hex",
                                   "main.rel"], work)
    if proc.returncode != 0:
        raise AssemblyError(f"{path}: link failed: {(proc.stderr or proc.stdout).strip()}")
    symbols = {}
    for row in (work / "main.sym").read_text().splitlines():
        value, _, name = row.strip().partition(" ")
        if name and not name.startswith("__"):
            symbols[name.strip()] = int(value, 16)
    return _parse_hex((work / "main.hex").read_text()), symbols


def _format_listing(listing: list[ListingLine], spans: list[tuple[Path, int, int]]) -> str:
    out = ["LINE  ADDR  BYTES        T      SOURCE"]
    starts = {first: path for path, first, _ in spans} if len(spans) > 1 else {}
    offset = 0
    for ln in listing:
        if ln.line in starts:
            out.append(f"; ---- {starts[ln.line].name}")
            offset = ln.line - 1
        t = ""
        words = _strip_comment(ln.source).strip()
        words = re.sub(r"^[A-Za-z_.?@$][\w.?@$]*::?\s*", "", words).split()
        if ln.data and ln.line is not None and words and words[0].upper() not in DATA_DIRECTIVES:
            op = OPCODES.get(ln.data[0])
            if op is not None:
                t = str(op.t_states) if op.t_states == op.t_states_not_taken \
                    else f"{op.t_states}/{op.t_states_not_taken}"
        number = f"{ln.line - offset:5d}" if ln.line is not None else "     "
        addr = f"{ln.address:04X}" if ln.address is not None else "    "
        cells = " ".join(f"{b:02X}" for b in ln.data)
        out.append(f"{number} {addr}  {cells:<12} {t:<6} {ln.source}".rstrip())
    return "\n".join(out) + "\n"


def _write_atomic(target: Path, data: bytes) -> None:
    atomic_write(target, data)


def _read_source(path: Path) -> str:
    """The text of a source file; a binary or undecodable file is an AssemblyError naming the byte."""
    data = read_bounded(path, MAX_TEXT_INPUT, f"{path}: cannot read", AssemblyError)
    try:
        text = data.decode("utf-8")
        bad = data.find(b"\0")  # valid UTF-8, but no source has NUL bytes: a binary file
    except UnicodeDecodeError as exc:
        bad = exc.start
    if bad >= 0:
        line = data.count(b"\n", 0, bad) + 1
        raise AssemblyError(f"{path}:{line}: byte offset {bad}: byte {data[bad]:02X}H cannot be in a source "
                            f"file (it must be UTF-8 text without NUL bytes; is it a binary file?)")
    return text


def _through_end(text: str) -> list[str]:
    """The lines of `text` up to and including its first END statement: END ends the source."""
    lines = text.splitlines()
    for st in _parse(text):
        if st.mnemonic == "END":
            return lines[:st.line]
    return lines


def _combine(sources: list[Path]) -> tuple[str, list[tuple[Path, int, int]]]:
    """Concatenate sources, each up to its END; the map turns a line of the whole back into (file, line)."""
    texts, spans, first = [], [], 1
    for index, path in enumerate(sources):
        lines = _through_end(_read_source(path))
        if index < len(sources) - 1 and lines and _parse(lines[-1])[0].mnemonic == "END":
            lines[-1] = ""  # the END of a file before the last ends that file, not the assembly
        spans.append((path, first, len(lines)))
        texts.append("\n".join(lines))
        first += len(lines)
    return "\n".join(texts) + "\n", spans


def _relocate_message(message: str, combined: Path, spans: list[tuple[Path, int, int]]) -> str:
    def fix(match: re.Match) -> str:
        line = int(match.group(1))
        for path, first, count in spans:
            if first <= line < first + count:
                return f"{path}:{line - first + 1}:"
        return match.group(0)
    return re.sub(rf"^{re.escape(str(combined))}:(\d+):", fix, message, flags=re.MULTILINE)


def assemble(source: Path | Sequence[Path], out_dir: Path, origin: int = 0x0000,
             name: str | None = None) -> AssemblyResult:
    """Assemble `source` (one file, or several assembled as one text in order, e.g. [program, fp24.asm])
    into out_dir/NAME.bin, NAME.lst, NAME.sym.json (NAME = `name` or the first file's stem).
    Raises AssemblyError with `file:line: message`."""
    sources = [Path(source)] if isinstance(source, (str, Path)) else [Path(p) for p in source]
    if not sources:
        raise AssemblyError("no source files given")
    out_dir = Path(out_dir)
    combined = sources[0] if len(sources) == 1 else Path("<combined>")
    text, spans = _combine(sources)
    try:
        statements = _parse(text)
        _pre_scan(combined, statements)
        with tempfile.TemporaryDirectory(prefix="asm8080-") as tmp:
            work = Path(tmp)
            listing = _um80(combined, text, work, "main")
            _check_top(combined, listing)
            _check_ranges(combined, text, statements, listing, work)
            memory, symbols = _link(combined, work)
    except AssemblyError as exc:
        if len(sources) == 1:
            raise
        raise AssemblyError(_relocate_message(str(exc), combined, spans)) from None
    if memory and min(memory) < origin:
        raise AssemblyError(f"{sources[0]}: code at {min(memory):#06x} lies below the image origin "
                            f"{origin:#06x}")
    end = max(memory) + 1 if memory else origin
    image = bytes(memory.get(a, 0) for a in range(origin, end))
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = name or sources[0].stem
    image_path, listing_path = out_dir / f"{stem}.bin", out_dir / f"{stem}.lst"
    symbols_path = out_dir / f"{stem}.sym.json"
    _write_atomic(listing_path, _format_listing(listing, spans).encode())
    _write_atomic(symbols_path, (json.dumps(symbols, indent=1, sort_keys=True) + "\n").encode())
    _write_atomic(image_path, image)  # last: an image on disk means the build succeeded
    return AssemblyResult(image, origin, symbols, image_path, listing_path, symbols_path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m controller_fmu.build.toolchain",
                                     description="Assemble 8080 source (Intel mnemonics) into a ROM image, "
                                                 "a listing with T-states and a JSON symbol map.")
    parser.add_argument("source", type=Path, help="the .asm file")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--origin", type=lambda s: int(s, 0), default=0,
                        help="first address of the image (default 0x0000)")
    args = parser.parse_args(argv)
    try:
        result = assemble(args.source, args.out, args.origin)
    except AssemblyError as exc:
        print(_one_line(exc, args.source), file=sys.stderr)
        return 2
    except ToolchainError as exc:
        print(f"toolchain: internal error: {exc}", file=sys.stderr)
        return 1
    print(f"{result.image_path}: {len(result.image)} bytes from {result.origin:#06x}, "
          f"{len(result.symbols)} symbols")
    return 0


SHIPPED_FIRMWARE = Path(__file__).resolve().parents[1] / "firmware" / "controller.asm"


def _one_line(exc: AssemblyError, source: Path) -> str:
    """The first error of `exc`, with a count of the others (they often follow from the first)."""
    errors = str(exc).splitlines() or ["assembly failed"]
    line = errors[0] + (f" (and {len(errors) - 1} more errors)" if len(errors) > 1 else "")
    if source.resolve() == SHIPPED_FIRMWARE:  # its EQUs and tables are generated: it never assembles alone
        line += "; the shipped firmware builds with: python -m controller_fmu.build.roms --out DIR"
    return line


if __name__ == "__main__":
    sys.exit(main())
