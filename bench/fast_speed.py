"""Fast-tier speed: one env against the full env side by side, and the batched vector
env's throughput over the batch size.

- one env: the same impulse episode (seed 1) on GentleDump-v2 and GentleDumpFast-v2,
  one core: simulated time / wall time (real-time factor) and env steps per second, and
  the ratio of the two real-time factors (goal >= 100);
- batched: ``gymnasium.make_vec("hislo/GentleDumpFast-v2", num_envs=N,
  vectorization_mode="vector_entry_point")`` stepped with uniformly random actions for
  ``--steps`` batch steps at each N, after 100 steps of warm-up (the batch then
  holds episodes in every phase), ``--repeats`` times: the median env steps per second
  (goal >= 10,000 at N >= 256).

The machine is shared and noisy: the ratio is measured in one run; absolute figures differ
by several times between machines.

    python bench/fast_speed.py [--json docs/results/fast_speed.json]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import hislo_env  # noqa: E402
from hislo_env.evaluation import fidelity  # noqa: E402
from hislo_env.evaluation.results import write_json  # noqa: E402


def one_env(env_id: str, seed: int, repeats: int) -> dict:
    env = gym.make(env_id)
    fidelity.summary(env, "impulse", seed)  # warm-up (the fast tier linearises its truck once per process)
    walls, steps = [], 0
    for _ in range(repeats):
        row = fidelity.summary(env, "impulse", seed)
        walls.append(row["wall_s"])
        steps = row["steps"]
    sim_s = (
        float(env.unwrapped.sim.batch.time_s[0])
        if env_id == hislo_env.FAST_ENV_ID
        else float(env.unwrapped.sim.data.time)
    )
    wall = float(np.median(walls))
    return {
        "env": env_id,
        "sim_s": sim_s,
        "wall_s": wall,
        "rtf": sim_s / wall,
        "steps": steps,
        "steps_per_s": steps / wall,
    }


def batched(n: int, batch_steps: int, repeats: int) -> dict:
    venv = gym.make_vec(hislo_env.FAST_ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    # Past the first passes, so that the batch holds episodes in every phase (dumping,
    # between passes, settling, autoreset) as in training.
    for _ in range(100):
        venv.step(rng.uniform(-1, 1, size=(n, 2)).astype(np.float32))
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(batch_steps):
            venv.step(rng.uniform(-1, 1, size=(n, 2)).astype(np.float32))
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    return {
        "num_envs": n,
        "batch_steps": batch_steps,
        "repeats": repeats,
        "wall_s": wall,
        "env_steps_per_s": n * batch_steps / wall,
        "env_steps_per_s_runs": [n * batch_steps / w for w in walls],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 64, 256, 512, 1024])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per batch size (median)")
    ap.add_argument("--full-repeats", type=int, default=3, help="timed full-env episodes (median)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    full = one_env(hislo_env.ENV_ID, args.seed, args.full_repeats)
    fast = one_env(hislo_env.FAST_ENV_ID, args.seed, 9)
    ratio = fast["rtf"] / full["rtf"]
    print(f"{'tier':28s} {'sim s':>7s} {'wall s':>8s} {'RTF':>8s} {'steps/s':>9s}")
    for r in (full, fast):
        print(f"{r['env']:28s} {r['sim_s']:7.1f} {r['wall_s']:8.3f} {r['rtf']:8.1f} {r['steps_per_s']:9.1f}")
    print(f"fast / full real-time factor: {ratio:.0f}x (goal >= 100x)\n")
    curve = []
    print(f"{'num_envs':>8s} {'env steps/s':>12s}")
    for n in args.sizes:
        r = batched(n, args.steps, args.repeats)
        curve.append(r)
        print(f"{n:8d} {r['env_steps_per_s']:12.0f}")
    if args.json:
        write_json(
            args.json,
            {
                "one_env": {"full": full, "fast": fast, "rtf_ratio": ratio},
                "batched": curve,
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
