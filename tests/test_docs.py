"""The docs' generated regions (gendocs.py) equal what the code gives, and the check catches drift."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest

import gendocs

REGION = "<!-- generated: variables SubmarinePlant -->\n{body}<!-- end generated -->\n"


def test_every_generated_region_is_up_to_date():
    problems = gendocs.check()
    assert not problems, "\n".join(problems) + f"\nThe docs differ from the code: run {gendocs.COMMAND}"


def test_each_fmu_readme_carries_its_variable_table():
    for path, name in ((gendocs.ROOT / "plant_fmu" / "README.md", "SubmarinePlant"),
                       (gendocs.ROOT / "controller_fmu" / "README.md", "Controller8080")):
        _, found = gendocs.render(path.read_text(encoding="utf-8"), path)
        assert [n for n, _, _ in found] == [f"variables {name}"]


def test_a_stale_table_is_reported_and_rewritten(tmp_path: Path):
    doc = tmp_path / "doc.md"
    fresh = REGION.format(body=gendocs.generated("variables SubmarinePlant"))
    doc.write_text("# Title\n\n" + fresh.replace("| `depth` | output |", "| `depth_ft` | output |") + "tail\n")
    assert gendocs.check([doc], expect_all=False) == [f"{doc}:3: region 'variables SubmarinePlant' differs "
                                                      "from the code"]
    assert gendocs.write([doc]) == [doc]
    assert doc.read_text() == "# Title\n\n" + fresh + "tail\n"
    assert gendocs.check([doc], expect_all=False) == []


def test_a_generator_without_a_region_is_reported(tmp_path: Path):
    doc = tmp_path / "doc.md"
    doc.write_text(REGION.format(body=gendocs.generated("variables SubmarinePlant")))
    problems = gendocs.check([doc])
    assert "generator 'variables Controller8080' has no region in any file of gendocs.FILES" in problems


@pytest.mark.parametrize("text, message", [
    ("<!-- generated: variables Nobody -->\n<!-- end generated -->\n", "doc.md:1: unknown generated region"),
    ("<!-- generated: variables SubmarinePlant -->\n| old |\n", "doc.md:1: region 'variables SubmarinePlant' "
                                                               "has no '<!-- end generated -->'"),
    ("<!-- generated: variables SubmarinePlant -->\n<!-- generated: variables Controller8080 -->\n"
     "<!-- end generated -->\n", "doc.md:2: region 'variables SubmarinePlant' (line 1) is not closed"),
    ("text\n<!-- end generated -->\n", "doc.md:2: '<!-- end generated -->' without"),
])
def test_malformed_regions_are_refused_with_file_and_line(tmp_path: Path, text: str, message: str):
    doc = tmp_path / "doc.md"
    doc.write_text(text)
    with pytest.raises(gendocs.DocsError, match=message.replace("(", r"\(").replace(")", r"\)")):
        gendocs.check([doc])
    assert doc.read_text() == text  # nothing written


def test_the_command_line_check_fails_and_names_the_command(tmp_path: Path, monkeypatch, capsys):
    doc = tmp_path / "doc.md"
    doc.write_text(REGION.format(body="| stale |\n"))
    monkeypatch.setattr(gendocs, "FILES", (doc,))
    monkeypatch.setattr(gendocs, "GENERATORS", {"variables SubmarinePlant": gendocs.plant_variables})
    assert gendocs.main([]) == 1
    err = capsys.readouterr().err
    assert "differs from the code" in err and f"run: {gendocs.COMMAND}" in err
    assert gendocs.main(["--write"]) == 0
    assert gendocs.main([]) == 0


def test_the_memory_map_uses_the_symbol_map_the_fmu_carries(fmu_dir):
    with zipfile.ZipFile(fmu_dir / "Controller8080.fmu") as z:
        shipped = json.loads(z.read("resources/controller.sym.json"))
    code, _ = gendocs._roms()
    assert shipped == code.symbols
    assert f"| {shipped['GAINS']:04X}H–{shipped['GEND'] - 1:04X}H | GAINS:" in gendocs.controller_memory_map()
