"""benchmarks/compare_sweeps.py on two hand-made results.csv of the bundled weights-by-sea-state spec: the
costs it compares are the spec's weighted sums, the ranks are the runs' order, bad input is exit 2."""

from __future__ import annotations

import csv
import itertools
import sys

import pytest

from benchmarks import compare_sweeps
from orchestrator.sweep.spec import load_spec

SPEC = "weights-by-sea-state"


def _write(path, cost_of_pair, drop=()):
    """A results.csv of the spec's grid whose runs' depth_rms_error_ft is cost_of_pair(iw1, iw2) (the other
    metrics of the cost 0): the run's cost is that value."""
    spec = load_spec(compare_sweeps._spec_path(SPEC))
    fields = spec.fields
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run_id", *fields, *spec.cost])
        w.writerow(["", *(["1"] * len(fields)), *(["ft"] * len(spec.cost))])   # the units row
        for n, values in enumerate(itertools.product(*(spec.grid[k] for k in fields))):
            run = dict(zip(fields, values))
            if (run["iw1"], run["iw2"]) in drop:
                continue
            metrics = {m: 0.0 for m in spec.cost}
            metrics["depth_rms_error_ft"] = cost_of_pair(run["iw1"], run["iw2"])
            w.writerow([f"r{n}", *values, *metrics.values()])
    return path


def _main(monkeypatch, capsys, *args):
    monkeypatch.setattr(sys, "argv", ["compare_sweeps.py", SPEC, *map(str, args)])
    code = compare_sweeps.main()
    out = capsys.readouterr()
    return code, out.out, out.err


def test_changes_ranks_and_best_pairs(tmp_path, monkeypatch, capsys):
    a = _write(tmp_path / "a.csv", lambda i, j: 1.0 + i + 10 * j)
    same = _write(tmp_path / "same.csv", lambda i, j: 1.0 + i + 10 * j)
    reversed_ = _write(tmp_path / "rev.csv", lambda i, j: 100.0 - i - 10 * j)
    code, out, _ = _main(monkeypatch, capsys, a, same)
    lines = [line for line in out.splitlines() if line.startswith("  ")]
    assert code == 0 and len(lines) == 6   # 3 sea states x 2 seeds, one head sea
    assert all("median 0.00%, largest 0.00%; Spearman 1.000; best iw1=1 iw2=1 (12) -> iw1=1 iw2=1 (12)" in x
               for x in lines)
    code, out, _ = _main(monkeypatch, capsys, a, reversed_)
    assert code == 0 and "Spearman -1.000; best iw1=1 iw2=1 (12) -> iw1=5 iw2=5 (45)" in out
    # a's best pair (1, 1) costs 100 - 1 - 10 = 89 in the reversed sweep: |89 - 12| / 12, the largest change
    assert "largest 641.67%" in out


def test_different_grids_and_foreign_files_are_refused(tmp_path, monkeypatch, capsys):
    a = _write(tmp_path / "a.csv", lambda i, j: 1.0 + i + j)
    fewer = _write(tmp_path / "fewer.csv", lambda i, j: 1.0 + i + j, drop={(2, 3)})
    code, _, err = _main(monkeypatch, capsys, a, fewer)
    assert code == 2 and "6 in one only" in err
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("x,y\n1,2\n")
    code, _, err = _main(monkeypatch, capsys, a, foreign)
    assert code == 2 and "foreign.csv: not a results.csv of this spec" in err
    code, _, err = _main(monkeypatch, capsys, a, tmp_path / "missing.csv")
    assert code == 2 and "missing.csv" in err


@pytest.mark.parametrize("value", ["", "nan"])
def test_a_failed_run_is_left_out(tmp_path, monkeypatch, capsys, value):
    a = _write(tmp_path / "a.csv", lambda i, j: 1.0 + i + 10 * j)
    b = _write(tmp_path / "b.csv", lambda i, j: 1.0 + i + 10 * j)
    rows = b.read_text().splitlines()
    cells = rows[2].split(",")
    cells[-4] = value   # depth_rms_error_ft of the first run (the cost's first metric)
    rows[2] = ",".join(cells)
    b.write_text("\n".join(rows) + "\n")
    code, out, _ = _main(monkeypatch, capsys, a, b)
    assert code == 0 and "1 runs left out (inf)" in out
