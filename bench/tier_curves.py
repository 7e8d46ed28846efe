"""Learning curves on both tiers: every checkpoint of fast-tier training runs played on the
same held-out seeds of the fast tier (hislo/GentleDumpFast-v2) and of the full env
(hislo/GentleDump-v2), with impulse on those seeds as the line to beat. It shows what the
training's own curve (fast tier, its model-selection seeds) does not: whether what the
agent learns on the reduced-order tier carries over to the MuJoCo contact model.

    python bench/tier_curves.py --runs runs/ppo-fast-seed0 runs/sac-fast-seed0 ... \\
        [--seeds 1000 ... 1004] [--workers 2] --json docs/results/tier_curves.json \\
        --figure docs/figures/learning_curves_tiers.png

Numbers and a figure, not pass/fail.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from hislo_env.evaluation.results import provenance, write_json  # noqa: E402


def checkpoints(run: Path) -> list[tuple[int, Path]]:
    """(env steps, model) of a run's kept checkpoints and its final model, by steps."""
    out = []
    for p in sorted((run / "checkpoints").glob("*_steps.zip")):
        m = re.search(r"_(\d+)_steps\.zip$", p.name)
        if m and "vecnormalize" not in p.name:
            out.append((int(m.group(1)), p))
    final = run / "final" / "model.zip"
    if final.is_file():
        steps = json.loads((run / "final" / "model.json").read_text())["timestep"]
        if all(s != steps for s, _ in out):
            out.append((int(steps), final))
    return sorted(out)


def _full_episode(job):
    """One full-env episode of a model file or of a scripted policy spec (``impulse``)."""
    policy, seed = job
    from hislo_env.agents.learned import LearnedPolicy
    from hislo_env.envs import make_gentle_dump
    from hislo_env.evaluation import fidelity

    env = make_gentle_dump({})
    try:
        if policy.endswith(".zip"):
            return fidelity.summary_of(env, LearnedPolicy.load(policy), seed, policy)
        return fidelity.summary(env, policy, seed)
    finally:
        env.close()


def main(argv=None) -> int:
    from hislo_env.agents.learned import LearnedPolicy
    from hislo_env.evaluation import fidelity

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, nargs="+", required=True)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1000, 1005)))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--figure", type=Path)
    args = ap.parse_args(argv)
    from tqdm import tqdm

    points = {str(run): checkpoints(run) for run in args.runs}
    for run, pts in points.items():
        if not pts:
            ap.error(f"{run}: no checkpoints (checkpoints/*_steps.zip) and no final model")
    jobs = [(str(m), s) for pts in points.values() for _, m in pts for s in args.seeds]
    with ProcessPoolExecutor(args.workers) as pool:
        full_rows = list(
            tqdm(pool.map(_full_episode, jobs), total=len(jobs), desc="full-env episodes", unit="episode")
        )
        impulse_full = list(pool.map(_full_episode, [("impulse", s) for s in args.seeds]))
    full = {}
    for (model, seed), row in zip(jobs, full_rows, strict=True):
        full.setdefault(model, {})[seed] = row
    impulse_fast = fidelity.run_fast_batch(["impulse"], args.seeds)
    curves = []
    for run, pts in points.items():
        actors = [LearnedPolicy.load(m) for _, m in pts for _ in args.seeds]
        fast_rows = fidelity.run_actors_fast(actors, [s for _ in pts for s in args.seeds])
        for k, (steps, model) in enumerate(pts):
            fr = fast_rows[k * len(args.seeds) : (k + 1) * len(args.seeds)]
            ur = [full[str(model)][s] for s in args.seeds]
            curves.append(
                {
                    "run": run,
                    "steps": steps,
                    "model": str(model),
                    **{
                        f"{tier}_{key}": float(np.mean([r[key] for r in rows]))
                        for tier, rows in (("fast", fr), ("full", ur))
                        for key in ("return", "seat_vdv_total", "loading_time_s")
                    },
                }
            )
    imp = {
        f"{tier}_{key}": float(np.mean([r[key] for r in rows]))
        for tier, rows in (("fast", impulse_fast), ("full", impulse_full))
        for key in ("return", "seat_vdv_total", "loading_time_s")
    }
    print(
        f"impulse on seeds {args.seeds}: return "
        f"{imp['fast_return']:.3f} (fast), {imp['full_return']:.3f} (full)"
    )
    print(f"{'run':32s} {'steps':>9s} {'fast R':>8s} {'full R':>8s} {'full VDV':>8s} {'full T':>7s}")
    for c in curves:
        print(
            f"{Path(c['run']).name:32s} {c['steps']:9d} {c['fast_return']:8.3f} {c['full_return']:8.3f} "
            f"{c['full_seat_vdv_total']:8.3f} {c['full_loading_time_s']:7.2f}"
        )
    if args.json:
        write_json(
            args.json,
            {"provenance": provenance(), "seeds": args.seeds, "impulse": imp, "curves": curves},
        )
        print(f"wrote {args.json}")
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
        for ax, tier in zip(axes, ("fast", "full"), strict=True):
            for i, run in enumerate(points):
                cs = [c for c in curves if c["run"] == run]
                ax.plot(
                    [c["steps"] for c in cs],
                    [c[f"{tier}_return"] for c in cs],
                    "o-",
                    color=f"C{i}",
                    label=Path(run).name,
                )
            ax.axhline(imp[f"{tier}_return"], color="k", ls="--", lw=1, label="impulse")
            ax.set_title(
                ("fast tier (GentleDumpFast-v2)" if tier == "fast" else "full env (GentleDump-v2)")
                + f", seeds {args.seeds[0]}-{args.seeds[-1]}"
            )
            ax.set_xlabel("training env steps (fast tier)")
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("mean episode return")
        axes[1].legend(fontsize=7, loc="lower right")
        fig.tight_layout()
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.figure, dpi=120)
        print(f"figure: {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
