"""`hislo-rllib`: RLlib PPO on GentleDump through Ray, on this machine or on a cluster.

    hislo-rllib --iterations 20                       # local Ray, 2 env runners
    hislo-rllib --address auto --env-runners 32       # on a running Ray cluster

The env is registered with ``tune.register_env`` under ``ENV_NAME``; its creator takes
RLlib's env config dict (the keys of configs/env/gentle_dump.yaml) and builds
``GentleDumpEnv`` inside each env runner, so workers only need ``hislo_env``
installed. On a cluster: install ``hislo_env[distributed]`` (same versions) on every
node, start the head (``ray start --head``) and the workers
(``ray start --address HEAD:6379``), and run this command on the head with
``--address auto``; ``--env-runners`` sets how many env-runner actors (one CPU each)
collect samples in parallel. Checkpoints go to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

ENV_NAME = "hislo_gentle_dump"


def env_creator(env_config: dict[str, Any] | None = None):
    """The env with its configured TimeLimit. RLlib passes an EnvContext (a dict with
    worker_index etc. as attributes): only its items are env settings."""
    from hislo_env.evaluation.episode import make_env

    return make_env(dict(env_config or {}))


def build_config(env_config: dict[str, Any] | None = None, env_runners: int = 2, train_batch: int = 2000,
                 minibatch: int = 250, epochs: int = 10, lr: float = 3e-4, gamma: float = 0.99, seed: int = 0):  # fmt: skip
    """The PPO configuration (RLlib's new API stack)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    register_env(ENV_NAME, env_creator)
    return (
        PPOConfig()
        .environment(ENV_NAME, env_config=dict(env_config or {}))
        .framework("torch")
        .env_runners(num_env_runners=env_runners, num_envs_per_env_runner=1, num_cpus_per_env_runner=1,
                     rollout_fragment_length="auto", sample_timeout_s=600.0)  # fmt: skip
        .learners(num_learners=0)
        .training(train_batch_size_per_learner=train_batch, minibatch_size=minibatch, num_epochs=epochs, lr=lr, gamma=gamma,
                  lambda_=0.95, clip_param=0.2, vf_clip_param=100.0)  # fmt: skip
        .rl_module(model_config={"fcnet_hiddens": [64, 64], "fcnet_activation": "tanh"})
        .debugging(seed=seed)
    )


def _metric(result: dict, *keys: str) -> float | None:
    node: Any = result
    for key in keys:
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return float(node) if node is not None else None


def train(iterations: int, out: Path, address: str | None = None, **kwargs: Any) -> list[dict[str, Any]]:
    import ray

    ray.init(address=address, ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)
    algo = build_config(**kwargs).build_algo()
    history = []
    try:
        for it in range(1, iterations + 1):
            t0 = time.perf_counter()
            result = algo.train()
            row = {
                "iteration": it,
                "env_steps": _metric(result, "num_env_steps_sampled_lifetime"),
                "episode_return_mean": _metric(result, "env_runners", "episode_return_mean"),
                "episode_len_mean": _metric(result, "env_runners", "episode_len_mean"),
                "wall_s": time.perf_counter() - t0,
            }
            history.append(row)
            print(json.dumps(row), flush=True)
        out.mkdir(parents=True, exist_ok=True)
        checkpoint = algo.save(str(out.resolve()))
        print(f"checkpoint: {getattr(checkpoint, 'checkpoint', checkpoint)}")
    finally:
        algo.stop()
    return history


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-rllib", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--env-runners", type=int, default=2)
    ap.add_argument("--train-batch", type=int, default=2000, help="env steps per PPO iteration")
    ap.add_argument("--minibatch", type=int, default=250)
    ap.add_argument("--epochs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--address", help="Ray cluster address ('auto' on a cluster node); default: a local instance")
    ap.add_argument("--env-config", default="{}", help="JSON dict of GentleDump settings (e.g. '{\"n_passes\": 1}')")
    ap.add_argument("--out", type=Path, default=Path("runs/rllib-ppo"))
    args = ap.parse_args(argv)
    for name in ("iterations", "env_runners", "train_batch", "minibatch", "epochs"):
        if getattr(args, name) < 1 and not (name == "env_runners" and getattr(args, name) == 0):
            ap.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    try:
        env_config = json.loads(args.env_config)
        if not isinstance(env_config, dict):
            raise ValueError("expected a JSON object")
        env_creator(env_config).close()  # bad settings fail here, with the field named
    except ValueError as err:
        print(f"hislo-rllib: --env-config: {err}", file=sys.stderr)
        return 2
    train(args.iterations, args.out, args.address, env_config=env_config, env_runners=args.env_runners,
          train_batch=args.train_batch, minibatch=min(args.minibatch, args.train_batch), epochs=args.epochs, seed=args.seed)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
