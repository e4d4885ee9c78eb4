"""build.py and the shared FMU build: a bad FMU fails loudly and leaves no FMU behind."""

import dataclasses
import hashlib
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fmu_common.build.fmu_build import BuildError, build_fmu
from plant_fmu.build.fmu_spec import PLANT_SPEC

ROOT = Path(__file__).resolve().parent.parent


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


OUTPUTS = ("SubmarinePlant.fmu", "Controller8080.fmu", "OspSystemStructure.xml", "SubmarineAutopilot.ssp",
           "native/Controller8080.fmu", "native/SubmarinePlant.fmu", "native/OspSystemStructure.xml",
           "native/SubmarineAutopilot.ssp", "fmi3/Controller8080.fmu", "fmi3/SubmarinePlant.fmu")


def _build(out: Path, **env: str) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, str(ROOT / "build.py"), "--out", str(out)], capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, **env))
    assert done.returncode == 0, done.stderr
    return done


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("build-a")
    return out, _build(out)


def test_build_py_builds_both_fmus_and_the_system_descriptions(built):
    tmp_path, out = built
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


def test_a_second_build_under_another_blas_kernel_gives_the_same_bytes_and_says_so(built, tmp_path):
    first, out = built
    second = _build(tmp_path, OPENBLAS_CORETYPE="Prescott")   # LAPACK gives other last bits under this kernel
    made = [name for name in OUTPUTS if (first / name).is_file()]
    assert made == [name for name in OUTPUTS if (tmp_path / name).is_file()]
    assert len(made) >= 4                                     # the native pair only where a compiler is found
    for name in made:
        digest = hashlib.sha256((first / name).read_bytes()).hexdigest()
        assert f"{digest}  {first / name}" in out.stdout, name          # build.py prints each SHA-256
        assert f"{digest}  {tmp_path / name}" in second.stdout, f"{name} differs between the two builds"
    for name in made:
        if name.endswith((".fmu", ".ssp")):
            with zipfile.ZipFile(first / name) as z:
                stamps = {(i.date_time, i.external_attr >> 16) for i in z.infolist()}
            assert stamps == {((1980, 1, 1, 0, 0, 0), 0o100644)}, name
