"""Validate the settled-lump shortcut against the full-contact model.

The environment absorbs a lump into the dump body's rigid payload (and the pile
columns) once it has settled, and frees its body. The full-contact model keeps every
lump a free body with contacts to the end (``absorb_settled=False``, a pool big enough
for every lump). Both run the same policies and seeds; compared per episode:
seat a_w and VDV (z and total, health factors), the ISO 2631-5 spine dose, the peak
bed force, and the wall time. The material is chaotic (a lump's path depends on every
contact before it), so single episodes differ either way; the comparison is of the
means and spreads over seeds.

    python bench/absorption_validation.py [--seeds 4] [--passes 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from hislo_env.agents import make_policy  # noqa: E402

from hislo_env.envs import GentleDumpEnv  # noqa: E402
from hislo_env.evaluation.episode import run_episode  # noqa: E402

POLICIES = {"impulse": ("impulse", {}), "slow low": ("constant", {"rate_fraction": 0.2, "height_m": 1.5})}
METRICS = ("seat_aw_z", "seat_aw_total", "seat_vdv_z", "seat_vdv_total", "spine_dose", "bed_force_peak_mn", "wall_s")


def one(job: tuple[str, bool, int, int]) -> dict:
    label, absorb, seed, passes = job
    name, params = POLICIES[label]
    n_lumps = 60 if absorb else 110 * passes
    env = GentleDumpEnv(n_passes=passes, absorb_settled=absorb, n_lumps=n_lumps, max_episode_steps=2000)
    ep = run_episode(env, make_policy(name, **params), seed)
    info = ep.final_info
    peak = max(r["bed_force_peak_n"] for r in ep.step_records) / 1e6
    return {
        "policy": label, "absorb": absorb, "seed": seed,
        "seat_aw_z": float(info["seat_aw_mps2"][2]), "seat_aw_total": float(info["seat_aw_mps2"][3]),
        "seat_vdv_z": float(info["seat_vdv"][2]), "seat_vdv_total": float(info["seat_vdv"][3]),
        "spine_dose": float(info["seat_spine_dose_mps2"]), "bed_force_peak_mn": peak, "wall_s": ep.wall_s,
        "spilled_t": info["mass_spilled_kg"] / 1e3,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="write all episodes and the summary to this file")
    args = ap.parse_args()
    jobs = [(label, absorb, seed, args.passes) for label in POLICIES for absorb in (True, False) for seed in range(args.seeds)]
    with mp.get_context("spawn").Pool(args.workers) as pool:
        rows = pool.map(one, jobs)
    summary = []
    print(f"{'policy':10s} {'model':14s} " + " ".join(f"{m:>17s}" for m in METRICS))
    for label in POLICIES:
        for absorb in (True, False):
            sel = [r for r in rows if r["policy"] == label and r["absorb"] == absorb]
            stats = {m: (float(np.mean([r[m] for r in sel])), float(np.std([r[m] for r in sel]))) for m in METRICS}
            summary.append({"policy": label, "absorb": absorb, "mean_std": stats})
            model = "absorbing" if absorb else "full contact"
            print(f"{label:10s} {model:14s} " + " ".join(f"{stats[m][0]:9.3f} ±{stats[m][1]:6.3f}" for m in METRICS))
        a = next(s for s in summary if s["policy"] == label and s["absorb"])["mean_std"]
        f = next(s for s in summary if s["policy"] == label and not s["absorb"])["mean_std"]
        print(f"{label:10s} {'difference':14s} " + " ".join(f"{100 * (a[m][0] / f[m][0] - 1):+16.1f}%" for m in METRICS))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"episodes": rows, "summary": summary}, fh, indent=2)


if __name__ == "__main__":
    main()
