"""Digests of the project's results, for the test that a restructuring changed none of them.

    python tests/golden/results.py --record    # rewrite results.json from the checked-out code
                                               # (the scenarios it already holds; all bundled ones if new)
    python tests/golden/results.py --add S ... # record scenarios S and resources not yet held, leaving
                                               # every recorded digest as it is (refused if one differs)
    python tests/golden/results.py --rerecord E ...  # re-record the recorded entries E (scenarios or
                                               # resources/... names) alone (refused if another differs)

Recorded at commit d8db0a4 (before the issue-10 restructuring). What is digested, each through the
project's own commands so that internal names may change freely:
- the ROM images and gain tables inside the built Controller8080.fmu (the bytes the 8080 runs);
- `python -m controller_fmu.design.gains` for each bundled vehicle and model variant (the FF table's float64 values);
- `python -m orchestrator run S --no-plots` for every bundled scenario (each SI column of the CSV as float64),
  and of each plant column a fingerprint (`fingerprint`) for machines whose libm rounds differently;
- the stored gain tables (controller_fmu/design/tables/, F, G and B), exactly; and how far the CLI's tables,
  recomputed through LAPACK, moved from them: compared with stored_tables.TOLERANCE, not recorded.
A digest is SHA-256 over the raw float64 (or file) bytes: equal digests mean bit-identical results. The
ROMs, gain tables and every controller column are the same on any x86-64 machine (docs/gains.md
"Reproducibility" says why each is exact), and LAPACK's last bits, which move with the CPU's OpenBLAS kernel,
reach none of the results. The plant columns are exact where libm rounds sin/cos/exp alike; elsewhere their
fingerprints agree within TRAJECTORY_TOLERANCE.
Re-recorded since: the two gain tables' digests (resources/gains_*.json) when the vehicle file
gained `sail_height`: a table carries its vehicle file's SHA-256; with the old file's SHA-256 put back, each
table's bytes give the digest recorded before (the FF values, the ROMs and every run are unchanged).
Re-recorded at the free surface (docs/plant.md "The free surface"): the thesis-depth-60ft-unconstrained run
alone (its other scenarios' digests are unchanged). Its bow breaks the calm surface at t = 117.0 s (pitch up to
90 deg in the old run), and the trajectory first differs from the old one at exactly that sample: compared
by running it with the old native plant (commit a427f9b) and the new one, --no-plots, the first differing
depth or pitch sample is the first whose highest section top is above the surface (1.87 ft above it).
Re-recorded when the results became the same on every machine:
- resources/gains_thesis.json, gains_full.json: the FMU now carries the stored tables. The old digests were
  the recording machine's LAPACK bits, which no OpenBLAS kernel of another machine reproduced (16 kernels
  tried); the stored ones are this machine's (Haswell kernel) and within 3e-13 of every other kernel's, entry
  by entry. The ROMs are unchanged (both lsq5 ROMs byte for byte; the Kalman ROMs, recorded now, too).
- the "gain_tables" digests of the CLI's tables became the within-tolerance comparison above.
- the plant columns of six scenarios (not thesis-speed-change): the plant's A^-1 is now inverted in plain
  floats (plant_fmu/linear_solve.py), not by numpy.linalg.inv, whose bits depended on the BLAS kernel; the
  new A^-1 differs from LAPACK's in 13 of its 36 entries by at most 2.6e-17 of its largest (hypothetical-sub).
  Measured (old tree e83db96 against this one, `python -m orchestrator run S --no-plots`, each SI column):
  thesis-depth-60ft differs by at most 3.0e-14 of a column's largest value, thesis-turn by 2.7e-15; every
  controller column (A/D counts, orders, D/A words) is bit-identical, so the 8080 saw the same inputs.
- then thesis-depth-60ft-unconstrained's plant columns again: the free surface's strip buoyancies
  (wave_forces.HullStrips) are scaled by sums that numpy.dot left to BLAS; math.fsum now. Its bow breaks
  the surface, so it alone uses them; its columns moved by at most 1.1e-14 of a column's largest value.
- added: each plant column's fingerprint (TRAJECTORY_TOLERANCE above).
Re-recorded when two comments of the vehicle files changed (a path outside the repository, a path of a module
that became a package): resources/gains_thesis.json and gains_full.json alone, whose vehicle SHA-256 changed
with the file's bytes; their F, G and B (the stored_gain_tables digests), the ROMs and every run are unchanged.
Re-recorded when the plant got its variable weight (plant_fmu/ballast.py; hypothetical-sub.toml gained its
[ballast] section): resources/gains_thesis.json and gains_full.json, whose vehicle SHA-256 changed with the
file (F, G, B, the ROMs and every run unchanged), and each scenario's eight new plant columns (the tanks, the
air and the excess weight and moment, constant in these runs) added; every digest recorded before is the same.
Re-recorded when the vehicle files gained a [limits] section (test and collapse depth, for the trainer's
alarms): again resources/gains_thesis.json and gains_full.json alone, for the same reason.
Re-recorded when the firmware gained the heading autopilot and the trim loop (issue 20, heading.asm, trim.asm):
the four ROMs (new code, tables and RAM), and in every scenario the controller's `cycles` and `compute_time`
alone: each pass runs the switch test (LDA, ANI, MOV, LDA, ORA, CNZ not taken) for exactly 53 T-states more,
in both timing modes (the fp24 library kept its page offset, see controller.asm); every other column, the
plane orders, D/A words and flags included, kept its digest (compared before re-recording).
Re-recorded when the trim loop got its gain for the vehicle file's pumps (design/trim.py: full flow at 0.25 deg
beyond the dead band, was 1.0; T_f = 50 s, was 100 s): the four ROMs alone (TALPHA and TKIU); no bundled
recorded run switches the trim loop on, and every run's digest is unchanged (compared before re-recording).
Added (issue 21, `--add`): the gain computer's bundled ROMs (resources/gain_computer/: its ROM per gain
variant, the computed-gains control ROMs for both rate estimators, the POSTED symbols) and two runs with
gain_source = "computed", speed-change-depth-60ft-computed (thesis gains, 5-point rates: the gain computer
re-solving as the speed falls) and weight-change-15kn-kalman-computed (the Kalman ROM's computed-gains
build, a weight change mid-run); nothing recorded before was re-recorded.
Re-recorded (issue 21, `--rerecord`) when the computed-gains control ROMs lost their gain table
(gain_window.asm after the constants, 8 fp24 zeros as the gains before the first set; 3,300 and 3,465
bytes, were 14,076 and 14,241): the four resources/gain_computer/controller_computed_*.bin, and in
speed-change-depth-60ft-computed and weight-change-15kn-kalman-computed the controller's `cycles` and
`compute_time` alone: a pass takes 132 T-states fewer before the first set (zero gains: the window's
LXI/SHLD path and FMUL's zero shortcut) and 6 fewer after it (measured with ControllerMachine on the old
and new ROMs in trim at 15 kn). Every other column, the plane orders included, kept its digest: both runs
start in trim, where the table's row and zero gains both give zero orders (compared before re-recording);
the table ROMs, the gain computer's ROMs and every table run are unchanged.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from controller_fmu.design import stored_tables  # noqa: E402
from controller_fmu.gain_table import GainTable, Variant  # noqa: E402

RECORD = Path(__file__).with_name("results.json")
VEHICLES = ("hypothetical-sub", "healey-lienard-sdv")
VARIANTS = ("thesis", "full")
GAIN_COMPUTER_DIR = "gain_computer"      # resources/gain_computer/: the ROMs of gain_source = "computed"


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _run(*args: str, cwd: Path = ROOT) -> None:
    subprocess.run([sys.executable, *args], cwd=cwd, check=True, capture_output=True, timeout=600)


def fmu_resources(controller_fmu: Path) -> dict[str, str]:
    """The ROM images and gain tables the controller FMU carries (those of gain_source = "computed" too)."""
    with zipfile.ZipFile(controller_fmu) as z:
        return {name: _sha(z.read(name)) for name in sorted(z.namelist())
                if name.rpartition("/")[0] in ("resources", f"resources/{GAIN_COMPUTER_DIR}")
                and name.endswith((".bin", ".json")) and not name.endswith(".sym.json")}


def gain_tables(tmp: Path) -> dict[str, float]:
    """Per vehicle and variant, how far `python -m controller_fmu.design.gains` moved from the stored table
    (stored_tables.movement, in units of each entry's scale): within stored_tables.TOLERANCE on any machine."""
    out = {}
    for vehicle in VEHICLES:
        for variant in VARIANTS:
            path = tmp / f"gains-{vehicle}-{variant}.json"
            _run("-m", "controller_fmu.design.gains", "--vehicle", vehicle, "--variant", variant, "--out", str(path))
            stored = stored_tables.stored_table(vehicle, Variant(variant))
            out[f"{vehicle}/{variant}"] = stored_tables.movement(GainTable.from_json(path), stored)
    return out


def stored_gain_tables() -> dict[str, str]:
    """The stored tables' F, G and B, digested: exact, so a rewritten table is a change of results too."""
    out = {}
    for vehicle in VEHICLES:
        for variant in VARIANTS:
            t = stored_tables.stored_table(vehicle, Variant(variant))
            out[f"{vehicle}/{variant}"] = _sha(b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes()
                                                      for a in (t.ff, t.g, t.b)))
    return out


# The plant's trajectories are exact on one machine but not across CPUs: glibc's libm takes another path
# for sin, cos, exp without FMA (GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX), which moved two recorded
# scenarios' lateral columns by at most 2.3e-16 of a column's largest value (docs/gains.md "Reproducibility").
# A plant column whose digest differs is compared by its fingerprint within this fraction of its largest |x|.
TRAJECTORY_TOLERANCE = 1e-12
FINGERPRINT_STRIDE = 20          # samples between two stored checkpoints


def fingerprint(values: list[float]) -> dict:
    """What a plant column is compared by when its digest differs: the largest |x|, the exactly rounded sums
    of |x| and x^2 (math.fsum: the same on every machine; a change of one sample by more than the tolerance
    times the sum shows there), and every FINGERPRINT_STRIDE-th sample and the last."""
    return {"max_abs": max(abs(x) for x in values), "sum_abs": math.fsum(abs(x) for x in values),
            "sum_sq": math.fsum(x * x for x in values),
            "samples": values[::FINGERPRINT_STRIDE] + values[-1:]}


def fingerprint_differences(now: dict, recorded: dict) -> list[str]:
    """The parts of a fingerprint beyond TRAJECTORY_TOLERANCE (relative to the recorded largest |x|)."""
    scale = recorded["max_abs"]
    n = len(recorded["samples"])
    limits = {"max_abs": scale, "sum_abs": recorded["sum_abs"], "sum_sq": 2.0 * recorded["sum_sq"]}
    far = [k for k, limit in limits.items() if not abs(now[k] - recorded[k]) <= TRAJECTORY_TOLERANCE * limit]
    if len(now["samples"]) != n:
        return far + [f"{len(now['samples'])} checkpoints, not {n}"]
    far += [f"sample {i * FINGERPRINT_STRIDE}" for i, (a, b) in enumerate(zip(now["samples"], recorded["samples"]))
            if not abs(a - b) <= TRAJECTORY_TOLERANCE * scale]
    return far


def scenario_runs(fmu_dir: Path, tmp: Path, scenarios: list[str]) -> tuple[dict, dict]:
    """Per scenario: each SI column's digest, and each plant column's fingerprint."""
    digests, fingerprints = {}, {}
    for name in scenarios:
        run_dir = tmp / f"run-{name}"
        _run("-m", "orchestrator", "run", name, "--no-plots", "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
             "--controller", str(fmu_dir / "Controller8080.fmu"), "--out", str(run_dir))
        (csv_path,) = run_dir.glob("*.csv")
        with csv_path.open(newline="") as f:
            rows = list(csv.reader(f))
        header, data = rows[0], rows[2:]          # row 1 is the units row
        digests[name], fingerprints[name] = {}, {}
        for j, col in enumerate(header):
            if "[" in col:                        # thesis-unit copies: derived from the SI column
                continue
            values = [float(r[j]) for r in data]
            digests[name][col] = _sha(np.array(values, dtype=np.float64).tobytes())
            if col.startswith("plant."):
                fingerprints[name][col] = fingerprint(values)
    return digests, fingerprints


def bundled_scenarios() -> list[str]:
    text = subprocess.run([sys.executable, "-m", "orchestrator", "list"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout
    return [line.split()[0] for line in text.splitlines() if line.strip()]


def digest_all(fmu_dir: Path, scenarios: list[str] | None = None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        return {"fmu_resources": fmu_resources(fmu_dir / "Controller8080.fmu"),
                "gain_tables": gain_tables(tmp),
                "stored_gain_tables": stored_gain_tables(),
                **dict(zip(("scenario_runs", "plant_fingerprints"),
                           scenario_runs(fmu_dir, tmp, scenarios or bundled_scenarios())))}


def update(names: list[str], adding: bool) -> int:
    """--add (adding): record the scenarios `names` and the FMU resources not yet in results.json; --rerecord:
    re-record the named scenarios and resources (resources/... names), which must be recorded already. Every
    other recorded digest stays (the scenarios not named are not run: test_results_unchanged compares them),
    and a recorded resource not named that differs now refuses the whole (that is a --record, with its reason
    above)."""
    record = json.loads(RECORD.read_text())
    recorded = set(record["scenario_runs"]) | set(record["fmu_resources"])
    wrong = [n for n in names if (n in recorded) == adding]
    if wrong:
        why = "already recorded" if adding else "not recorded (use --add)"
        print(f"results.py: error: {why}: {', '.join(wrong)}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as fmus, tempfile.TemporaryDirectory() as tmp:
        _run("build.py", "--out", fmus)
        resources = fmu_resources(Path(fmus) / "Controller8080.fmu")
        changed = [k for k, v in record["fmu_resources"].items() if resources.get(k) != v and k not in names]
        missing = [n for n in names if n in record["fmu_resources"] and n not in resources]
        for problem, keys in (("recorded resources not named differ now", changed),
                              ("no longer in the FMU", missing)):
            if keys:
                print(f"results.py: error: {problem}: {', '.join(keys)}", file=sys.stderr)
                return 2
        scenarios = [n for n in names if n not in record["fmu_resources"]]
        digests, fingerprints = scenario_runs(Path(fmus), Path(tmp), scenarios)
    record["fmu_resources"].update({k: v for k, v in resources.items()
                                    if k in names or k not in record["fmu_resources"]})
    record["scenario_runs"].update(digests)
    record["plant_fingerprints"].update(fingerprints)
    RECORD.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    print(f"wrote {RECORD}: {'added' if adding else 're-recorded'} {', '.join(names)}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", action="store_true", help="rewrite results.json")
    parser.add_argument("--add", nargs="+", metavar="SCENARIO",
                        help="add these scenarios' runs and any new FMU resources to results.json")
    parser.add_argument("--rerecord", nargs="+", metavar="ENTRY",
                        help="re-record these recorded scenarios and resources (resources/... names) alone")
    args = parser.parse_args()
    if args.rerecord or args.add:
        return update(args.rerecord or args.add, adding=bool(args.add))
    # the scenarios already recorded (the test's cost stays what it was); every bundled one for a new record
    scenarios = sorted(json.loads(RECORD.read_text())["scenario_runs"]) if RECORD.is_file() else None
    with tempfile.TemporaryDirectory() as fmus:
        _run("build.py", "--out", fmus)
        digests = digest_all(Path(fmus), scenarios)
    movements = digests.pop("gain_tables")      # not recorded: within the tolerance is the record
    print(f"gain tables moved from the stored ones by at most {max(movements.values()):.2e} of their scale "
          f"(tolerance {stored_tables.TOLERANCE:g})", file=sys.stderr)
    text = json.dumps(digests, indent=1, sort_keys=True) + "\n"
    if args.record:
        RECORD.write_text(text)
        print(f"wrote {RECORD}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
