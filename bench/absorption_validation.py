"""Validate the settled-lump shortcut against the full-contact model.

The environment absorbs a lump into the dump body's rigid payload (and the pile
columns) once it has settled, and frees its body. The full-contact model keeps every
lump a free body with contacts to the end (``absorb_settled=False``, a pool big enough
for every lump). Both run the same policies and seeds; compared per episode:
seat a_w and VDV (z and total, health factors), the ISO 2631-5 spine dose, the peak
bed force, and the wall time. A third variant steps the quiet truck between passes
instead of fast-forwarding it (that shortcut should change nothing). The material is
chaotic (a lump's path depends on every contact before it), so single episodes differ
either way; the comparison is of the means and spreads over seeds.

    python bench/absorption_validation.py [--seeds 4] [--passes 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from hislo_env.agents import make_policy  # noqa: E402
from hislo_env.envs import SEAT_TOTAL, make_gentle_dump  # noqa: E402
from hislo_env.evaluation.episode import run_episode  # noqa: E402
from hislo_env.evaluation.results import write_json  # noqa: E402

POLICIES = {"impulse": ("impulse", {}), "slow low": ("constant", {"rate_fraction": 0.2, "height_m": 1.8})}
METRICS = (
    "seat_aw_z",
    "seat_aw_total",
    "seat_vdv_z",
    "seat_vdv_total",
    "spine_dose",
    "bed_force_peak_mn",
    "wall_s",
)


MODELS = ("absorbing", "full contact", "no fast-forward")


def one(job: tuple[str, str, int, int]) -> dict:
    label, model, seed, passes = job
    name, params = POLICIES[label]
    absorb = model != "full contact"
    n_lumps = 60 if absorb else 110 * passes
    env = make_gentle_dump(
        {"n_passes": passes, "absorb_settled": absorb, "n_lumps": n_lumps, "max_episode_steps": 2000}
    )
    if model == "no fast-forward":
        # Step the quiet truck between passes instead of skipping to the next arrival.
        env.unwrapped.sim._quiet = lambda vib: False
    ep = run_episode(env, make_policy(name, **params), seed)
    info = ep.final_info
    peak = max(r["bed_force_peak_n"] for r in ep.step_records) / 1e6
    return {
        "policy": label,
        "model": model,
        "seed": seed,
        "seat_aw_z": float(info["seat_aw_mps2"][2]),
        "seat_aw_total": float(info["seat_aw_mps2"][SEAT_TOTAL]),
        "seat_vdv_z": float(info["seat_vdv"][2]),
        "seat_vdv_total": float(info["seat_vdv"][SEAT_TOTAL]),
        "spine_dose": float(info["seat_spine_dose_mps2"]),
        "bed_force_peak_mn": peak,
        "wall_s": ep.wall_s,
        "spilled_t": info["mass_spilled_kg"] / 1e3,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="write all episodes and the summary to this file")
    ap.add_argument("--rows", help="also append each finished episode to this JSON-lines file")
    ap.add_argument("--from-rows", help="summarise the episodes of a --rows file instead of running any")
    ap.add_argument("--policies", nargs="+", default=list(POLICIES), choices=list(POLICIES), metavar="POLICY")
    ap.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS), metavar="MODEL")
    args = ap.parse_args()
    jobs = [
        (label, model, seed, args.passes)
        for label in args.policies
        for model in args.models
        for seed in range(args.first_seed, args.first_seed + args.seeds)
    ]
    rows = []
    if args.from_rows:
        rows = [json.loads(line) for line in open(args.from_rows) if line.strip()]
        jobs = []
    with mp.get_context("spawn").Pool(args.workers) as pool:
        # Episodes as they finish (a full-contact two-pass episode takes minutes).
        for row in tqdm(pool.imap_unordered(one, jobs), total=len(jobs), unit="episode", file=sys.stderr):
            tqdm.write(
                f"{row['policy']:10s} {row['model']:16s} seed {row['seed']}: "
                f"seat VDV {row['seat_vdv_total']:.3f}, a_w {row['seat_aw_total']:.3f}, peak "
                f"{row['bed_force_peak_mn']:.2f} MN, {row['wall_s']:.0f} s",
                file=sys.stderr,
            )
            rows.append(row)
            if args.rows:
                with open(
                    args.rows, "a"
                ) as fh:  # each episode as it ends: an interrupted run keeps what it did
                    fh.write(json.dumps(row) + "\n")
    rows.sort(key=lambda r: (list(POLICIES).index(r["policy"]), MODELS.index(r["model"]), r["seed"]))
    summary, paired = [], []
    print(f"{'policy':10s} {'model':16s} " + " ".join(f"{m:>17s}" for m in METRICS))
    for label in args.policies:
        for model in args.models:
            sel = [r for r in rows if r["policy"] == label and r["model"] == model]
            stats = {
                m: (
                    float(np.mean([r[m] for r in sel])),
                    float(np.std([r[m] for r in sel], ddof=1)) if len(sel) > 1 else 0.0,
                )
                for m in METRICS
            }
            summary.append({"policy": label, "model": model, "mean_std": stats})
            print(
                f"{label:10s} {model:16s} "
                + " ".join(f"{stats[m][0]:9.3f} ±{stats[m][1]:6.3f}" for m in METRICS)
            )
        if "full contact" not in args.models:
            continue
        full = {r["seed"]: r for r in rows if r["policy"] == label and r["model"] == "full contact"}
        for model in (m for m in args.models if m != "full contact"):
            mine = {r["seed"]: r for r in rows if r["policy"] == label and r["model"] == model}
            # Seed by seed (the same seeds, so the same passes and spots): the bias of the shortcut.
            both = sorted(set(mine) & set(full))
            ratios = {m: [mine[k][m] / full[k][m] - 1 for k in both] for m in METRICS}
            paired.append(
                {"policy": label, "model": model, "vs": "full contact", "per_seed_relative": ratios}
            )
            print(
                f"{label:10s} {model[:9] + '/full':16s} "
                + " ".join(f"{100 * np.mean(ratios[m]):+16.1f}%" for m in METRICS)
            )
            print(
                f"{'':10s} {'  per-seed range':16s} "
                + " ".join(
                    f"{f'[{100 * min(ratios[m]):+.0f}, {100 * max(ratios[m]):+.0f}] %':>17s}" for m in METRICS
                )
            )
            # The standard error of the mean bias: the episodes are chaotic, so this is what the
            # seeds can resolve.
            sem = {
                m: float(np.std(ratios[m], ddof=1) / np.sqrt(len(ratios[m])))
                if len(ratios[m]) > 1
                else float("nan")
                for m in METRICS
            }
            paired[-1]["standard_error"] = sem
            print(
                f"{'':10s} {'  standard error':16s} "
                + " ".join(f"{f'±{100 * sem[m]:.1f} %':>17s}" for m in METRICS)
            )
    if {"absorbing", "no fast-forward"} <= set(args.models):
        for label in args.policies:
            # Fast-forward is exact by construction: same seeds, the episodes should agree.
            ff = [r for r in rows if r["policy"] == label and r["model"] == "absorbing"]
            nf = [r for r in rows if r["policy"] == label and r["model"] == "no fast-forward"]
            worst = max(
                abs(a["seat_vdv_total"] / b["seat_vdv_total"] - 1) for a, b in zip(ff, nf, strict=True)
            )
            print(
                f"{label:10s} fast-forward vs stepping, same seeds: "
                f"largest seat VDV difference {100 * worst:.2e} %"
            )
    if args.json:
        write_json(args.json, {"episodes": rows, "summary": summary, "paired": paired})


if __name__ == "__main__":
    main()
