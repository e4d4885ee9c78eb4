"""Two runs of one sweep spec under different settings, compared run by run: how far the costs move and
whether the ranking of the weight pairs survives.

    python benchmarks/compare_sweeps.py SPEC A/results.csv B/results.csv

SPEC is the sweep spec both were made from (its [cost] weighs the metrics; a bundled name such as
weights-by-sea-state or a file); A and B are the two sweeps' results.csv (`python -m orchestrator sweep`),
e.g. the exact model and the same grid with `plant.integration_step` changed in B's spec. The runs are
matched by their grid values; per group (every grid field but the weights iw1, iw2: sea state, seed, ...)
it prints the median and largest |cost B - cost A| / cost A, the Spearman rank correlation of the costs
(1: the same order of the weight pairs) and each sweep's best pair. Runs that failed or did not settle in
either sweep (cost inf) are left out and counted. To judge an approximation, compare its change with the
change a refinement of the exact model makes (e.g. integration_step halved): that is how well the model
itself resolves the question (docs/plant.md "What reaches issue 25's targets").
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from scipy.stats import spearmanr  # noqa: E402

from fmu_common.errors import InputError  # noqa: E402
from orchestrator.sweep.results import cost_of  # noqa: E402
from orchestrator.sweep.spec import load_spec  # noqa: E402

WEIGHTS = ("iw1", "iw2")


def _spec_path(name: str) -> Path:
    bundled = ROOT / "orchestrator" / "sweeps" / f"{name}.toml"
    return bundled if not Path(name).exists() and bundled.exists() else Path(name)


def costs(spec, path: Path) -> dict[tuple, float]:
    """{grid values of a run: its cost} from a results.csv (its second row holds the units)."""
    fields = spec.fields
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or any(name not in rows[0] for name in fields):
        raise InputError(f"{path}: not a results.csv of this spec (columns {', '.join(fields)} expected)")
    out = {}
    for row in rows[1:]:
        metrics = {}
        for name in spec.cost:
            try:
                metrics[name] = float(row[name])
            except (KeyError, ValueError):
                metrics[name] = math.nan
        out[tuple(row[name] for name in fields)] = cost_of(spec, metrics)
    return out


def _best(costs_: dict, keys: list[tuple], fields: list[str], weight_at: list[int]) -> str:
    """The weight pair of the cheapest of `keys`, and its cost."""
    k = min(keys, key=costs_.get)
    return " ".join(f"{fields[i]}={k[i]}" for i in weight_at) + f" ({costs_[k]:.4g})"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", help="the sweep spec (bundled name or file)")
    parser.add_argument("a", type=Path, help="results.csv of the reference sweep")
    parser.add_argument("b", type=Path, help="results.csv of the other sweep")
    args = parser.parse_args()
    try:
        spec = load_spec(_spec_path(args.spec))
        a, b = costs(spec, args.a), costs(spec, args.b)
    except (InputError, OSError) as exc:
        print(exc, file=sys.stderr)
        return 2
    fields = spec.fields
    missing = set(a) ^ set(b)
    if missing:
        print(f"the sweeps hold different runs ({len(missing)} in one only): not the same grid", file=sys.stderr)
        return 2
    weight_at = [fields.index(w) for w in WEIGHTS if w in fields]
    group_at = [i for i in range(len(fields)) if i not in weight_at]
    groups: dict[tuple, list[tuple]] = {}
    for key in a:
        groups.setdefault(tuple(key[i] for i in group_at), []).append(key)
    print(f"{args.b} against {args.a}, cost = "
          f"{' + '.join(f'{w:g} {m}' for m, w in spec.cost.items())}")
    for group, keys in sorted(groups.items()):
        kept = [k for k in keys if math.isfinite(a[k]) and math.isfinite(b[k])]
        label = ", ".join(f"{fields[i]} = {v}" for i, v in zip(group_at, group)) or "all runs"
        if len(kept) < 2:
            print(f"  {label}: {len(kept)} comparable runs")
            continue
        change = [abs(b[k] - a[k]) / abs(a[k]) for k in kept]
        rho = spearmanr([a[k] for k in kept], [b[k] for k in kept]).statistic
        best_a, best_b = (_best(c, kept, fields, weight_at) for c in (a, b))
        print(f"  {label}: |dcost|/cost median {statistics.median(change):.2%}, largest {max(change):.2%}; "
              f"Spearman {rho:.3f}; best {best_a} -> {best_b}"
              f"{f'; {len(keys) - len(kept)} runs left out (inf)' if len(kept) < len(keys) else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
