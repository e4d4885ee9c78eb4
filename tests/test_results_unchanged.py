"""No result changes unnoticed: ROMs, gain tables and every recorded scenario's trajectory are those recorded
(tests/golden/results.py says what and how, and which are exact on every machine and which within a tolerance)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
import results  # noqa: E402


def test_results_are_the_recorded_ones(fmu_dir):
    recorded = json.loads(results.RECORD.read_text())
    now = results.digest_all(fmu_dir, sorted(recorded["scenario_runs"]))
    # the recorded ROMs and tables must be unchanged; new resources (such as the Kalman ROMs were) may be added
    assert {k: now["fmu_resources"].get(k) for k in recorded["fmu_resources"]} == recorded["fmu_resources"]
    # the stored gain tables are exact data; the design recomputed through LAPACK only within the tolerance
    assert now["stored_gain_tables"] == recorded["stored_gain_tables"]
    moved = {name: m for name, m in now["gain_tables"].items() if not m <= results.stored_tables.TOLERANCE}
    assert not moved, f"gain tables moved beyond {results.stored_tables.TOLERANCE:g} of their scale: {moved}"
    for name, columns in recorded["scenario_runs"].items():
        changed = [col for col, digest in columns.items() if now["scenario_runs"][name].get(col) != digest]
        # the controller's columns are exact on every machine; a plant column may differ where libm rounds
        # sin/cos/exp otherwise, then only within the tolerance (results.TRAJECTORY_TOLERANCE)
        exact = [col for col in changed if col not in recorded["plant_fingerprints"][name]]
        assert not exact, f"{name}: columns not bit-identical to the record: {exact}"
        far = {col: results.fingerprint_differences(now["plant_fingerprints"][name][col],
                                                    recorded["plant_fingerprints"][name][col])
               for col in changed}
        far = {col: parts for col, parts in far.items() if parts}
        assert not far, f"{name}: plant columns beyond {results.TRAJECTORY_TOLERANCE:g} of the record: {far}"


def test_a_fingerprint_passes_a_last_bit_and_catches_a_change_of_one_sample_between_checkpoints():
    column = [float(x) for x in range(1, 802)]            # 801 samples, as a recorded run
    reference = results.fingerprint(column)
    last_bit = [x * (1.0 + 2.0 ** -52) if i % 7 == 0 else x for i, x in enumerate(column)]
    assert results.fingerprint_differences(results.fingerprint(last_bit), reference) == []
    one = list(column)
    one[401] *= 1.0 + 1e-8                                  # not a checkpoint (every 20th sample)
    assert results.fingerprint_differences(results.fingerprint(one), reference) == ["sum_abs", "sum_sq"]
