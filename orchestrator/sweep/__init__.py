"""Sweeps: many closed-loop runs of one base scenario over a grid and/or random samples of its fields.

A spec (TOML):

    [sweep]
    scenario = "thesis-depth-60ft"   # bundled name, or a scenario file (relative to the spec's folder)
    duration_s = 200                 # optional: replaces the scenario's duration
    [grid]                           # lists per field: every combination
    iw1 = [1, 3, 5]
    iw2 = [1, 3, 5]
    [random]                         # optional: count samples per grid point, [low, high] per field
    count = 10
    seed = 1
    c1 = [0.5, 20.0]                 # floats: uniform in [low, high); integers: uniform in low..high
    [cost]                           # optional: weight per metric; the best-weights table minimises it
    settling_time_s = 1.0
    stern_travel_deg = 0.01

Fields (SWEEP_FIELDS, thesis units): iw1, iw2, c1, c2 (from t = 0, replacing the scenario's changes of
them), speed_ftps / speed_kn (initial and commanded speed), depth_step_ft (every ordered depth change
becomes initial depth + step), the scenario file's sea_state, wave_seed, sea_heading, sensor_noise and
rate_estimator (checked per run as in a scenario file: a bad value is a failed row), heading_autopilot and
trim_control (the [scenario] switches), heading_step_deg (every ordered heading change becomes initial
heading + step), excess_weight_lb and excess_moment_ftlb (the [initial] out-of-trim keys, checked as there),
and `plant.NAME` /
`controller.NAME` for any FMU parameter (controller.gains, plant.significant_wave_height ...). A run's id is a hash of its field values: the same parameter set has the same
id in every sweep of the same spec. Outputs in DIR: results.csv (run_id, the varied fields, every summary
metric, error; a units row), journal.jsonl (one line per finished run, appended as it finishes: what
resume reads), spec.toml and version.txt. The rows are in expansion order whatever the completion order.
runs/<run_id>.csv (report.write_csv) for the runs marked with `save_runs` (the CLI's --save-run): a
finished run is run again only if its CSV is missing. One sweep at a time per DIR (DIR/.sweep.lock).
Local workers (LocalPool) take one run at a time: a run whose worker died goes to a new one once more, then
is a failed row; a worker exits when its master is gone; nothing they unpack outlives the sweep
(docs/orchestrator.md, Sweeps).

The modules, by concern: spec (the spec and its checks), runs (expansion, run ids, each run's scenario and
metrics), worker (one run in a worker), local_pool and dask_pool (where the runs go), results (journal,
results.csv, cost), runner (sweep: the lock, resume, the loop), weights (heatmaps, best weights). The names
below are the package's interface; the CLI, the tests and the benchmarks import them from here.
"""

from orchestrator.sweep.dask_pool import DaskPool
from orchestrator.sweep.local_pool import WATCH_PERIOD_S, LocalPool
from orchestrator.sweep.results import cost_of, read_journal, write_results
from orchestrator.sweep.runner import Stopped, lock_out, remove_stale_temporaries, sweep
from orchestrator.sweep.runs import expand, metrics, run_id, scenario_for
from orchestrator.sweep.spec import MAX_RUNS, METRICS, SWEEP_DIR, SWEEP_FIELDS, Spec, SpecError, load_spec
from orchestrator.sweep.weights import best_weights, write_best, write_heatmaps
from orchestrator.sweep.worker import close_worker_fmus, run_task

__all__ = ["DaskPool", "LocalPool", "MAX_RUNS", "METRICS", "SWEEP_DIR", "SWEEP_FIELDS", "Spec", "SpecError",
           "Stopped", "WATCH_PERIOD_S", "best_weights", "close_worker_fmus", "cost_of", "expand", "load_spec",
           "lock_out", "metrics", "read_journal", "remove_stale_temporaries", "run_id", "run_task",
           "scenario_for", "sweep", "write_best", "write_heatmaps", "write_results"]
