"""`hislo-sweep`: a grid of scripted dumping policies, run in parallel, and the Pareto
front of seat VDV against loading time.

    hislo-sweep                                   # the default grid over all families
    hislo-sweep --quick --seeds 1                 # a small grid
    hislo-sweep --policy constant --grid rate_fraction=0.1,0.3,1 --grid height_m=1.8,3,6
    hislo-sweep --ray [--ray-address auto]        # the same grid as Ray Tune trials

Prints every point (mean over the seeds), the Pareto front and the seat VDV the best
policy saves against `impulse` at +5 %, +10 % and +20 % loading time; writes the table
as JSON (``--json``) and the front as a plot (``--plot``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table
from tqdm import tqdm

from hislo_env.cli.common import check_against_env, seeds_text
from hislo_env.config.loader import load_overrides
from hislo_env.evaluation import sweep as sw
from hislo_env.evaluation.episode import usable_cores
from hislo_env.evaluation.results import write_json


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="hislo-sweep", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--policy", help="sweep one policy family with --grid (impulse is always added as the reference)"
    )
    ap.add_argument(
        "--grid", action="append", default=[], metavar="NAME=V1,V2", help="parameter values, repeatable"
    )
    ap.add_argument("--quick", action="store_true", help="a 7-point grid instead of the default 47")
    ap.add_argument("--seeds", type=int, default=2, help="episodes per point (seeds --seed .. --seed+N-1)")
    ap.add_argument(
        "--seed",
        type=int,
        default=0,
        help="first seed (default 0: the sweep explores; hislo-eval's held-out seeds start at 1000)",
    )
    ap.add_argument("--config", help="YAML of GentleDump settings overriding the default configuration")
    ap.add_argument("--workers", type=int, default=usable_cores())
    ap.add_argument("--ray", action="store_true", help="run the grid as Ray Tune trials")
    ap.add_argument("--ray-address", help="Ray cluster address (default: start a local instance)")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--plot", metavar="PNG")
    ap.add_argument("--markdown", metavar="FILE", help="write the tables as Markdown")
    ap.add_argument("--from-json", metavar="FILE", help="re-render a saved sweep (no episodes are run)")
    args = ap.parse_args(argv)
    if args.from_json:
        return rerender(args)
    if args.seeds < 1 or args.workers < 1:
        ap.error("--seeds and --workers must be >= 1")
    try:
        if args.policy == "impulse":
            ap.error("impulse is the reference and has no parameters; sweep another policy")
        if args.policy:
            grid = {"impulse": {}, **sw.parse_grid(args.policy, args.grid)}
        elif args.grid:
            ap.error("--grid needs --policy")
        else:
            grid = sw.QUICK_GRID if args.quick else sw.DEFAULT_GRID
        points = sw.grid_points(grid)
        from hislo_env.agents import make_policy

        for p in points:  # bad names and values fail here, before any episode
            make_policy(p.policy, **p.params)
        overrides = load_overrides(args.config)
        from hislo_env.config import loader

        loader.check_env_config(overrides)  # bad settings fail here, with the field named, not in a worker
        check_against_env([make_policy(p.policy, **p.params) for p in points], overrides)
    except (ValueError, FileNotFoundError) as err:
        print(f"hislo-sweep: {err}", file=sys.stderr)
        return 2

    seeds = list(range(args.seed, args.seed + args.seeds))
    n = len(points) * len(seeds)
    t0 = time.perf_counter()
    if args.ray:
        outcomes = sw.run_ray(points, seeds, overrides, args.ray_address)
    else:
        bar = tqdm(total=n, desc="sweep", unit="episode", file=sys.stderr)
        outcomes = sw.run_local(points, seeds, overrides, args.workers, progress=lambda o: bar.update())
        bar.close()
    wall = time.perf_counter() - t0
    summaries = sw.summarise(outcomes)

    console = Console(width=max(Console().width, 150))
    table = Table(
        title=(
            f"{len(points)} {'policy' if len(points) == 1 else 'policies'} x {len(seeds)} "
            f"{'seed' if len(seeds) == 1 else 'seeds'} ({seeds_text(seeds)}; "
            f"{n} {'episode' if n == 1 else 'episodes'}, "
            f"{wall / 60:.1f} min on {args.workers} workers)"
        )
    )
    for col in (
        "policy",
        "seat VDV, m/s^1.75",
        "loading time, s",
        "return",
        "spilled, t",
        "peak force, MN",
        "front",
    ):
        table.add_column(col, justify="right" if col != "policy" else "left")
    for s in summaries:
        table.add_row(
            s.point.label,
            f"{s.seat_vdv_total:.2f}±{s.seat_vdv_std:.2f}",
            f"{s.cycle_time_s:.1f}±{s.cycle_time_std:.1f}",
            f"{s.total_reward:.2f}",
            f"{s.spilled_kg / 1000:.1f}",
            f"{s.bed_force_peak_n / 1e6:.2f}",
            "*" if s.pareto else "",
        )
    console.print(table)
    rows = sw.savings(summaries)
    out = Table(title="seat VDV saved against impulse, by loading-time allowance")
    for col in ("allowance", "budget, s", "best policy", "seat VDV", "saving"):
        out.add_column(col)
    for r in rows:
        out.add_row(
            f"+{r['allowance']:.0%}",
            f"{r['cycle_budget_s']:.1f}",
            r["best"],
            f"{r['seat_vdv_total']:.2f}",
            f"{r['vdv_saving_fraction']:.0%}",
        )
    console.print(out)
    best_reward = sw.best_by_reward(summaries)
    best_constant = (
        sw.best_by_reward(summaries, "constant")
        if any(s.point.policy == "constant" for s in summaries)
        else None
    )
    console.print(
        f"best return: {best_reward.point.label} ({best_reward.total_reward:.2f})"
        + (
            f"; best constant: {best_constant.point.label} ({best_constant.total_reward:.2f})"
            if best_constant
            else ""
        )
    )
    if args.json:
        write_json(
            args.json,
            {
                "seeds": seeds,
                "config_overrides": overrides,
                "wall_s": wall,
                "workers": args.workers,
                "points": [s.as_dict() for s in summaries],
                "outcomes": [
                    {
                        "label": o.point.label,
                        "seed": o.seed,
                        "seat_vdv_total": o.seat_vdv_total,
                        "cycle_time_s": o.cycle_time_s,
                        "total_reward": o.total_reward,
                        "spilled_kg": o.spilled_kg,
                        "wall_s": o.wall_s,
                    }
                    for o in outcomes
                ],
                "savings": rows,
                "best_by_reward": best_reward.as_dict(),
                "best_constant_by_reward": best_constant.as_dict() if best_constant else None,
            },
            indent=1,
        )
        print(f"sweep written to {args.json}")
    if args.plot:
        sw.plot_front(summaries, args.plot)
        print(f"Pareto front plotted to {args.plot}")
    if args.markdown:
        Path(args.markdown).write_text(markdown(summaries, rows, best_constant, seeds))
        print(f"tables written to {args.markdown}")
    return 0


def _summaries_from_json(data: dict) -> list[sw.Summary]:
    out = []
    for p in data["points"]:
        point = sw.Point(p["point"]["policy"], dict(p["point"]["params"]))
        fields = {k: v for k, v in p.items() if k != "point"}
        out.append(sw.Summary(point, **fields))
    return out


def rerender(args: argparse.Namespace) -> int:
    data = json.loads(Path(args.from_json).read_text())
    summaries = sorted(_summaries_from_json(data), key=lambda s: s.cycle_time_s)
    rows = sw.savings(summaries)
    best_constant = (
        sw.best_by_reward(summaries, "constant")
        if any(s.point.policy == "constant" for s in summaries)
        else None
    )
    if args.plot:
        sw.plot_front(summaries, args.plot)
        print(f"Pareto front plotted to {args.plot}")
    if args.markdown:
        Path(args.markdown).write_text(markdown(summaries, rows, best_constant, data["seeds"]))
        print(f"tables written to {args.markdown}")
    return 0


def markdown(
    summaries: list[sw.Summary], rows: list[dict], best_constant: sw.Summary | None, seeds: list[int]
) -> str:
    ref = next(s for s in summaries if s.point.label == "impulse")
    out = [
        f"Mean ± standard deviation over seeds {seeds[0]}-{seeds[-1]}; loading time from the first "
        "arrival until the last pass left the dipper; * = on the Pareto front of seat VDV vs loading time.",
        "",
        "| policy | seat VDV, m/s^1.75 | loading time, s | "
        "vs impulse | return | spilled, t | peak force, MN | front |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in sorted(summaries, key=lambda s: -s.total_reward):
        out.append(
            f"| {s.point.label} | {s.seat_vdv_total:.2f} ± {s.seat_vdv_std:.2f} | {s.cycle_time_s:.1f} | "
            f"{100 * (s.cycle_time_s / ref.cycle_time_s - 1):+.0f} % | {s.total_reward:.2f} | "
            f"{s.spilled_kg / 1000:.1f} | {s.bed_force_peak_n / 1e6:.2f} | {'*' if s.pareto else ''} |"
        )
    out += [
        "",
        "| loading-time allowance | budget, s | "
        "lowest-VDV policy within it | seat VDV | saved against impulse |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| +{r['allowance']:.0%} | {r['cycle_budget_s']:.1f} | {r['best']} | "
            f"{r['seat_vdv_total']:.2f} | {r['vdv_saving_fraction']:.0%} |"
        )
    best = sw.best_by_reward(summaries)
    out += [
        "",
        f"Best return: {best.point.label} ({best.total_reward:.2f})"
        + (
            f"; best constant: {best_constant.point.label} ({best_constant.total_reward:.2f})."
            if best_constant
            else "."
        ),
        "",
    ]
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
