"""What a policy loses between the tiers: the same policy's evaluations on the fast tier and
on the full env, paired by seed, and their difference split into the reward's terms.

The reward is the sum of three terms (`hislo_env.envs.contract`: exposure, time, spill), so
the gap in return is exactly the sum of the gaps in the terms; each comes with its standard
error over the seeds (paired: the two evaluations play the same seeds), beside the gaps in
seat VDV (m/s^1.75), loading time (s) and spillage (t) that the terms price.
"""

from __future__ import annotations

import numpy as np

TERMS = ("reward_exposure", "reward_time", "reward_spill")
# (name in the result, the key of an hislo-eval episode that gives it, unit scale); the
# reward's terms are under the episode's "reward_terms"
QUANTITIES = (
    ("return", "total_reward", 1.0),
    *((t, t, 1.0) for t in TERMS),
    ("seat_vdv", "seat_vdv_total", 1.0),
    ("loading_time_s", "cycle_time_s", 1.0),
    ("spilled_t", "spilled_kg", 1e-3),
)


def _value(episode: dict, key: str) -> float:
    return episode["reward_terms"][key] if key in TERMS else episode[key]


def tier_gap(full: dict, fast: dict) -> dict:
    """Full env minus fast tier for one policy: ``full`` and ``fast`` are hislo-eval JSON
    payloads (``episodes`` with ``seed``). Per quantity: both means, the mean paired
    difference and its standard error over the seeds both played."""
    a = {int(e["seed"]): e for e in full["episodes"]}
    b = {int(e["seed"]): e for e in fast["episodes"]}
    seeds = sorted(set(a) & set(b))
    if len(seeds) < 2:
        raise ValueError(f"tier_gap needs >= 2 seeds played on both tiers, got {len(seeds)}")
    out = {"seeds": seeds, "n": len(seeds)}
    for name, key, scale in QUANTITIES:
        x = np.array([_value(a[k], key) for k in seeds], dtype=float) * scale
        y = np.array([_value(b[k], key) for k in seeds], dtype=float) * scale
        d = x - y
        out[name] = {
            "full": float(x.mean()),
            "fast": float(y.mean()),
            "gap": float(d.mean()),
            "gap_se": float(d.std(ddof=1) / np.sqrt(len(d))),
        }
    return out
