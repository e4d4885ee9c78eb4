"""Every file the project writes has ordinary permissions (0666 & ~umask) and a failed write leaves neither
a half-written file nor a hidden temporary."""

import os
import stat
from contextlib import contextmanager
from pathlib import Path

import pytest

import build
from fmu_common.files import OutputFolder, atomic_write


@contextmanager
def umask(mask: int):
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def file_mode() -> int:
    """The mode a new file gets here: 0666 & ~umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _modes(folder: Path) -> dict[str, int]:
    return {p.name: stat.S_IMODE(p.stat().st_mode) for p in folder.iterdir() if p.is_file()}


def test_the_built_fmus_are_not_0600(fmu_dir):
    modes = _modes(fmu_dir)
    assert modes and set(modes.values()) == {file_mode()}, modes


def test_every_kind_of_output_follows_the_umask(fmu_dir, tmp_path):
    """FMU, container FMU, OSP, SSP, ROMs, listing, symbols, gain table, CSV, PNG: 0640 under umask 027."""
    from controller_fmu.build.roms import build_roms, table_for
    from controller_fmu.channels import GainVariant
    from fmu_common.build.fmu_build import build_fmu
    from orchestrator.container import make_container
    from orchestrator.master import run
    from orchestrator.report import write_csv, write_plots
    from orchestrator.scenario import load_scenario
    from plant_fmu.build.fmu_spec import PLANT_SPEC

    with umask(0o027):
        build_fmu(PLANT_SPEC, tmp_path / "fmus")
        build.write_system_descriptions(fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu",
                                        tmp_path / "systems")
        make_container(fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu",
                       tmp_path / "systems" / "Loop.fmu", 0.5)
        build_roms(tmp_path / "roms")
        table_for(GainVariant.THESIS).write_json(tmp_path / "roms" / "gains.json")
        result = run(load_scenario("thesis-depth-60ft", 5.0), fmu_dir / "SubmarinePlant.fmu",
                     fmu_dir / "Controller8080.fmu")
        write_csv(result, tmp_path / "run" / "run.csv")
        write_plots(result, tmp_path / "run")
    modes = {f"{d}/{n}": m for d in ("fmus", "systems", "roms", "run") for n, m in _modes(tmp_path / d).items()}
    for name in ("fmus/SubmarinePlant.fmu", "systems/Loop.fmu", "systems/OspSystemStructure.xml",
                 "systems/SubmarineAutopilot.ssp",
                 "roms/controller_thesis.bin", "roms/controller.lst", "roms/controller.sym.json",
                 "roms/gains.json", "run/run.csv", "run/thesis-depth-60ft_overview.png"):
        assert name in modes, name
    assert {n: m for n, m in modes.items() if m != 0o640} == {}
    assert not [n for n in modes if Path(n).name.startswith(".")]   # no temporary left


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "a.csv"
    atomic_write(target, "old\n")

    def half(tmp: Path):
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, half)
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


def test_an_output_folder_appears_on_commit_and_leaves_nothing_otherwise(tmp_path):
    out = tmp_path / "new" / "out"
    with OutputFolder(out) as folder:
        atomic_write(folder.staging / "x.csv", "1\n")
        assert [p.name for p in out.iterdir()] == [folder.staging.name]   # hidden until commit
    assert not (tmp_path / "new").exists()   # the folders it made are gone again

    with OutputFolder(out) as folder:
        atomic_write(folder.staging / "x.csv", "1\n")
        assert folder.commit() == [out / "x.csv"]
    assert [p.name for p in out.iterdir()] == ["x.csv"]
