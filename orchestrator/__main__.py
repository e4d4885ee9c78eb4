"""Command line of the orchestrator.

    python -m orchestrator list
    python -m orchestrator compare SCENARIO SCENARIO [...] [--plant FMU] [--controller FMU] [--out DIR]
    python -m orchestrator run SCENARIO [--plant FMU] [--controller FMU] [--map FILE] [--out DIR]
                               [--ordering gauss-seidel|jacobi] [--duration S] [--no-plots] [--si-only]

SCENARIO is a bundled name (see `list`), a scenario .toml file or a thesis card deck (.cards). A run writes
DIR/<scenario>.csv (SI columns and thesis-unit columns, a units row), the thesis's five plots and an
overview as PNG, and prints a summary. `compare` runs several scenarios with the same FMUs, overlays their
five plots in DIR/compare_<names>.png and prints their summaries side by side. Exit status 0 on success, 2
on bad input, 1 when an FMU fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fmu_common.errors import InputError, ProjectError
from orchestrator.connections import default_map, load_map
from orchestrator.master import Ordering, run
from orchestrator.report import compare_lines, summarize, write_comparison, write_csv, write_plots
from orchestrator.scenario import bundled_scenarios, load_scenario

DEFAULT_PLANT = Path("fmus/SubmarinePlant.fmu")
DEFAULT_CONTROLLER = Path("fmus/Controller8080.fmu")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m orchestrator", description=__doc__.splitlines()[0],
                                     epilog="Scenario files keep the thesis's units (ft, ft/s, deg, s); "
                                            "FMU interfaces are SI.")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the bundled scenarios")
    r = sub.add_parser("run", help="run a scenario with two FMUs")
    r.add_argument("scenario", help="bundled scenario name, .toml scenario file or .cards deck")
    r.add_argument("--plant", type=Path, default=DEFAULT_PLANT, help=f"plant FMU (default {DEFAULT_PLANT})")
    r.add_argument("--controller", type=Path, default=DEFAULT_CONTROLLER,
                   help=f"controller FMU (default {DEFAULT_CONTROLLER})")
    r.add_argument("--map", type=Path, help="connection map (TOML) for FMUs whose names differ")
    r.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    r.add_argument("--ordering", default=Ordering.GAUSS_SEIDEL.value,
                   choices=[o.value for o in Ordering], help="co-simulation ordering (default gauss-seidel)")
    r.add_argument("--duration", type=float, help="override the duration (s)")
    r.add_argument("--no-plots", action="store_true", help="write the CSV only")
    r.add_argument("--si-only", action="store_true", help="CSV without the thesis-unit columns")
    c = sub.add_parser("compare", help="run several scenarios and compare them (plots overlaid, summaries)")
    c.add_argument("scenarios", nargs="+", help="two or more scenario names or files")
    c.add_argument("--plant", type=Path, default=DEFAULT_PLANT, help=f"plant FMU (default {DEFAULT_PLANT})")
    c.add_argument("--controller", type=Path, default=DEFAULT_CONTROLLER,
                   help=f"controller FMU (default {DEFAULT_CONTROLLER})")
    c.add_argument("--map", type=Path, help="connection map (TOML) for FMUs whose names differ")
    c.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    c.add_argument("--ordering", default=Ordering.GAUSS_SEIDEL.value, choices=[o.value for o in Ordering])
    return parser


def _compare(args) -> int:
    if len(args.scenarios) < 2:
        raise InputError("compare needs at least two scenarios")
    cmap = load_map(args.map) if args.map else default_map()
    _check_fmus(args)
    results = [run(load_scenario(name), args.plant, args.controller, cmap, args.ordering)
               for name in args.scenarios]
    names = [r.scenario.name for r in results]
    path = write_comparison(results, args.out / f"compare_{'_'.join(names)}.png")
    for line in compare_lines(names, [summarize(r) for r in results]):
        print(line)
    print(f"wrote {path}")
    return 0


def _check_fmus(args) -> None:
    for role, path in (("plant", args.plant), ("controller", args.controller)):
        if not path.is_file():
            raise InputError(f"--{role} {path}: no such FMU (python build.py builds fmus/)")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "list":
        for name, path in bundled_scenarios().items():
            sc = load_scenario(path)
            print(f"{name:34s} {sc.duration:6.0f} s  {sc.description}")
        return 0
    try:
        if args.command == "compare":
            return _compare(args)
        scenario = load_scenario(args.scenario, args.duration)
        cmap = load_map(args.map) if args.map else default_map()
        _check_fmus(args)
        result = run(scenario, args.plant, args.controller, cmap, args.ordering)
    except InputError as exc:
        print(f"orchestrator: error: {exc}", file=sys.stderr)
        return 2
    except ProjectError as exc:
        print(f"orchestrator: error: {exc}", file=sys.stderr)
        return 1
    csv_path = write_csv(result, args.out / f"{scenario.name}.csv", thesis_units=not args.si_only)
    written = [csv_path] + ([] if args.no_plots else write_plots(result, args.out))
    print(f"{scenario.name}: {scenario.description}")
    print(f"  {scenario.duration:.0f} s simulated in {result.wall_time:.2f} s wall "
          f"({scenario.duration / result.wall_time:.0f}x real time), {result.ordering.value}, "
          f"sample period {scenario.sample_period} s")
    for line in summarize(result).lines():
        print("  " + line)
    for path in written:
        print(f"  wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
