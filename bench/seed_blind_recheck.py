"""The seed-blind search's top candidates re-checked on fresh seeds: is any of them really
better than ``constant 100 %, 3 m``, or did the search pick the luckiest of 82 noisy
16-seed means (bench/seed_blind_search.py)?

The ``--top`` candidates of the search's rows (by their fit-seed mean return) and
constant are played on ``--seeds`` (200-231 by default: neither the search's fit seeds
100-115 nor the held-out seeds 1000-1019) in one run on the full env. Each candidate's
return is compared with constant's seed by seed (the same seed draws the same passes'
lumps for both, so the paired difference has less scatter than either mean), with its
standard error; a candidate is "better" only if the difference is more than twice its
standard error.

    python bench/seed_blind_recheck.py --rows docs/results/seed_blind_search_rows.jsonl \\
        --json docs/results/seed_blind_recheck.json --txt docs/results/seed_blind_recheck.txt
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import seed_blind_search as sbs  # noqa: E402


def paired(returns: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of ``returns - reference`` over seeds."""
    d = np.asarray(returns) - np.asarray(reference)
    return float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=Path, required=True, help="the search's rows (bench/seed_blind_search.py)")
    ap.add_argument("--top", type=int, default=5)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(200, 232)))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--txt", type=Path, default=None)
    args = ap.parse_args(argv)
    import gymnasium as gym
    import mujoco

    import hislo_env
    from hislo_env.evaluation.oracle import Schedule
    from hislo_env.evaluation.results import write_json

    rows = [r for r in sbs._load_rows(args.rows) if r.get("phase") == "search" and r.get("label") is None]
    if not rows:
        ap.error(f"no search candidates in {args.rows}")
    fit = set(rows[0]["seeds"])
    if fit & set(args.seeds):
        ap.error("the re-check seeds must not be the search's fit seeds")
    top = sorted(rows, key=lambda r: -r["mean_return"])[: args.top]
    env = gym.make(hislo_env.ENV_ID)
    limits, n_passes = env.unwrapped.action_limits, env.unwrapped.cfg.n_passes
    env.close()
    cands = [{"label": sbs.CONSTANT_LABEL, "u": sbs.constant_u(limits, n_passes).tolist()}] + [
        {"label": f"search #{i + 1} (fit {r['mean_return']:.3f}, gen {r['generation']})", "u": r["u"]}
        for i, r in enumerate(top)
    ]
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers, initializer=sbs._init_worker) as pool:
        out = sbs.Runner(pool, n_passes, None, None).run(cands, list(args.seeds), "re-check")
    wall = time.perf_counter() - t0
    ref = np.array([p["return"] for p in out[0]["per_seed"]])
    lines = [
        f"re-check on {len(args.seeds)} fresh seeds {args.seeds[0]}-{args.seeds[-1]} of {hislo_env.ENV_ID} "
        f"(the search's fit seeds {min(fit)}-{max(fit)}); {wall:.0f} s on {args.workers} workers",
        f"{'policy':40s} {'return':>8s} {'vs constant':>18s} {'seat VDV':>9s} {'time s':>7s} {'spill t':>7s}",
    ]
    results = []
    for c, r in zip(cands, out, strict=True):
        rr = np.array([p["return"] for p in r["per_seed"]])
        d, se = paired(rr, ref)
        res = {
            "label": c["label"],
            "u": r["u"],
            "schedule": Schedule(np.array(r["u"]), n_passes).describe(limits),
            "mean_return": r["mean_return"],
            "vs_constant": d,
            "vs_constant_se": se,
            "mean_seat_vdv_total": r["mean_seat_vdv_total"],
            "mean_loading_time_s": r["mean_loading_time_s"],
            "mean_spilled_kg": r["mean_spilled_kg"],
            "returns": rr.tolist(),
        }
        results.append(res)
        diff = "" if c is cands[0] else f"{d:+.3f} ± {se:.3f}"
        lines.append(
            f"{c['label']:40s} {r['mean_return']:8.3f} {diff:>18s} {r['mean_seat_vdv_total']:9.3f} "
            f"{r['mean_loading_time_s']:7.1f} {r['mean_spilled_kg'] / 1000:7.2f}"
        )
    better = [r["label"] for r in results[1:] if r["vs_constant"] > 2 * r["vs_constant_se"]]
    lines.append(f"better than constant by more than 2 s.e.: {', '.join(better) if better else 'none'}")
    lines.append(f"MuJoCo {mujoco.__version__}")
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.txt:
        args.txt.write_text(text)
    if args.json:
        write_json(
            args.json,
            {
                "env_id": hislo_env.ENV_ID,
                "seeds": list(args.seeds),
                "fit_seeds": sorted(fit),
                "rows": str(args.rows),
                "policies": results,
                "better_than_constant": better,
                "wall_s": wall,
                "workers": args.workers,
                "command": " ".join(["python", "bench/seed_blind_recheck.py", *(argv or sys.argv[1:])]),
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
