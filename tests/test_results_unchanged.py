"""The restructuring of issue 10 changes no result: ROMs, gain tables and every bundled scenario's trajectory
are bit-identical to those recorded at commit d8db0a4 (tests/golden/results.py says what and how)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
import results  # noqa: E402


def test_results_are_bit_identical_to_the_recorded_ones(fmu_dir):
    recorded = json.loads(results.RECORD.read_text())
    now = results.digest_all(fmu_dir, sorted(recorded["scenario_runs"]))
    # the recorded ROMs and tables must be unchanged; new resources (issue 12's Kalman ROMs) may be added
    assert {k: now["fmu_resources"].get(k) for k in recorded["fmu_resources"]} == recorded["fmu_resources"]
    # the stored gain tables are exact data; the design recomputed through LAPACK only within the tolerance
    assert now["stored_gain_tables"] == recorded["stored_gain_tables"]
    moved = {name: m for name, m in now["gain_tables"].items() if not m <= results.stored_tables.TOLERANCE}
    assert not moved, f"gain tables moved beyond {results.stored_tables.TOLERANCE:g} of their scale: {moved}"
    for name, columns in recorded["scenario_runs"].items():
        changed = [col for col, digest in columns.items() if now["scenario_runs"][name].get(col) != digest]
        assert not changed, f"{name}: columns not bit-identical to the record: {changed}"
