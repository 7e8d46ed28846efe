"""A policy on held-out operating conditions: named condition sets (``configs/conditions/``)
or sets drawn from a randomisation spec with their own seeds, each played on the same
episode seeds; seat VDV, loading time, return and spillage per set and over all of them
(what ``bench/robustness_conditions.py`` prints and writes)."""

from __future__ import annotations

import sys
import time

import numpy as np

from hislo_env.config import conditions as conditions_lib
from hislo_env.config.schema import Conditions, RandomizationSpec
from hislo_env.evaluation.policy_eval import mean_std

SCHEMA_VERSION = 1
# Per-episode measures reported for each condition set (keys of `episode_metrics`).
MEASURES = (
    "seat_vdv_total",
    "cycle_time_s",
    "total_reward",
    "spilled_kg",
    "seat_aw_total_mps2",
    "bed_force_peak_n",
)


def drawn_sets(spec: RandomizationSpec, n: int, first_seed: int) -> dict[str, Conditions]:
    """``n`` condition sets drawn from ``spec``, set k with the generator of seed
    ``first_seed + k`` (the draw an env with that spec makes at ``reset(seed=first_seed +
    k)``): choose seeds outside those the policy was trained on."""
    return {
        f"drawn_{first_seed + k}": conditions_lib.draw(spec, np.random.default_rng(first_seed + k))
        for k in range(n)
    }


def evaluate_conditions(
    actor,
    policy_label: str,
    sets: dict[str, Conditions],
    seeds: list[int],
    overrides: dict | None = None,
    tier: str = "full",
    shift_hours: float = 8.0,
    progress: bool = True,
) -> dict:
    """Play ``actor`` on every seed under every condition set (``reset(options=
    {"conditions": ...})``); every set is resolved and checked before the first episode."""
    from tqdm import tqdm

    from hislo_env.envs import make_gentle_dump
    from hislo_env.envs.gentle_dump_fast import check_fast_conditions, make_gentle_dump_fast
    from hislo_env.evaluation.episode import run_episode
    from hislo_env.evaluation.metrics import episode_metrics

    if tier not in ("full", "fast"):
        raise ValueError(f"tier must be 'full' or 'fast', got {tier!r}")
    if not sets or not seeds:
        raise ValueError("need at least one condition set and one seed")
    env = (make_gentle_dump if tier == "full" else make_gentle_dump_fast)(overrides, record=True)
    cfg = env.unwrapped.cfg
    resolved = {name: conditions_lib.resolve(cond, cfg) for name, cond in sets.items()}
    if tier == "fast":
        for cond in resolved.values():
            check_fast_conditions(cond, cfg)
    fs, pass_kg = env.unwrapped.sample_rate_hz, env.unwrapped.pass_mass_kg
    rows = []
    bar = tqdm(
        total=len(resolved) * len(seeds),
        desc=policy_label,
        unit="episode",
        disable=not progress,
        file=sys.stderr,
    )
    for name, cond in resolved.items():
        for seed in seeds:
            t0 = time.perf_counter()
            ep = run_episode(env, actor, seed, options={"conditions": cond})
            m = episode_metrics(ep, fs, pass_kg, shift_hours)
            rows.append(
                {
                    "set": name,
                    "seed": seed,
                    **{k: float(m[k]) for k in MEASURES},
                    "terminated": bool(ep.terminated),
                    "wall_s": time.perf_counter() - t0,
                }
            )
            bar.update()
    bar.close()
    env.close()
    by_set = {name: summarise([r for r in rows if r["set"] == name]) for name in resolved}
    return {
        "schema_version": SCHEMA_VERSION,
        "policy": {"name": policy_label, "params": getattr(actor, "params", lambda: {})()},
        "env": "hislo/GentleDump-v2" if tier == "full" else "hislo/GentleDumpFast-v2",
        "config": cfg.model_dump(),
        "seeds": list(seeds),
        "conditions": {name: cond.model_dump() for name, cond in resolved.items()},
        "episodes": rows,
        "by_set": by_set,
        "overall": summarise(rows),
    }


def summarise(rows: list[dict]) -> dict:
    """Mean, standard deviation and count of each measure over ``rows``."""
    return {k: mean_std([r[k] for r in rows]) for k in MEASURES}
