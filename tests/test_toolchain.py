"""Toolchain: golden cases, every opcode against an independent disassembler, outputs, CLI."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import z80

from controller_fmu.i8080 import IMM8, IMM16, OPCODES
from controller_fmu.build.toolchain import AssemblyError, ToolchainError, assemble
from fmu_common.errors import InputError, ProjectError

CASES = sorted((Path(__file__).parent / "asm_cases").glob("*.asm"))
SEPARATOR = ";==== expected"


def _split_case(path: Path) -> tuple[str, list[str]]:
    text = path.read_text()
    source, _, expected = text.partition(SEPARATOR)
    if not expected:
        raise ValueError(f"{path} has no '{SEPARATOR}' line")
    return source, [line for line in expected.splitlines()[1:] if line.strip()]


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
def test_golden_case(case: Path, tmp_path: Path) -> None:
    source, expected = _split_case(case)
    src = tmp_path / case.name
    src.write_text(source)
    out = tmp_path / "out"
    if expected[0].startswith("error: "):
        with pytest.raises(AssemblyError) as info:
            assemble(src, out)
        assert str(info.value).splitlines()[0] == expected[0][len("error: "):].format(file=src)
        assert not (out / f"{src.stem}.bin").exists()  # no partial image
        return
    result = assemble(src, out)
    dump = [f"{a:04X}: " + " ".join(f"{b:02X}" for b in result.image[a:a + 16])
            for a in range(0, len(result.image), 16)]
    symbols = " ".join(f"{k}={v:04X}" for k, v in sorted(result.symbols.items()))
    assert dump + [symbols] == expected


def _intel_text(mnemonic: str) -> str:
    """Template -> source text with concrete operands (n = 12H, nn = 1234H)."""
    return re.sub(r"\bn\b", "12H", re.sub(r"\bnn\b", "1234H", mnemonic))


def _z80_disasm_as_intel(code: bytes) -> tuple[str, int]:
    """The z80 package's i8080 disassembly, reduced to the table's Intel spelling.

    It tags operands with capital letters (Rb = register b, W0x1234 = word, rCnz = condition nz, ...);
    dropping them leaves lower-case Intel mnemonics.
    """
    text, size = z80.I8080Machine._disasm(code)
    text = re.sub(r"[A-Z]", "", text).upper().replace(", ", ",")
    if text.startswith("RST "):
        return f"RST {int(text[4:], 16) // 8}", size
    return re.sub(r"0X([0-9A-F]+)", lambda m: f"{int(m.group(1), 16):X}H", text), size


def _expected_bytes(code: int) -> bytes:
    op = OPCODES[code]
    if op.mnemonic.endswith(IMM16):
        return bytes([code, 0x34, 0x12])
    if op.mnemonic.endswith(IMM8):
        return bytes([code, 0x12])
    return bytes([code])


def test_every_documented_opcode_assembles_to_what_it_says(tmp_path: Path) -> None:
    assert len(OPCODES) == 244
    lines = ["\tORG\t0"] + [f"\t{_intel_text(op.mnemonic)}" for op in OPCODES.values()] + ["\tEND"]
    src = tmp_path / "all.asm"
    src.write_text("\n".join(lines) + "\n")
    image = assemble(src, tmp_path).image
    assert image == b"".join(_expected_bytes(c) for c in OPCODES)
    pos = 0
    for op in OPCODES.values():
        text, size = _z80_disasm_as_intel(image[pos:pos + 4])
        assert size == op.length, op.mnemonic
        assert text == _intel_text(op.mnemonic), op.mnemonic
        pos += size
    assert pos == len(image)


def test_listing_and_symbol_files(tmp_path: Path) -> None:
    src = tmp_path / "prog.asm"
    src.write_text("\tORG\t0\nSTART:\tLXI\tH,DATA\n\tMOV\tA,M\n\tRC\n\tCALL\tSTART\n\tHLT\nDATA:\tDB\t7\n\tEND\n")
    result = assemble(src, tmp_path / "build")
    assert result.image_path.read_bytes() == result.image == bytes.fromhex("210900 7E D8 CD0000 76 07")
    assert json.loads(result.symbols_path.read_text()) == {"START": 0, "DATA": 9}
    rows = result.listing_path.read_text().splitlines()
    # columns: line 0-4, address 6-9, bytes 12-23, T-states 25-30, source from 32
    assert [row[25:31].strip() for row in rows[2:8]] == ["10", "7", "11/5", "17", "7", ""]  # DB: none
    assert rows[7][:24].split() == ["7", "0009", "07"] and rows[7][32:] == "DATA:\tDB\t7"


def test_error_leaves_previous_outputs_untouched(tmp_path: Path) -> None:
    src = tmp_path / "prog.asm"
    src.write_text("\tORG\t0\n\tNOP\n\tEND\n")
    first = assemble(src, tmp_path)
    src.write_text("\tORG\t0\n\tMVI\tA,256\n\tEND\n")
    with pytest.raises(AssemblyError, match=r"prog\.asm:2: operand '256'"):
        assemble(src, tmp_path)
    assert first.image_path.read_bytes() == b"\x00"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_missing_source_is_an_assembly_error(tmp_path: Path) -> None:
    with pytest.raises(AssemblyError, match="cannot read"):
        assemble(tmp_path / "nope.asm", tmp_path)


def test_cli(tmp_path: Path) -> None:
    src = tmp_path / "p.asm"
    src.write_text("\tORG\t0\n\tJMP\t0\n\tEND\n")
    cmd = [sys.executable, "-m", "controller_fmu.build.toolchain"]
    ok = subprocess.run(cmd + [str(src), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert ok.returncode == 0 and "3 bytes" in ok.stdout
    assert "--out" in subprocess.run(cmd + ["--help"], capture_output=True, text=True).stdout
    src.write_text("\tORG\t0\n\tJMP\tX\n\tEND\n")
    bad = subprocess.run(cmd + [str(src), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.strip() == f"{src}:2: Undefined symbol 'X'"


def test_cli_binary_source_is_one_line_naming_file_line_and_byte(tmp_path: Path) -> None:
    src = tmp_path / "rom.asm"
    src.write_bytes(b"\tORG\t0\n\tNOP\n\xc3\x00\xff\x76\n")   # a ROM image given as source
    out = subprocess.run([sys.executable, "-m", "controller_fmu.build.toolchain", str(src), "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.splitlines() == [f"{src}:3: byte offset 12: byte C3H cannot be in a source file (it must "
                                       "be UTF-8 text without NUL bytes; is it a binary file?)"]
    src.write_bytes(b"\tORG\t0\n\x00\x01\tEND\n")                  # valid UTF-8, but NUL: binary too
    with pytest.raises(AssemblyError, match=r"rom\.asm:2: byte offset 7: byte 00H"):
        assemble(src, tmp_path)


def test_cli_shipped_firmware_alone_says_how_it_builds(tmp_path: Path) -> None:
    from controller_fmu.build.toolchain import SHIPPED_FIRMWARE
    out = subprocess.run([sys.executable, "-m", "controller_fmu.build.toolchain", str(SHIPPED_FIRMWARE),
                          "--out", str(tmp_path)], capture_output=True, text=True)
    assert out.returncode == 2
    [line] = out.stderr.splitlines()
    assert re.search(r"controller\.asm:\d+: Undefined symbol '\w+' \(and \d+ more errors\); the shipped "
                     r"firmware builds with: python -m controller_fmu.build.roms --out DIR$", line)


def test_end_ends_each_file_of_a_combined_source(tmp_path: Path) -> None:
    first, second = tmp_path / "a.asm", tmp_path / "b.asm"
    first.write_text("\tORG\t0\n\tNOP\n\tEND\n\tMVI\tA,300\n")    # below END: ignored, not an error
    second.write_text("\tHLT\n\tEND\nJUNK here\n")
    assert assemble([first, second], tmp_path, name="ab").image == b"\x00\x76"


def test_toolchain_errors_are_project_errors_and_a_bad_source_an_input_error():
    """build.py and every CLI catch ProjectError at the top: a toolchain failure reads as a message there."""
    assert issubclass(ToolchainError, ProjectError) and not issubclass(ToolchainError, InputError)
    assert issubclass(AssemblyError, ToolchainError) and issubclass(AssemblyError, InputError)
