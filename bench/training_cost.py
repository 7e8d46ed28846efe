"""The training cost of hislo-train runs: env steps, wall time and env steps/s per run (from
each run's ``training_cost.json``), the tier, the algorithm and the machine's load while it
ran (these 2-core machines are shared: a load of 5 means each process had well under one
core). Numbers, not pass/fail.

    python bench/training_cost.py docs/results/ppo_fast_seed0 ... [--markdown F] [--json F]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

from hislo_env.evaluation.results import write_json


def row(run: Path) -> dict:
    cost = json.loads((run / "training_cost.json").read_text())
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    loads = [
        v
        for inv in cost["invocations"]
        for v in (inv.get("load_average_1min_start"), inv.get("load_average_1min_end"))
        if v is not None
    ]
    return {
        "run": run.name,
        "algo": cfg["algo"],
        "tier": cfg.get("tier", "full"),
        "n_envs": cfg["n_envs"],
        "init_from": cfg.get("init_from"),
        "randomize": cfg.get("randomize"),
        "preference": cfg.get("preference_time_cost_per_s"),
        "env_steps": cost["env_steps"],
        "wall_min": cost["wall_s"] / 60.0,
        "env_steps_per_s": cost["env_steps_per_s"],
        "load_average": (sum(loads) / len(loads)) if loads else None,
        "note": cost.get("note"),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, nargs="+")
    ap.add_argument("--markdown", type=Path)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    rows = [row(r) for r in args.runs]
    lines = [
        "| run | algorithm | tier | envs | env steps | wall time, min | env steps/s | load average |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        load = "" if r["load_average"] is None else f"{r['load_average']:.1f}"
        lines.append(
            f"| {r['run']} | {r['algo'].upper()} | {r['tier']} | {r['n_envs']} | {r['env_steps']:,} | "
            f"{r['wall_min']:.1f} | {r['env_steps_per_s']:,.0f} | {load} |"
        )
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.markdown:
        args.markdown.write_text(text)
    if args.json:
        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
