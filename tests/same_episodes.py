"""Before and after a change that must not change the physics, on this machine: record
fixed-seed episodes bit for bit, then compare two recordings.

    git stash; python tests/same_episodes.py record /tmp/before.pkl; git stash pop
    python tests/same_episodes.py record /tmp/after.pkl
    python tests/same_episodes.py compare /tmp/before.pkl /tmp/after.pkl   # exit 1 if any differs

The golden fixtures (tests/golden.py) do this across commits, but only on the kinds of CPU
they hold a record for (the lumps' contacts amplify the rounding of other vector instructions);
this does it on any machine, for the cases below: every observation, reward and numeric info
value of every step and the scene's qpos, qvel, sensor data and time after it. The cases
cover both passes, the scripted families, a random policy, domain randomisation and
conditions with material already in the truck.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time

import gymnasium as gym
import numpy as np

import hislo_env
from hislo_env.agents.scripted import make_policy

# (policy, seed, env config, policy parameters, reset options)
CASES = [
    ("impulse", 1, {}, {}, None),
    ("constant", 2, {}, {"rate_fraction": 0.2, "height_m": 1.8}, None),
    ("lower-then-release", 3, {"n_passes": 1}, {"height_m": 2.5, "rate_fraction": 0.5}, None),
    ("feathered", 4, {}, {"height_m": 2.0, "start_fraction": 0.1, "end_fraction": 1.0}, None),
    ("random", 5, {}, {}, None),
    ("random", 6, {"randomize": "default"}, {}, None),
    (
        "constant",
        7,
        {"n_passes": 1},
        {"rate_fraction": 1.0, "height_m": 3.0},
        {"conditions": {"ground": "soft", "initial_payload_kg": 40e3}},
    ),
]


def _numeric(info: dict) -> list:
    out = []
    for key in sorted(info):
        if isinstance(info[key], str):
            continue
        try:
            out.append((key, np.asarray(info[key], dtype=float).ravel().copy()))
        except (TypeError, ValueError):
            pass
    return out


def episode(policy: str, seed: int, config: dict, params: dict, options: dict | None) -> list:
    env = gym.make(hislo_env.ENV_ID, **config)
    pol = make_policy(policy, **params) if policy != "random" else None
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed, options=options)
    trace, done = [obs.copy(), _numeric(info)], False
    while not done:
        a = pol.act(obs, env.unwrapped.action_limits) if pol else rng.uniform(-1, 1, 2).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(a)
        done = terminated or truncated
        d = env.unwrapped.sim.data
        trace += [
            obs.copy(),
            reward,
            _numeric(info),
            d.qpos.copy(),
            d.qvel.copy(),
            d.sensordata.copy(),
            d.time,
        ]
    env.close()
    return trace


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)):
        return (
            isinstance(b, type(a))
            and len(a) == len(b)
            and all(_same(x, y) for x, y in zip(a, b, strict=True))
        )
    if isinstance(a, str):
        return a == b
    return np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="play the cases and write them to FILE")
    rec.add_argument("file")
    cmp = sub.add_parser("compare", help="compare two recordings bit for bit")
    cmp.add_argument("before")
    cmp.add_argument("after")
    args = ap.parse_args(argv)
    if args.command == "record":
        t0 = time.perf_counter()
        out = {repr(case): episode(*case) for case in CASES}
        with open(args.file, "wb") as f:
            pickle.dump({"hislo_env": hislo_env.__version__, "episodes": out}, f)
        print(f"recorded {len(out)} episodes in {time.perf_counter() - t0:.1f} s -> {args.file}")
        return 0
    with open(args.before, "rb") as f:
        before = pickle.load(f)["episodes"]
    with open(args.after, "rb") as f:
        after = pickle.load(f)["episodes"]
    ok = before.keys() == after.keys()
    for key in before:
        a, b = before[key], after.get(key)
        same = b is not None and _same(a, b)
        ok &= same
        where = ""
        if not same and b is not None:
            first = next(
                (i for i, (x, y) in enumerate(zip(a, b, strict=False)) if not _same(x, y)),
                min(len(a), len(b)),
            )
            where = f" (first difference at item {first} of {len(a)})"
        print(f"{'same' if same else 'DIFFERENT':9s} {key}{where}")
    print("all episodes bit for bit the same" if ok else "the episodes differ")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
