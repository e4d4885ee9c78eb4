"""Command line of the orchestrator.

    python -m orchestrator list
    python -m orchestrator compare SCENARIO SCENARIO [...] [--plant FMU] [--controller FMU] [--out DIR]
    python -m orchestrator run SCENARIO [--plant FMU] [--controller FMU] [--map FILE] [--out DIR]
                               [--ordering gauss-seidel|jacobi] [--duration S] [--no-plots] [--si-only]
    python -m orchestrator sweep SPEC.toml [--out DIR] [--save-run RUN_ID] [--workers N | --scheduler ADDR]
    python -m orchestrator trainer [--port 8000] [--host 127.0.0.1] [--plant FMU] [--controller FMU]
                                   [--max-sessions N] [--out DIR] [--gain-source table|computed]

SCENARIO is a bundled name (see `list`), a scenario .toml file or a thesis card deck (.cards). A run writes
DIR/<scenario>.csv (SI columns and thesis-unit columns, a units row), the thesis's five plots and an
overview as PNG, and prints a summary. `compare` runs several scenarios with the same FMUs, overlays their
five plots in DIR/compare_<names>.png and prints their summaries side by side. `sweep` runs a spec's
grid / random samples (orchestrator/sweep/) into DIR/results.csv, resuming a sweep already there. `trainer`
serves the training simulator (docs/trainer.md) until Ctrl-C. Without --plant / --controller, run, compare,
sweep and trainer take the fastest pair built (BUILT_PAIRS) and name the pair in their first line. Exit status
0 on success, 2 on bad input (one line naming the file, field or option), 1 when an FMU fails, 130 / 143 when
SIGINT / SIGTERM stopped the run. The inputs (scenarios, map, FMUs, --out) are checked before anything is simulated;
the outputs appear together at the end or not at all.
"""

from __future__ import annotations

import os

# Before numpy is first imported: OpenBLAS starting its pool of threads took 70 ms of the command's start-up
# (benchmarks/bench_wait.py), and nothing here multiplies matrices large enough to use it (a sweep's workers,
# which inherit this, are one process per core anyway). A value the user set wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import hashlib
import math
import signal
import sys
import threading
from contextlib import closing, contextmanager, nullcontext
from pathlib import Path

from fmu_common.errors import InputError, ProjectError
from fmu_common.files import OutputFolder
from orchestrator.connections import default_map, load_map, resolve
from orchestrator.fmu_instance import read_fmu
from orchestrator.master import Ordering, Stopped, option_parameters, run
from orchestrator.progress import Progress, simulated
from orchestrator.report import PlotProcess, compare_lines, summarize, write_comparison, write_csv
from orchestrator.scenario import (MAX_DURATION, bundled_scenarios, check_name, check_parameters, check_range,
                                   load_scenario)

# The pairs build.py makes, fastest first (benchmarks/bench_native_pair.py --fmi3 measures them side by side;
# all give the same numbers bit for bit): --plant / --controller not given come from the first one built.
BUILT_PAIRS = (("native FMI 2.0 pair", Path("fmus/native")), ("FMI 3.0 pair", Path("fmus/fmi3")),
               ("pythonfmu pair", Path("fmus")))
PLANT_FILE, CONTROLLER_FILE = "SubmarinePlant.fmu", "Controller8080.fmu"
_DEFAULT_HELP = f"default: the fastest pair built, from {', else '.join(f'{f}/' for _, f in BUILT_PAIRS)}"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line (argparse's usage block would make it several), exit 2
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or not 0 < value <= MAX_DURATION:
        raise argparse.ArgumentTypeError(f"{text}: must be a number of seconds in (0, {MAX_DURATION:.0f}] s")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m orchestrator", description=__doc__.splitlines()[0],
                     epilog="Scenario files keep the thesis's units (ft, ft/s, deg, s); FMU interfaces are SI.")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the bundled scenarios")
    r = sub.add_parser("run", help="run a scenario with two FMUs")
    r.add_argument("scenario", help="bundled scenario name, .toml scenario file or .cards deck")
    r.add_argument("--plant", type=Path, help=f"plant FMU ({_DEFAULT_HELP})")
    r.add_argument("--controller", type=Path, help=f"controller FMU ({_DEFAULT_HELP})")
    r.add_argument("--map", type=Path, help="connection map (TOML) for FMUs whose names differ")
    r.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    r.add_argument("--ordering", default=Ordering.GAUSS_SEIDEL.value,
                   choices=[o.value for o in Ordering], help="co-simulation ordering (default gauss-seidel)")
    r.add_argument("--duration", type=_seconds,
                   help=f"override the duration (s, at most {MAX_DURATION:.0f} s and a whole number of "
                        f"sample periods)")
    r.add_argument("--no-plots", action="store_true", help="write the CSV only")
    r.add_argument("--si-only", action="store_true", help="CSV without the thesis-unit columns")
    c = sub.add_parser("compare", help="run several scenarios and compare them (plots overlaid, summaries)")
    c.add_argument("scenarios", nargs="+", help="two or more scenario names or files")
    c.add_argument("--plant", type=Path, help=f"plant FMU ({_DEFAULT_HELP})")
    c.add_argument("--controller", type=Path, help=f"controller FMU ({_DEFAULT_HELP})")
    c.add_argument("--map", type=Path, help="connection map (TOML) for FMUs whose names differ")
    c.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    c.add_argument("--ordering", default=Ordering.GAUSS_SEIDEL.value, choices=[o.value for o in Ordering])
    w = sub.add_parser("sweep", help="many runs over a grid / random samples of scenario fields")
    w.add_argument("spec", type=Path, help="sweep spec (TOML; see orchestrator/sweep/__init__.py)")
    w.add_argument("--plant", type=Path, help=f"plant FMU ({_DEFAULT_HELP})")
    w.add_argument("--controller", type=Path, help=f"controller FMU ({_DEFAULT_HELP})")
    w.add_argument("--map", type=Path, help="connection map (TOML) for FMUs whose names differ")
    w.add_argument("--out", type=Path, default=Path("out/sweep"), help="output folder (default out/sweep/)")
    w.add_argument("--ordering", default=Ordering.GAUSS_SEIDEL.value, choices=[o.value for o in Ordering])
    w.add_argument("--save-run", action="append", default=[], metavar="RUN_ID",
                   help="also write DIR/runs/RUN_ID.csv (a run_id of results.csv; repeatable; 'all': every "
                        "run); a finished run is run again for it if the CSV is missing")
    how = w.add_mutually_exclusive_group()
    how.add_argument("--workers", type=_positive, help="local worker processes (default: the number of cores)")
    how.add_argument("--scheduler", help="address of a running Dask distributed scheduler, tcp://HOST:PORT")
    t = sub.add_parser("trainer", help="serve the training simulator page (docs/trainer.md)")
    t.add_argument("--port", type=_port, default=8000, help="TCP port (default 8000)")
    t.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1, this machine "
                                                        "only)")
    t.add_argument("--plant", type=Path, help=f"plant FMU ({_DEFAULT_HELP})")
    t.add_argument("--controller", type=Path, help=f"controller FMU ({_DEFAULT_HELP})")
    t.add_argument("--max-sessions", type=_positive, default=4,
                   help="concurrent sessions (browser tabs) at most (default 4)")
    t.add_argument("--gain-source", choices=("table", "computed"), default="table",
                   help="the gains a new session's 8080 flies: the ROM's table or the gain computer's "
                        "(a second 8080 solving the Riccati equation; docs/controller.md); the trainee can "
                        "switch in the 8080 tab (default table)")
    t.add_argument("--out", type=Path, default=Path("out/trainer"),
                   help="folder of the trainer's output: results.sqlite, the exercise results per trainee "
                        "(default out/trainer)")
    return parser


def _port(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a TCP port (1..65535)")
    return int(text)


def _trainer(args) -> int:
    """Checked before anything listens: both FMUs usable and with our variable names, the address free."""
    from orchestrator.trainer.server import Trainer, listen, serve
    from orchestrator.trainer.session import VARIABLES_USED
    variables = _fmu_variables(args)
    for role, names in VARIABLES_USED.items():
        missing = [n for n in names if n not in variables[role]]
        if missing:
            raise InputError(f"--{role} {getattr(args, role)}: has no {', '.join(missing)}; the trainer couples "
                             f"the FMUs by our variable names (docs/CONVENTIONS.md) and takes no map")
    resolve(default_map(), variables)
    try:
        sock = listen(args.host, args.port)
    except OSError as exc:
        raise InputError(f"--host {args.host} --port {args.port}: cannot listen there "
                         f"({exc.strerror or exc})") from None
    try:
        trainer = Trainer(args.plant, args.controller, args.max_sessions, results=_results_file(args.out),
                          gain_source=args.gain_source)
    except BaseException:
        sock.close()
        raise
    first = [f"; {args.pair}"]   # the address line, the first, names the pair too
    serve(trainer, sock, lambda line: print(line + (first.pop() if first else ""), flush=True))
    return 0


def _results_file(out: Path) -> Path:
    """--out DIR's results.sqlite, refused (exit 2) where it cannot be written."""
    import sqlite3
    path = out / "results.sqlite"
    try:
        out.mkdir(parents=True, exist_ok=True)
        sqlite3.connect(path).close()
    except (OSError, sqlite3.Error) as exc:
        raise InputError(f"--out {out}: cannot keep results there ({exc})") from None
    return path


def _choose_pair(args) -> str:
    """--plant / --controller not given: from the fastest pair built (BUILT_PAIRS; none built: the pythonfmu
    pair's paths, which the input checks then report missing). The line that names the pair used."""
    label, folder = next(((label, folder) for label, folder in BUILT_PAIRS
                          if (folder / PLANT_FILE).is_file() and (folder / CONTROLLER_FILE).is_file()),
                         BUILT_PAIRS[-1])
    given = [f"--{role}" for role in ("plant", "controller") if getattr(args, role) is not None]
    args.plant = args.plant if args.plant is not None else folder / PLANT_FILE
    args.controller = args.controller if args.controller is not None else folder / CONTROLLER_FILE
    if not given:
        how = f"the {label}, the fastest one built"
    elif len(given) == 2:
        how = "as given"
    else:
        how = f"{given[0]} as given, the other from the {label}"
    return f"pair: {args.plant} + {args.controller} ({how})"


def _positive(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive whole number")
    return int(text)


class _StopFlag:
    """SIGINT and SIGTERM: raise _Interrupted at once, except inside `with flag.deferred():`, where they
    only set the flag, which the master checks between steps.

    Deferred: while FMUs run (pythonfmu runs the FMUs' Python in this interpreter, so an exception raised
    there would be an FMU fatal error, then a crash at exit) and while the outputs are moved into place (all
    of them or none). Everything else (reading and checking the inputs, making the plots) is plain Python
    that a raise ends cleanly, within a second however long it would have taken. A signal the process was
    started ignoring (a background job's SIGINT) stays ignored.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.signum: int | None = None
        self._old: dict = {}
        self._deferred = False
        self._where = "while reading and checking the inputs"

    def __enter__(self) -> "_StopFlag":
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                old = signal.getsignal(s)
                if old is not signal.SIG_IGN:
                    self._old[s] = old
                    signal.signal(s, self._set)
        return self

    def _set(self, signum, frame) -> None:
        if self.signum is not None:
            return   # a second signal: the first one's cleanup is under way
        self.signum = signum
        if not self._deferred:
            raise _Interrupted(self._where)

    def phase(self, where: str) -> None:
        """From here on an interrupt says it came `where`; one already flagged (whose raise some library code
        swallowed) raises now, naming the phase it came in."""
        if self.signum is not None:
            raise _Interrupted(self._where)
        self._where = where

    @contextmanager
    def deferred(self):
        self._deferred = True
        try:
            yield
        finally:
            self._deferred = False

    def __call__(self) -> bool:
        return self.signum is not None

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            signal.signal(s, old if old is not None else signal.SIG_DFL)


class _Interrupted(BaseException):
    """A signal ended the command. A BaseException, as KeyboardInterrupt is: the code it interrupts may catch
    Exception to turn a library's failure into a message (fmpy's model-description errors), and must not
    turn an interrupt into one."""

    def __init__(self, where: str):
        super().__init__(where)
        self.where = where


def _fmu_variables(args) -> dict[str, dict]:
    """Each FMU's variables by name; FmuFileError naming --plant / --controller if it is no usable FMU."""
    out = {}
    for role in ("plant", "controller"):
        path = getattr(args, role)
        hint = " (python build.py builds fmus/)" if not path.exists() else ""
        try:
            md = read_fmu(path, f"--{role} {path}")
        except InputError as exc:
            raise type(exc)(f"{exc}{hint}") from None
        out[role] = {v.name: v for v in md.modelVariables}
    return out


def _checked_inputs(args, scenarios):
    """Everything a run reads, checked before anything is simulated or written: map, FMUs, scenarios'
    FMU parameters, --out (created, with a hidden staging folder to write the outputs into)."""
    cmap = load_map(args.map) if args.map else default_map()
    variables = _fmu_variables(args)
    resolve(cmap, variables)
    for scenario in scenarios:
        check_name(scenario.name, f"scenario {scenario.source or scenario.name}: name")
        _check_scenario_parameters(scenario, cmap, variables)
    _check_out(args.out)
    try:
        out = OutputFolder(args.out)
    except OSError as exc:
        raise InputError(f"--out {args.out}: cannot write there ({exc.strerror or exc})") from None
    return cmap, out


def _check_scenario_parameters(scenario, cmap, variables) -> None:
    """The scenario's FMU parameters, from its [plant] / [controller] tables and its options (start depth and
    speed, the sea, ...), each of its FMU's type and within the FMU's declared minimum and maximum."""
    for role in ("plant", "controller"):
        check_parameters(scenario, role, variables[role])
    for ep, value in option_parameters(scenario, cmap, variables).items():   # the sea, noise... reach an FMU
        check_range(f"{scenario.source or scenario.name}: {ep}", ep.role, variables[ep.role][ep.name], value)


def _check_out(out: Path) -> None:
    if out.is_symlink() and not out.exists():
        raise InputError(f"--out {out}: a symbolic link to {os.readlink(out)}, which does not exist")
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")


def _run_one(scenario, args, cmap, flag, label: str = ""):
    """One run; on a terminal, a progress line on stderr once it takes more than a few seconds."""
    try:
        with flag.deferred(), Progress(simulated(label or scenario.name, scenario.duration)) as progress:
            result = run(scenario, args.plant, args.controller, cmap, args.ordering, should_stop=flag,
                         progress=progress.update)
    except Stopped as exc:
        raise _Interrupted(f"at t = {exc.time:.10g} s of {scenario.duration:.10g} s simulated "
                           f"(scenario {scenario.name})") from None
    flag.phase(f"after the run of scenario {scenario.name}")   # a signal during its last step raises here
    return result


def _compare(args, flag) -> int:
    if len(args.scenarios) < 2:
        raise InputError("compare: give at least two scenarios")
    scenarios = [load_scenario(name) for name in args.scenarios]
    cmap, out = _checked_inputs(args, scenarios)
    with out:
        results = [_run_one(scenario, args, cmap, flag, f"{scenario.name} ({i} of {len(scenarios)})")
                   for i, scenario in enumerate(scenarios, start=1)]
        names = [r.scenario.name for r in results]
        stem = f"compare_{'_'.join(names)}"
        if len(stem) > 200:  # a file name has at most 255 bytes
            stem = f"{stem[:190]}-{hashlib.sha256(stem.encode()).hexdigest()[:8]}"
        flag.phase(f"while writing the comparison of {', '.join(names)} (their runs had finished)")
        write_comparison(results, out.staging / f"{stem}.png")
        lines = [args.pair, *compare_lines(names, [summarize(r) for r in results]),
                 f"wrote {args.out / f'{stem}.png'}"]
        _commit_and_print(out, lines, flag)
    return 0


def _run(args, flag) -> int:
    # forked first, before any FMU is loaded: begun after the inputs were checked, matplotlib's import there
    # had outlasted the run here (a bad input ends the process with the block)
    with PlotProcess() if not args.no_plots else nullcontext() as plots:
        scenario = load_scenario(args.scenario, args.duration, "--duration")
        cmap, out = _checked_inputs(args, [scenario])
        with out, closing(plots) if plots else nullcontext():   # drawing ended before a failure clears out
            result = _run_one(scenario, args, cmap, flag)
            flag.phase(f"while writing the outputs of {scenario.name} (its run had finished)")
            if plots:
                plots.start(result, out.staging)   # drawn in two other processes while this one writes the CSV
            staged = [write_csv(result, out.staging / f"{scenario.name}.csv", thesis_units=not args.si_only)]
            summary = summarize(result).lines()   # while the PNGs are still being drawn
            if plots:
                staged += plots.wait()
            lines = [args.pair, f"{scenario.name}: {scenario.description}",
                     f"  {scenario.duration:.0f} s simulated in {result.wall_time:.2f} s wall "
                     f"({scenario.duration / result.wall_time:.0f}x real time), {result.ordering.value}, "
                     f"sample period {scenario.sample_period} s",
                     *("  " + line for line in summary),
                     *(f"  wrote {args.out / path.name}" for path in staged)]
            _commit_and_print(out, lines, flag)
    return 0


def _commit_and_print(out: OutputFolder, lines: list[str], flag: _StopFlag) -> None:
    """All outputs or none: a signal from here on lets the commit and the summary finish (exit 0)."""
    with flag.deferred():
        out.commit()
        for line in lines:
            print(line)


def _sweep(args, flag) -> int:
    from orchestrator import sweep
    spec = sweep.load_spec(args.spec)
    cmap = load_map(args.map) if args.map else default_map()
    variables = _fmu_variables(args)
    resolve(cmap, variables)
    _check_scenario_parameters(spec.base, cmap, variables)
    _check_out(args.out)
    print(args.pair, flush=True)
    try:
        with flag.deferred():   # the sweep stops its workers and keeps its finished rows itself
            new, total = sweep.sweep(spec, args.out, args.plant, args.controller, cmap, args.ordering,
                                     args.workers, args.scheduler, flag,
                                     "all" if "all" in args.save_run else args.save_run)
    except sweep.Stopped as exc:
        raise _Interrupted(f"{exc}; finished rows kept in {args.out / 'results.csv'}") from None
    flag.phase(f"while drawing the sweep's heatmaps; finished rows kept in {args.out / 'results.csv'}")
    print(f"{new} runs now, {total} in the sweep; wrote {args.out / 'results.csv'}")
    runs, rows = sweep.expand(spec), sweep.read_journal(args.out / "journal.jsonl")
    for path in sweep.write_heatmaps(spec, runs, rows, args.out):
        print(f"wrote {path}")
    if spec.cost and {"iw1", "iw2"} <= set(spec.grid):
        for line in sweep.write_best(spec, runs, rows, args.out / "best.csv"):
            print(line)
    return 0


def _list(args, flag) -> int:
    for name, path in bundled_scenarios().items():
        sc = load_scenario(path)
        print(f"{name:34s} {sc.duration:6.0f} s  {sc.description}")
    return 0


def _failed(exc: ProjectError) -> int:
    """One line on stderr; exit 2 for bad input (InputError), 1 for anything else that went wrong."""
    print(f"orchestrator: error: {exc}", file=sys.stderr)
    return 2 if isinstance(exc, InputError) else 1


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command != "list":
        args.pair = _choose_pair(args)
    if args.command == "trainer":   # uvicorn handles SIGINT / SIGTERM itself (a graceful shutdown)
        try:
            return _trainer(args)
        except ProjectError as exc:
            return _failed(exc)
    with _StopFlag() as flag:
        try:
            return {"compare": _compare, "sweep": _sweep, "run": _run, "list": _list}[args.command](args, flag)
        except _Interrupted as exc:
            name = signal.Signals(flag.signum).name
            kept = "" if args.command in ("sweep", "list") else f"; nothing written to {args.out}"
            print(f"orchestrator: interrupted by {name} {exc.where}{kept}", file=sys.stderr)
            return 128 + flag.signum
        except ProjectError as exc:
            return _failed(exc)
        except OSError as exc:  # writing the outputs: a full disk, a folder removed meanwhile
            print(f"orchestrator: error: --out {args.out}: {exc}", file=sys.stderr)
            return 1


if __name__ == "__main__":
    sys.exit(main())
