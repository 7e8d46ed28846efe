"""Training throughput on the fast tier: SB3 PPO (default hyperparameters, VecNormalize)
on `hislo_env.agents.fast_vec.FastVecEnv` for a fixed number of steps, one core. Reports
steps/s and the mean return of the last 100 episodes (a smoke run, not a trained agent).

    python bench/fast_training_smoke.py [--envs 32] [--steps 60000]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main(argv=None) -> int:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from hislo_env.agents.fast_vec import FastVecEnv

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", type=int, default=32)
    ap.add_argument("--steps", type=int, default=60_000)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    venv = VecNormalize(VecMonitor(FastVecEnv(args.envs)), norm_obs=True, norm_reward=True)
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=1024, verbose=0, seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(args.steps)
    wall = time.perf_counter() - t0
    returns = [ep["r"] for ep in model.ep_info_buffer]
    print(
        f"PPO on FastVecEnv({args.envs}): {args.steps} steps in {wall:.0f} s = "
        f"{args.steps / wall:.0f} steps/s; "
        f"last {len(returns)} episodes: mean return {np.mean(returns):.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
