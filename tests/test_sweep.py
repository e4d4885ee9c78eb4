"""Sweeps (orchestrator/sweep/): the spec's checks, the rows, resume, failed runs as rows, Ctrl-C, and the
same rows from 1 or 2 local worker processes and from a real Dask cluster (a scheduler and two worker
processes on localhost)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator.__main__ import main
from orchestrator.master import run
from orchestrator.scenario import load_scenario
from orchestrator.sweep import expand, load_spec, metrics, read_journal

ROOT = Path(__file__).resolve().parent.parent
SPEC = """[sweep]
scenario = "thesis-depth-60ft"
duration_s = {duration}
[grid]
iw1 = [1, 5]
iw2 = [2, 9]
[random]
count = 2
seed = 4
c1 = [2.0, 20.0]
"""


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _sweep(fmu_dir, spec: Path, out: Path, *extra) -> int:
    return main(["sweep", str(spec), "--out", str(out), "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
                 "--controller", str(fmu_dir / "Controller8080.fmu"), *extra])


@pytest.mark.parametrize("body, message", [
    ("[grid]\nfoo = [1]\n", "[grid]: unknown field 'foo'"),
    ("[grid]\niw1 = []\n", "[grid] iw1: must be a non-empty list"),
    ("[grid]\niw1 = [1.5]\n", "[grid] iw1: 1.5: iw1 takes integers"),
    ("[random]\ncount = 3\nc1 = [5.0, 1.0]\n", "[random] c1: [5.0, 1.0]: must be a range"),
    ("[random]\nc1 = [1.0, 2.0]\n", "[random] count: None: must be a positive integer"),
    ("[cost]\nspeed = 1\n[grid]\niw1 = [1]\n", "[cost] speed: unknown metric"),
    ("[sweep2]\n", "unknown section [sweep2]"),
    ("[grid]\nrate_estimator = [1]\n", "[grid] rate_estimator: 1: rate_estimator takes a string"),
    ("[grid]\nsensor_noise = [1]\n", "[grid] sensor_noise: 1: sensor_noise takes true or false"),
    ("[random]\ncount = 2\nsensor_noise = [0, 1]\n", "[random] sensor_noise: sensor_noise is not a number"),
    ("", "nothing to vary"),
])
def test_a_bad_spec_is_one_line_naming_the_field_exit_2(body, message, fmu_dir, tmp_path, capsys):
    spec = _spec(tmp_path, '[sweep]\nscenario = "thesis-depth-60ft"\n' + body.replace("[sweep2]", "[sweep2]"))
    assert _sweep(fmu_dir, spec, tmp_path / "out") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and str(spec) in err, err
    assert not (tmp_path / "out").exists()


def test_runs_expand_deterministically_with_stable_ids(tmp_path):
    spec = load_spec(_spec(tmp_path, SPEC.format(duration=10)))
    runs = expand(spec)
    assert len(runs) == 8 and runs == expand(spec)
    assert runs[0][1]["iw1"] == 1 and runs[-1][1]["iw1"] == 5 and runs[-1][1]["iw2"] == 9
    reordered = load_spec(_spec(tmp_path, SPEC.format(duration=10).replace("iw1 = [1, 5]", "iw1 = [5, 1]"),
                                "other.toml"))
    assert {rid for rid, _ in expand(reordered)} == {rid for rid, _ in runs}   # an id names the values
    assert len({rid for rid, _ in runs}) == 8


def test_rows_failed_runs_resume_and_workers(fmu_dir, tmp_path, capsys):
    spec = _spec(tmp_path, SPEC.format(duration=110))
    one, two = tmp_path / "one", tmp_path / "two"
    assert _sweep(fmu_dir, spec, one, "--workers", "1") == 0
    assert "8 runs now, 8 in the sweep" in capsys.readouterr().out
    lines = (one / "results.csv").read_text().splitlines()
    head, units = lines[0].split(","), lines[1].split(",")
    assert head[:4] == ["run_id", "iw1", "iw2", "c1"] and head[-1] == "error"
    assert units[head.index("settling_time_s")] == "s" and units[head.index("max_abs_bow_deg")] == "deg"
    rows = [r.split(",") for r in lines[2:]]
    assert len(rows) == 8
    bad = [r for r in rows if r[2] == "9"]
    good = [r for r in rows if r[2] == "2"]
    assert len(bad) == 4 and all("iw2 = 9: weight selector outside 1..5" in r[-1] for r in bad)
    assert all(r[-1] == "" and float(r[head.index("depth_step_ft")]) == 60.0 for r in good)
    assert len({r[head.index("max_abs_pitch_deg")] for r in good}) == 4   # the weights change the run
    assert (one / "spec.toml").read_text() == spec.read_text()
    assert (one / "version.txt").read_text().startswith("project ")

    assert _sweep(fmu_dir, spec, two, "--workers", "2") == 0
    assert (two / "results.csv").read_bytes() == (one / "results.csv").read_bytes()

    # an interrupted sweep: three runs in the journal and half a line; the rerun does the other five
    journal = (two / "journal.jsonl").read_text().splitlines(keepends=True)
    (two / "journal.jsonl").write_text("".join(journal[:3]) + journal[3][:40])
    (two / "results.csv").unlink()
    capsys.readouterr()
    assert _sweep(fmu_dir, spec, two, "--workers", "2") == 0
    assert "5 runs now, 8 in the sweep" in capsys.readouterr().out
    assert (two / "results.csv").read_bytes() == (one / "results.csv").read_bytes()
    assert _sweep(fmu_dir, spec, two) == 0
    assert "0 runs now" in capsys.readouterr().out

    other = _spec(tmp_path, SPEC.format(duration=120), "other.toml")
    assert _sweep(fmu_dir, other, two) == 2
    assert "holds a sweep of another spec" in capsys.readouterr().err


def test_sigint_stops_the_sweep_and_keeps_the_finished_rows(fmu_dir, tmp_path):
    spec = _spec(tmp_path, SPEC.format(duration=400).replace("iw2 = [2, 9]", "iw2 = [1, 2, 3, 4, 5]")
                 .replace("count = 2", "count = 20"))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "sweep", str(spec), "--out", str(out),
                             "--workers", "1", "--plant", str(fmu_dir / "SubmarinePlant.fmu"),
                             "--controller", str(fmu_dir / "Controller8080.fmu")],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + 120
    while not (journal.exists() and journal.read_text().count("\n") >= 2):
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)   # as a terminal's Ctrl-C: the workers get it too
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted by SIGINT after" in err and "finished rows kept in" in err
    finished = read_journal(journal)
    assert 2 <= len(finished) < 200
    rows = (out / "results.csv").read_text().splitlines()[2:]
    assert {r.split(",")[0] for r in rows} == set(finished)


def test_a_dask_cluster_gives_the_rows_of_local_workers(fmu_dir, tmp_path, capsys):
    pytest.importorskip("distributed")
    spec = _spec(tmp_path, SPEC.format(duration=110))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    scheduler_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline and procs[0].poll() is None
            time.sleep(0.1)
        import json
        address = json.loads(scheduler_file.read_text())["address"]
        # two worker processes in their own folder: the FMUs reach them as bytes, not through a path
        work = tmp_path / "workers"
        work.mkdir()
        for _ in range(2):
            procs.append(subprocess.Popen(["dask", "worker", address, "--nthreads", "1", "--no-nanny",
                                           "--no-dashboard", "--local-directory", str(work)], cwd=work,
                                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            pids = set(client.run(os.getpid).values())
        assert len(pids) == 2 and os.getpid() not in pids
        assert _sweep(fmu_dir, spec, tmp_path / "dask", "--scheduler", address) == 0
        assert _sweep(fmu_dir, spec, tmp_path / "local", "--workers", "2") == 0
        assert (tmp_path / "dask" / "results.csv").read_bytes() == \
            (tmp_path / "local" / "results.csv").read_bytes()
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:  # a worker closing gracefully can wait long for its scheduler
                p.kill()
                p.wait(timeout=15)


def test_the_bundled_weights_by_speed_spec():
    spec = load_spec("weights-by-speed")
    runs = expand(spec)
    assert len(runs) == 75 and {v["speed_kn"] for _, v in runs} == {3.0, 10.0, 15.0}
    assert spec.cost and "settling_time_s" in spec.plots


def test_the_bundled_weights_by_sea_state_spec():
    spec = load_spec("weights-by-sea-state")
    runs = expand(spec)
    assert len(runs) == 150 and {v["sea_state"] for _, v in runs} == {3, 4, 5}
    assert spec.base.name == "periscope-depth" and "broach_s" in spec.cost


def test_sea_fields_reach_the_fmus_and_a_bad_one_is_a_row(fmu_dir, tmp_path, capsys):
    """The scenario's sea and estimator keys as sweep fields: a row equals the run of the same scenario
    file, the fields change the run, a value the scenario file would refuse is a failed row."""
    spec = _spec(tmp_path, """[sweep]
scenario = "periscope-depth"
duration_s = 40
[grid]
sea_state = [3]
wave_seed = [1, 2]
rate_estimator = ["lsq5", "kalman", "lsq7"]
""")
    out = tmp_path / "out"
    assert _sweep(fmu_dir, spec, out, "--workers", "1") == 0
    rows = {(r["values"]["wave_seed"], r["values"]["rate_estimator"]): r
            for r in read_journal(out / "journal.jsonl").values()}
    assert all("rate_estimator = 'lsq7': use one of 'lsq5', 'kalman'" in rows[seed, "lsq7"]["error"]
               for seed in (1, 2))
    good = [rows[seed, est]["metrics"] for seed in (1, 2) for est in ("lsq5", "kalman")]
    assert len({m["max_abs_stern_deg"] for m in good}) == 4   # each field changes the run

    scenario = load_scenario(_spec(tmp_path, """[scenario]
extends = "periscope-depth"
duration_s = 40.0
sea_state = 3
wave_seed = 2
rate_estimator = "kalman"
""", "direct.toml"))
    direct = run(scenario, fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu")
    assert metrics(direct) == rows[2, "kalman"]["metrics"]


def test_heatmaps_and_the_best_weights(fmu_dir, tmp_path, capsys):
    spec = _spec(tmp_path, """[sweep]
scenario = "thesis-depth-60ft"
duration_s = 260
plots = ["settling_time_s"]
[grid]
speed_kn = [10.0, 15.0]
iw1 = [1, 5]
iw2 = [3]
[cost]
settling_time_s = 1.0
""")
    out = tmp_path / "out"
    assert _sweep(fmu_dir, spec, out, "--workers", "2") == 0
    printed = capsys.readouterr().out
    png = out / "heatmap_settling_time_s.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    best = (out / "best.csv").read_text().splitlines()
    assert best[0] == "condition,iw1,iw2,cost" and len(best) == 3
    # the table's choice is the row of least settling time in results.csv
    lines = (out / "results.csv").read_text().splitlines()
    head = lines[0].split(",")
    rows = [dict(zip(head, r.split(","))) for r in lines[2:]]
    for line in best[1:]:
        label, iw1, iw2, cost = line.rsplit(",", 3)
        speed = label.split("= ")[1]
        mine = [r for r in rows if float(r["speed_kn"]) == float(speed) and r["settling_time_s"] != ""]
        assert mine, "the 260 s runs settle"
        least = min(mine, key=lambda r: float(r["settling_time_s"]))
        assert (least["iw1"], least["iw2"], least["settling_time_s"]) == (iw1, iw2, cost)
    assert "best weights under cost = 1 settling_time_s" in printed


def test_save_run_writes_the_marked_runs_csv_and_resume_reruns_only_a_missing_one(fmu_dir, tmp_path, capsys):
    spec = _spec(tmp_path, SPEC.format(duration=30))
    out = tmp_path / "out"
    assert _sweep(fmu_dir, spec, out, "--workers", "2") == 0
    runs = expand(load_spec(spec))
    good = [rid for rid, v in runs if v["iw2"] == 2]
    bad = next(rid for rid, v in runs if v["iw2"] == 9)
    assert not (out / "runs").exists()   # nothing marked, nothing saved
    results = (out / "results.csv").read_bytes()
    capsys.readouterr()

    # marking finished runs runs them again for their CSV (a failed run has none: not run again)
    assert _sweep(fmu_dir, spec, out, "--save-run", good[0], "--save-run", good[1], "--save-run", bad) == 0
    assert "2 runs now, 8 in the sweep" in capsys.readouterr().out
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(f"{rid}.csv" for rid in good[:2])
    lines = (out / "runs" / f"{good[0]}.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[0] == "time" and lines[1].split(",")[0] == "s" and "depth[ft]" in head
    assert float(lines[-1].split(",")[0]) == 30.0
    # the CSV of a bare run of the same parameter set, byte for byte
    from orchestrator.master import run
    from orchestrator.report import write_csv
    from orchestrator.sweep import scenario_for
    values = dict(runs)[good[0]]
    bare = run(scenario_for(load_spec(spec).base, values, good[0]), fmu_dir / "SubmarinePlant.fmu",
               fmu_dir / "Controller8080.fmu")
    assert (out / "runs" / f"{good[0]}.csv").read_bytes() == write_csv(bare, tmp_path / "bare.csv").read_bytes()
    assert (out / "results.csv").read_bytes() == results   # the same rows

    # resume: a saved CSV that exists is not redone, a deleted one is
    (out / "runs" / f"{good[1]}.csv").unlink()
    assert _sweep(fmu_dir, spec, out, "--save-run", good[0], "--save-run", good[1]) == 0
    assert "1 runs now" in capsys.readouterr().out
    assert (out / "runs" / f"{good[1]}.csv").read_text().splitlines()[0].split(",") == head

    assert _sweep(fmu_dir, spec, out, "--save-run", "all") == 0
    assert "2 runs now" in capsys.readouterr().out   # the two good runs without a CSV
    assert len(list((out / "runs").iterdir())) == 4

    assert _sweep(fmu_dir, spec, out, "--save-run", "0123456789ab") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--save-run 0123456789ab: no run of this id in the sweep" in err


def test_a_sweep_varies_the_heading_switches_and_the_heading_step():
    from fmu_common.errors import InputError
    from fmu_common.units import DEG
    from orchestrator.scenario import load_scenario
    from orchestrator.sweep import scenario_for
    turn = load_scenario("turn-90-15kn")
    sc = scenario_for(turn, {"heading_step_deg": 30.0, "heading_autopilot": False, "trim_control": True}, "x")
    assert sc.commands_at(60.0)["ordered_heading"] == pytest.approx(30.0 * DEG)
    assert sc.switches() == {"trim_control"}
    with pytest.raises(InputError, match="heading_step_deg: the scenario thesis-depth-60ft has no ordered "
                                         "heading change"):
        scenario_for(load_scenario("thesis-depth-60ft"), {"heading_step_deg": 30.0}, "y")


def test_a_sweep_varies_the_out_of_trim_condition_in_the_scenario_files_units(native_plant_fmu, native_fmu):
    from dataclasses import replace

    from fmu_common.errors import InputError
    from fmu_common.units import FT_LBF, LBF
    from orchestrator.sweep import scenario_for
    base = load_scenario("out-of-trim-15kn")
    sc = scenario_for(base, {"excess_weight_lb": -20000.0, "excess_moment_ftlb": 5.0e5, "trim_control": True}, "x")
    assert sc.initial_excess_weight == -20000.0 * LBF and sc.initial_excess_moment == 5.0e5 * FT_LBF
    assert sc.switches() == {"trim_control"}
    # a field left out keeps the scenario's value
    assert scenario_for(base, {"excess_weight_lb": 0.0}, "y").initial_excess_moment == base.initial_excess_moment
    with pytest.raises(InputError, match=r"sweep field: excess_weight_lb = 1e\+30: outside"):
        scenario_for(base, {"excess_weight_lb": 1e30}, "z")
    # and the plant gets it: the planes push down on a light boat, lift a heavy one (60 s, no moment)
    bow = {}
    for lb in (-100000.0, 100000.0):
        short = replace(scenario_for(base, {"excess_weight_lb": lb, "excess_moment_ftlb": 0.0}, "a"), duration=60.0)
        bow[lb] = float(np.mean(run(short, native_plant_fmu, native_fmu)["plant.bow_plane"]))
    assert bow[-100000.0] < 0.0 < bow[100000.0]
