"""Policies on held-out operating conditions (domain randomisation's evaluation).

Each policy plays the same episode seeds under each condition set: named corner cases
(``configs/conditions/heldout.yaml`` by default, or ``--conditions FILE``) and/or
``--draw N`` sets drawn from a randomisation spec with condition seeds disjoint from
training (``--condition-seed``). Prints seat VDV, loading time, return and spillage per
set and over all sets, and writes them with every episode as JSON (``--json``).

    python bench/robustness_conditions.py --policy impulse \\
        --policy lower-then-release:height_m=3.5,rate_fraction=1 --seeds 5 \\
        --json docs/results/robustness_conditions_scripted.json
    python bench/robustness_conditions.py --from-json docs/results/robustness_conditions_scripted.json
    python bench/robustness_conditions.py --policy run/best/best_model.zip --draw 10 --no-named
    python bench/robustness_conditions.py --env fast --conditions my_sets.yaml --seeds 20
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from hislo_env.agents.specs import actor_from_spec  # noqa: E402
from hislo_env.config import conditions as conditions_lib  # noqa: E402
from hislo_env.config.loader import ConfigError, load_overrides  # noqa: E402
from hislo_env.evaluation.conditions_eval import drawn_sets, evaluate_conditions  # noqa: E402
from hislo_env.evaluation.results import write_json  # noqa: E402

COLUMNS = (
    ("seat VDV, m/s^1.75", "seat_vdv_total", 1.0),
    ("loading time, s", "cycle_time_s", 1.0),
    ("return", "total_reward", 1.0),
    ("spilled, t", "spilled_kg", 1e-3),
)


def table(results: list[dict]) -> str:
    from rich.console import Console
    from rich.table import Table

    console = Console(record=True, width=200, file=io.StringIO())
    t = Table(title="Held-out conditions: mean ± std over the seeds")
    for head in ("policy", "condition set", *(c[0] for c in COLUMNS), "VDV vs first set"):
        t.add_column(head, justify="left" if head in ("policy", "condition set") else "right", no_wrap=True)
    for res in results:
        sets = list(res["by_set"])
        ref = res["by_set"][sets[0]]["seat_vdv_total"]["mean"]
        for name in [*sets, "overall"]:
            s = res["overall"] if name == "overall" else res["by_set"][name]
            cells = [f"{s[k]['mean'] * f:.3f} ± {s[k]['std'] * f:.3f}" for _, k, f in COLUMNS]
            rel = f"{100 * (s['seat_vdv_total']['mean'] / ref - 1):+.1f} %"
            t.add_row(res["policy"]["label"], name, *cells, rel)
    console.print(t)
    return console.export_text()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from-json", type=Path, help="print the table of a results file written by --json")
    ap.add_argument(
        "--policy",
        action="append",
        help="NAME, NAME:K=V,K=V or MODEL.zip (repeatable), as hislo-sweep and hislo-dataset take them",
    )
    ap.add_argument("--conditions", default="heldout", help="named condition sets: shipped name or YAML path")
    ap.add_argument("--no-named", action="store_true", help="only the drawn sets (--draw)")
    ap.add_argument("--draw", type=int, default=0, help="also this many sets drawn from --spec")
    ap.add_argument(
        "--spec", default="default", help="randomisation spec of --draw: shipped name or YAML path"
    )
    ap.add_argument(
        "--condition-seed",
        type=int,
        default=50_000,
        help="seed of the first drawn set (keep it outside the episode seeds used in training)",
    )
    ap.add_argument("--seeds", type=int, default=5, help="episode seeds per condition set")
    ap.add_argument("--first-seed", type=int, default=1000, help="first episode seed (held-out range)")
    ap.add_argument("--env", choices=("full", "fast"), default="full")
    ap.add_argument("--config", help="YAML file of GentleDump settings to override")
    ap.add_argument("--json", type=Path, help="write every episode and the summaries here")
    ap.add_argument("--trust-pickle", action="store_true", help="see hislo-eval --help")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if args.from_json:
        import json

        print(table(json.loads(args.from_json.read_text())["results"]), end="")
        return 0
    if not args.policy:
        ap.error("--policy is required (or --from-json)")
    try:
        if args.seeds < 1 or args.draw < 0 or args.first_seed < 0 or args.condition_seed < 0:
            raise ValueError("--seeds must be >= 1; --draw, --first-seed and --condition-seed >= 0")
        sets = {} if args.no_named else conditions_lib.condition_sets(args.conditions)
        if args.draw:
            sets.update(
                drawn_sets(conditions_lib.randomization_spec(args.spec), args.draw, args.condition_seed)
            )
        overrides = load_overrides(args.config)
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        results = []
        t0 = time.perf_counter()
        for spec in args.policy:
            res = evaluate_conditions(
                actor_from_spec(spec, args.trust_pickle),
                spec,
                sets,
                seeds,
                overrides,
                args.env,
                progress=not args.quiet,
            )
            res["policy"]["label"] = spec
            results.append(res)
    except (ValueError, ConfigError, FileNotFoundError) as err:
        print(f"robustness_conditions: {err}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    print(table(results), end="")
    n = sum(len(r["episodes"]) for r in results)
    print(f"{n} episodes in {wall:.0f} s ({wall / n:.2f} s each, the scenes' compilation included)")
    if args.json:
        payload = {
            "command": "python bench/robustness_conditions.py "
            + " ".join(argv if argv is not None else sys.argv[1:]),
            "wall_s": wall,
            "results": results,
        }
        write_json(args.json, payload)
        print(f"results written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
