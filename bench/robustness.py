"""Robustness run: many episodes with random actions and random seeds.

For every episode and step it checks: no exception, no MuJoCo warning (instability,
contact buffer, ...), no NaN or infinity in observation, reward and the numeric info,
the observation inside its space, and the mass ledger (dipper + airborne + body +
spilled = dug, to 1e-9 relative). Prints the counts, also per config: the episodes are
spread over the grounds (frozen, medium, soft) and 1-3 passes by seed (`config_of`).

    python bench/robustness.py [--episodes 300] [--workers 2] [--json out.json] [--rows rows.jsonl]
    python bench/robustness.py --from-rows rows.jsonl --json out.json   # summarise (also several runs' rows)
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
import traceback

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from hislo_env.evaluation.results import write_json  # noqa: E402

GROUNDS = ("frozen", "medium", "soft")


def config_of(seed: int) -> dict:
    """The configs are spread over the seeds: ground seed % 3, 1-3 passes (seed // 3) % 3."""
    return {"ground": GROUNDS[seed % 3], "n_passes": 1 + (seed // 3) % 3}


def check_episode(
    seed: int, max_steps: int = 1000, n_passes: int | None = None, config: dict | None = None
) -> dict:
    """One random-action episode; returns the counts of every kind of problem."""
    from hislo_env.envs import GentleDumpEnv
    from hislo_env.evaluation.rollout import RandomActor, Step, rollout

    config = dict(config or {})
    if n_passes is not None:
        config["n_passes"] = n_passes
    out = {
        "seed": seed,
        "config": config,
        "steps": 0,
        "exception": None,
        "mujoco_warnings": 0,
        "non_finite": 0,
        "outside_space": 0,
        "mass_errors": 0,
        "pool_waits": 0,
        "terminated": False,
    }

    def check(step: Step) -> None:
        obs, reward, info = step.next_obs, step.reward, step.next_info
        out["steps"] += 1
        numeric = [v for v in info.values() if isinstance(v, (int, float, np.ndarray))]
        if not (
            np.all(np.isfinite(obs))
            and np.isfinite(reward)
            and all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in numeric)
        ):
            out["non_finite"] += 1
        if obs not in env.observation_space:
            out["outside_space"] += 1
        parts = (
            info["mass_dipper_kg"] + info["mass_airborne_kg"] + info["mass_body_kg"] + info["mass_spilled_kg"]
        )
        if abs(parts - info["mass_dug_kg"]) > 1e-9 * info["mass_dug_kg"]:
            out["mass_errors"] += 1
        # Physics steps a due lump waited for a free place in the door or a pool body.
        out["pool_waits"] += int(info["pool_waits"])

    try:
        env = GentleDumpEnv(config)
        r = rollout(env, RandomActor(seed + 10_000), seed, on_step=check, max_steps=max_steps)
        out["terminated"] = r.terminated
        out["mujoco_warnings"] = int(sum(w.number for w in env.unwrapped.sim.data.warning))
    except Exception:  # noqa: BLE001 - the run counts and reports every failure
        out["exception"] = traceback.format_exc(limit=3)
    return out


def _job(job: tuple[int, dict]) -> dict:
    seed, config = job
    return check_episode(seed, config=config)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--json", help="write per-episode results to this file")
    ap.add_argument(
        "--default-config",
        action="store_true",
        help="every episode on the default config (else spread, config_of)",
    )
    ap.add_argument(
        "--rows", help="append each finished episode to this JSON-lines file (an interrupted run keeps them)"
    )
    ap.add_argument("--from-rows", help="summarise a --rows file instead of running")
    args = ap.parse_args()
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    t0 = time.time()
    rows = []
    if args.from_rows:
        by_seed = {}
        for line in open(args.from_rows):
            if line.strip():
                row = json.loads(line)
                by_seed.setdefault(row["seed"], row)  # a seed run twice (split runs overlapping) counts once
        rows = [by_seed[k] for k in sorted(by_seed)]
    else:
        jobs = [(s, {} if args.default_config else config_of(s)) for s in seeds]
        with mp.get_context("spawn").Pool(args.workers) as pool:
            for i, row in enumerate(pool.imap_unordered(_job, jobs), 1):
                rows.append(row)
                if args.rows:
                    with open(args.rows, "a") as fh:
                        fh.write(json.dumps(row) + "\n")
                if i % 25 == 0 or i == len(seeds):
                    print(f"{i}/{len(seeds)} episodes, {time.time() - t0:.0f} s", flush=True)
    totals = {
        k: sum(r[k] for r in rows)
        for k in ("steps", "mujoco_warnings", "non_finite", "outside_space", "mass_errors", "pool_waits")
    }
    totals["episodes"] = len(rows)
    totals["exceptions"] = sum(r["exception"] is not None for r in rows)
    totals["terminated"] = sum(r["terminated"] for r in rows)
    by_config: dict[str, int] = {}
    for r in rows:
        key = ", ".join(f"{k}={v}" for k, v in sorted(r.get("config", {}).items())) or "default"
        by_config[key] = by_config.get(key, 0) + 1
    totals["episodes_by_config"] = by_config
    print(json.dumps(totals, indent=2))
    for r in rows:
        if r["exception"]:
            print(f"seed {r['seed']}:\n{r['exception']}")
    if args.json:
        write_json(args.json, {"totals": totals, "episodes": rows})


if __name__ == "__main__":
    main()
