"""build.py and the shared FMU build: a bad FMU fails loudly and leaves no FMU behind."""

import dataclasses
import os
import subprocess
import sys

import pytest

from fmu_common.build.fmu_build import BuildError, build_fmu
from fmu_common.variables import Causality, Kind, Var
from plant_fmu.tools.fmu_spec import PLANT_SPEC

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent


def test_a_table_that_disagrees_with_the_slave_fails_and_writes_nothing(tmp_path):
    bad = dataclasses.replace(PLANT_SPEC, variables=PLANT_SPEC.variables[:-1])  # one variable undeclared
    dropped = PLANT_SPEC.variables[-1].name
    with pytest.raises(BuildError, match=f"SubmarinePlant: cannot patch modelDescription.xml: .*{dropped}"):
        build_fmu(bad, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_unit_fails_with_the_variable_named(tmp_path):
    rows = tuple(dataclasses.replace(v, unit="furlong") if v.name == "depth" else v for v in PLANT_SPEC.variables)
    with pytest.raises(BuildError, match="variable 'depth': unit 'furlong'"):
        build_fmu(dataclasses.replace(PLANT_SPEC, variables=rows), tmp_path)
    assert not (tmp_path / "SubmarinePlant.fmu").exists()


def test_build_py_builds_both_fmus_and_the_system_descriptions(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "build.py"), "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    names = {p.name for p in tmp_path.iterdir()}
    assert {"SubmarinePlant.fmu", "Controller8080.fmu", "OspSystemStructure.xml",
            "SubmarineAutopilot.ssp"} <= names
    # the two pythonfmu FMUs, the two native ones and their FMI 3.0 builds (this machine has a compiler)
    assert out.stdout.count("fmpy validate: no problems") == 6, out.stdout
    assert (tmp_path / "native" / "Controller8080.fmu").is_file()
    assert (tmp_path / "native" / "SubmarinePlant.fmu").is_file()
    assert (tmp_path / "fmi3" / "Controller8080.fmu").is_file()
    assert (tmp_path / "fmi3" / "SubmarinePlant.fmu").is_file()


def test_without_a_compiler_build_py_builds_the_pythonfmu_fmus_and_says_why_not_the_native_one(tmp_path):
    env = dict(os.environ, CC="no-such-cc", CXX="no-such-c++")
    out = subprocess.run([sys.executable, str(ROOT / "build.py"), "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "Controller8080.fmu").is_file() and (tmp_path / "SubmarinePlant.fmu").is_file()
    assert not (tmp_path / "native").exists()
    assert "skipped" in out.stdout and "no C compiler found" in out.stdout, out.stdout
    assert f"skipped {tmp_path / 'native' / 'SubmarinePlant.fmu'}: no C compiler found" in out.stdout, out.stdout
    assert f"skipped {tmp_path / 'fmi3' / 'Controller8080.fmu'}: no C compiler found" in out.stdout, out.stdout
    assert not (tmp_path / "fmi3").exists()
