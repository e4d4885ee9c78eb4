"""Build one FMU with pythonfmu, patch its model description, add resources, validate it.

What both FMUs need lives here once; each FMU describes itself with an :class:`FmuSpec`. The spec names the
project files that run inside the FMU, one by one: only those are staged for pythonfmu, so design and build
code (subpackages build/, design/, tools/) never reaches an archive.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from fmpy.validation import validate_fmu
from pythonfmu.builder import FmuBuilder

from fmu_common.errors import ProjectError
from fmu_common.files import atomic_write
from fmu_common.build.model_description import patch_fmu
from fmu_common.variables import Var

ROOT = Path(__file__).resolve().parents[2]

# The files of fmu_common that run inside every FMU.
FMU_COMMON_RUNTIME = tuple(f"fmu_common/{name}" for name in (
    "__init__.py", "errors.py", "files.py", "slave_base.py", "thesis.py", "units.py", "variables.py"))

# pythonfmu copies its whole package into every FMU; these of its modules are build-time tools that nothing
# inside the FMU imports (its __init__ imports builder, fmi2slave, enums, variables, default_experiment).
PYTHONFMU_BUILD_ONLY = ("resources/pythonfmu/__main__.py", "resources/pythonfmu/csvbuilder.py",
                        "resources/pythonfmu/deploy.py")


class BuildError(ProjectError):
    """An FMU could not be built or does not validate."""


@dataclass(frozen=True)
class FmuSpec:
    """What it takes to build one FMU."""

    model_name: str
    script: Path                        # the pythonfmu slave script (unique module name)
    runtime: tuple[str, ...]            # project files the slave runs, relative to the project root
    variables: tuple[Var, ...]
    requirements: tuple[str, ...]       # third-party packages for resources/requirements.txt
    extra_files: Callable[[], dict[str, bytes]] = field(default=lambda: {})  # archive path -> bytes


def project_version() -> str:
    """The package version, stamped with the git commit (and '.dirty' for uncommitted changes).

    The hash is abbreviated to a fixed 12 digits: git's default length grows with the number of objects in
    a clone, so two clones of the same commit would stamp (and GUID) it differently."""
    base = "0.1.0"
    try:
        sha = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--abbrev=12", "--dirty=.dirty"],
                             capture_output=True, text=True, check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return base
    return f"{base}+g{sha}" if sha else base


def build_fmu(spec: FmuSpec, out_dir: Path, version: str | None = None) -> Path:
    """Build `spec` into out_dir/<model_name>.fmu; raise BuildError with fmpy's messages if invalid.

    The FMU is assembled under a temporary name and moved into place only once it validates, so a failed
    build leaves no half-written FMU (an older good one stays).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    version = version or project_version()
    final = out_dir / f"{spec.model_name}.fmu"
    with tempfile.TemporaryDirectory(prefix=f"build-{spec.model_name}-") as tmp:
        packages = _stage(spec, Path(tmp) / "stage")
        built = FmuBuilder.build_FMU(
            spec.script, dest=Path(tmp) / "fmu", project_files=packages,
            canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        files = dict(spec.extra_files())
        files["resources/requirements.txt"] = ("\n".join(spec.requirements) + "\n").encode()
        try:
            patch_fmu(Path(built), spec.variables, version, files, omit=PYTHONFMU_BUILD_ONLY)
        except ValueError as exc:  # the variable table and the registered variables disagree
            raise BuildError(f"{spec.model_name}: cannot patch modelDescription.xml: {exc}") from None
        problems = validate_fmu(str(built))
        if problems:
            raise BuildError(f"{spec.model_name}: fmpy validate found problems:\n  " + "\n  ".join(problems))
        atomic_write(final, Path(built).read_bytes())
    return final


def _stage(spec: FmuSpec, stage: Path) -> list[Path]:
    """Copy spec.runtime into `stage` (same relative paths); return the staged top-level packages."""
    for name in spec.runtime:
        source = ROOT / name
        if not source.is_file():
            raise BuildError(f"{spec.model_name}: run-time file {name} does not exist")
        target = stage / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)
    return sorted(stage.iterdir()) if stage.exists() else []
