"""One preference-conditioned agent, several time prices: its seat-VDV-against-loading-time
front on the full env, next to the scripted policies' on the same seeds.

The agent (``hislo-train --preference``) is told each price in turn and played on the full
env (`hislo/GentleDump-v2`) on the same seeds; the scripted points are the 9 benchmark
policies of `hislo_env.evaluation.fidelity` on those seeds, read from the full-env rows of
``bench/fidelity_gap.py`` (``docs/results/fidelity_full_rows.jsonl``). Reported per point: the
mean seat VDV and loading time over the seeds; for each set, its Pareto front, the
hypervolume it dominates (both objectives minimised, up to a reference point at 1.05 x the
largest VDV and loading time of all points), and the largest VDV saving against impulse at
+5/+10/+20 % loading time. Numbers and a figure, not pass/fail.

    python bench/preference_front.py --model runs/ppo-fast-pref-seed0/best/best_model.zip \\
        [--prices 0.05 0.15 0.5 1.5 5] [--seeds 1000 ... 1009] [--workers 2] \\
        [--json docs/results/preference_front_seed0.json] [--figure docs/figures/fronts.png]
    python bench/preference_front.py --replot docs/results/preference_front_seed0.json \\
        --oracle docs/results/oracle_v2.json docs/results/oracle_vdv10_v2.json --figure ...  # add the oracle
    python bench/preference_front.py --summarise A.json B.json C.json   # training seeds side by side
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from hislo_env.evaluation.results import provenance, write_json  # noqa: E402

BUDGETS = (0.05, 0.10, 0.20)


def _episode(job):
    model, price, seed = job
    from hislo_env.agents.learned import LearnedPolicy
    from hislo_env.envs import make_gentle_dump
    from hislo_env.evaluation import fidelity

    env = make_gentle_dump({})
    try:
        actor = LearnedPolicy.load(model).with_time_cost(price)
        return fidelity.summary_of(env, actor, seed, f"agent@{price:g}")
    finally:
        env.close()


def pareto(points: list[tuple[float, float, str]]) -> list[tuple[float, float, str]]:
    """The points no other point beats in both VDV and time (lower is better), by time."""
    front = [p for p in points if not any(q[0] <= p[0] and q[1] <= p[1] and q[:2] != p[:2] for q in points)]
    return sorted(front, key=lambda p: p[1])


def hypervolume(front: list[tuple[float, float, str]], ref: tuple[float, float]) -> float:
    """Area (m/s^1.75 x s) dominated by ``front`` up to ``ref`` (VDV, time), both minimised."""
    area, last_vdv = 0.0, ref[0]
    for vdv, t, _ in sorted(front, key=lambda p: p[1]):
        if vdv < last_vdv and t < ref[1]:
            area += (last_vdv - vdv) * (ref[1] - t)
            last_vdv = vdv
    return area


def savings(points, impulse: tuple[float, float]) -> dict[str, float | None]:
    """Largest VDV saving (fraction of impulse's) among points within each time budget."""
    out = {}
    for b in BUDGETS:
        ok = [p for p in points if p[1] <= impulse[1] * (1 + b)]
        out[f"+{round(100 * b)}%"] = 1 - min(p[0] for p in ok) / impulse[0] if ok else None
    return out


def _oracle_point(path: Path, seeds: list[int]) -> tuple[float, float, str]:
    """The mean full-env seat VDV and loading time of an oracle run on these seeds."""
    d = json.loads(path.read_text())
    by_seed = {r["seed"]: r["full"] for r in d["results"] if "full" in r}
    missing = [s for s in seeds if s not in by_seed]
    if missing:
        raise SystemExit(f"{path}: no full-env row for seeds {missing}")
    if d.get("objective") == "vdv":
        label = f"oracle: least VDV within +{100 * d['time_budget_fraction']:.0f} % time"
    else:
        label = "oracle: best return"
    return (
        float(np.mean([by_seed[s]["seat_vdv_total"] for s in seeds])),
        float(np.mean([by_seed[s]["loading_time_s"] for s in seeds])),
        label,
    )


def summarise(paths: list[Path]) -> None:
    """Several agents' fronts (one per training seed) side by side, with their mean and spread."""
    runs = [json.loads(p.read_text()) for p in paths]
    keys = list(runs[0]["agent"]["vdv_saved_vs_impulse"])
    print(
        f"{'model':58s} {'hypervolume':>11s} "
        + " ".join(f"{'saved ' + k:>11s}" for k in keys)
        + "  dominated"
    )
    table = []
    for r in runs:
        saved = [r["agent"]["vdv_saved_vs_impulse"][k] for k in keys]
        table.append([r["agent"]["hypervolume"], *saved])
        cells = " ".join(f"{'-' if v is None else f'{100 * v:.0f} %':>11s}" for v in saved)
        print(
            f"{r['model']:58s} {r['agent']['hypervolume']:11.2f} {cells}  "
            f"{len(r['dominated_agent_points'])} of {len(r['prices'])}"
        )
    arr = np.array([[np.nan if v is None else v for v in row] for row in table], dtype=float)
    mean, std = np.nanmean(arr, axis=0), np.nanstd(arr, axis=0, ddof=1)
    cells = " ".join(f"{100 * m:5.0f} ± {100 * d:2.0f} %" for m, d in zip(mean[1:], std[1:], strict=True))
    print(f"{'mean ± std over the seeds':58s} {mean[0]:6.2f} ± {std[0]:.2f} {cells}")
    print(
        f"{'scripted policies (same seeds)':58s} {runs[0]['scripted']['hypervolume']:11.2f} "
        + " ".join(f"{100 * runs[0]['scripted']['vdv_saved_vs_impulse'][k]:9.0f} %" for k in keys)
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--summarise", type=Path, nargs="+", help="only tabulate these results files")
    ap.add_argument("--model")
    ap.add_argument("--prices", type=float, nargs="+", default=[0.05, 0.15, 0.5, 1.5, 5.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1000, 1010)))
    ap.add_argument("--rows", type=Path, default=Path("docs/results/fidelity_full_rows.jsonl"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--oracle",
        type=Path,
        nargs="*",
        default=[],
        help="hislo-oracle --json files whose full-env rows on these seeds are drawn as the oracle's points",
    )
    ap.add_argument(
        "--replot",
        type=Path,
        help="take the agent's episodes from this earlier --json file instead of playing them again",
    )
    ap.add_argument("--json", type=Path)
    ap.add_argument("--figure", type=Path)
    args = ap.parse_args()
    if args.summarise:
        summarise(args.summarise)
        return
    if args.replot:
        old = json.loads(args.replot.read_text())
        args.model, args.prices, args.seeds, rows = old["model"], old["prices"], old["seeds"], old["rows"]
    elif not args.model:
        ap.error("--model is required (or --summarise, or --replot)")
    else:
        from tqdm import tqdm

        jobs = [(args.model, p, s) for p in args.prices for s in args.seeds]
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(
                tqdm(pool.map(_episode, jobs), total=len(jobs), desc="agent episodes", unit="episode")
            )
    agent = []
    for p in args.prices:
        sel = [r for r in rows if r["policy"] == f"agent@{p:g}"]
        agent.append(
            (
                float(np.mean([r["seat_vdv_total"] for r in sel])),
                float(np.mean([r["loading_time_s"] for r in sel])),
                f"agent, {p:g}/s",
            )
        )
    scripted_rows = [json.loads(x) for x in args.rows.read_text().splitlines() if x.strip()]
    scripted_rows = [r for r in scripted_rows if r["seed"] in set(args.seeds)]
    names = sorted({r["policy"] for r in scripted_rows})
    scripted = []
    for n in names:
        sel = [r for r in scripted_rows if r["policy"] == n]
        if len(sel) != len(args.seeds):
            raise SystemExit(f"{args.rows}: {n} has {len(sel)} of the {len(args.seeds)} seeds")
        scripted.append(
            (
                float(np.mean([r["seat_vdv_total"] for r in sel])),
                float(np.mean([r["loading_time_s"] for r in sel])),
                n,
            )
        )
    impulse = next(p for p in scripted if p[2] == "impulse")
    oracles = [_oracle_point(path, args.seeds) for path in args.oracle]
    everything = agent + scripted + oracles
    ref = (1.05 * max(p[0] for p in everything), 1.05 * max(p[1] for p in everything))
    result = {}
    sets = [("agent", agent), ("scripted", scripted), ("both", agent + scripted)]
    if oracles:
        sets.append(("with the oracle", everything))
    for label, pts in sets:
        front = pareto(pts)
        result[label] = {
            "points": [{"vdv": v, "loading_time_s": t, "label": n} for v, t, n in pts],
            "front": [n for _, _, n in front],
            "hypervolume": hypervolume(front, ref),
            "vdv_saved_vs_impulse": savings(pts, impulse),
        }
    dominated = [a[2] for a in agent if any(s[0] < a[0] and s[1] < a[1] for s in scripted)]
    print(
        f"impulse: VDV {impulse[0]:.3f}, loading time {impulse[1]:.2f} s "
        f"(seeds {args.seeds[0]}..{args.seeds[-1]})"
    )
    for v, t, n in agent:
        print(
            f"  {n:24s} VDV {v:.3f} ({100 * (v / impulse[0] - 1):+.0f} %)  "
            f"time {t:.2f} s ({100 * (t / impulse[1] - 1):+.1f} %)"
        )
    for v, t, n in oracles:
        print(
            f"  {n:24s} VDV {v:.3f} ({100 * (v / impulse[0] - 1):+.0f} %)  "
            f"time {t:.2f} s ({100 * (t / impulse[1] - 1):+.1f} %)"
        )
    for label, _ in sets:
        r = result[label]
        saved = ", ".join(
            f"{k}: {'-' if v is None else f'{100 * v:.0f} %'}" for k, v in r["vdv_saved_vs_impulse"].items()
        )
        print(f"{label:9s} hypervolume {r['hypervolume']:.3f}; VDV saved at {saved}; front: {r['front']}")
    print(f"agent points dominated by a scripted policy: {dominated or 'none'}")
    if args.json:
        write_json(
            args.json,
            {
                "provenance": provenance(),
                "model": args.model,
                "prices": args.prices,
                "seeds": args.seeds,
                "reference_point": ref,
                "impulse": impulse[:2],
                "dominated_agent_points": dominated,
                "oracle_files": [str(p) for p in args.oracle],
                "rows": rows,
                **result,
            },
        )
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 5))
        for pts, style, lab in (
            (scripted, "s", "scripted policies"),
            (agent, "o-", "one agent, told the price"),
        ):
            pts_sorted = sorted(pts, key=lambda p: p[1]) if style == "o-" else pts
            ax.plot([p[1] for p in pts_sorted], [p[0] for p in pts_sorted], style, label=lab)
        for v, t, n in agent:
            ax.annotate(n.split(", ")[1], (t, v), textcoords="offset points", xytext=(4, 4), fontsize=7)
        for k, (v, t, n) in enumerate(oracles):
            ax.plot([t], [v], "*D"[k % 2], color=("C3", "C2")[k % 2], markersize=(13, 9)[k % 2], label=n)
        for v, t, n in scripted:
            ax.annotate(
                n.split(":")[0], (t, v), textcoords="offset points", xytext=(4, -9), fontsize=6, color="C0"
            )
        sf = pareto(scripted)
        ax.step(
            [p[1] for p in sf],
            [p[0] for p in sf],
            where="post",
            color="C0",
            alpha=0.4,
            label="scripted front",
        )
        ax.set_xlabel("loading time, s")
        ax.set_ylabel("seat VDV total (ISO 2631-1, health), m/s$^{1.75}$")
        ax.set_title(
            f"full env, seeds {args.seeds[0]}-{args.seeds[-1]}: the agent at several time prices"
            + (", and the oracle (knows the seed)" if oracles else "")
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.figure, dpi=120)
        print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
