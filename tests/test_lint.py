"""Every Python file in the repository is clean under ruff with the rules in pyproject.toml ([tool.ruff]):
undefined names (a `ctypes` used but never imported), unused imports and variables, loop variables a closure
captures late, and the like are found here rather than by a user."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_finds_nothing():
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", "."],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_reads_the_projects_rules(tmp_path):
    """The rules come from pyproject.toml: a file with an undefined name (F821) and a late-bound loop
    variable (B023) in the project's folder is reported with both codes."""
    bad = ROOT / "tests" / f"_lint_probe_{tmp_path.name}.py"
    bad.write_text("def f():\n    return [lambda: i for i in range(3)] + [ctypes]\n")
    try:
        done = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise",
                               str(bad)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    finally:
        bad.unlink()
    assert done.returncode == 1 and "F821" in done.stdout and "B023" in done.stdout, done.stdout + done.stderr
