"""RLlib PPO on GentleDump through Ray (the ``hislo-rllib`` command is `hislo_env.cli.rllib`).

The env is registered with ``tune.register_env`` under ``ENV_NAME``; its creator takes
RLlib's env config dict (the keys of configs/env/gentle_dump.yaml) and builds the env
inside each env runner, so workers only need ``hislo_env`` installed.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

ENV_NAME = "hislo_gentle_dump"
FAST_ENV_NAME = "hislo_gentle_dump_fast"  # the fast tier, one GentleDumpFast env per runner slot
FAST_KEY = "fast"  # the fast tier's env config: a fast-tier config name or its values (optional)


def env_creator(env_config: dict[str, Any] | None = None):
    """The env with its configured TimeLimit. RLlib passes an EnvContext (a dict with
    worker_index etc. as attributes): only its items are env settings."""
    from hislo_env.envs import make_gentle_dump

    return make_gentle_dump(dict(env_config or {}))


def fast_env_creator(env_config: dict[str, Any] | None = None):
    """GentleDumpFast with its TimeLimit: the same settings, and ``fast`` for the fast tier's
    config (a name of configs/fast/ or its values)."""
    from hislo_env.envs.gentle_dump_fast import make_gentle_dump_fast

    settings = dict(env_config or {})
    fast = settings.pop(FAST_KEY, None)
    return make_gentle_dump_fast(settings, fast=fast)


def build_config(
    env_config: dict[str, Any] | None = None,
    tier: str = "full",
    env_runners: int = 2,
    train_batch: int = 2000,
    minibatch: int = 250,
    epochs: int = 10,
    lr: float = 3e-4,
    gamma: float = 0.99,
    seed: int = 0,
):
    """The PPO configuration (RLlib's new API stack), on the full env or (``tier="fast"``)
    the fast tier."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    if tier not in ("full", "fast"):
        raise ValueError(f"tier must be 'full' or 'fast', got {tier!r}")
    name, creator = (ENV_NAME, env_creator) if tier == "full" else (FAST_ENV_NAME, fast_env_creator)
    register_env(name, creator)
    return (
        PPOConfig()
        .environment(name, env_config=dict(env_config or {}))
        .framework("torch")
        .env_runners(
            num_env_runners=env_runners,
            num_envs_per_env_runner=1,
            num_cpus_per_env_runner=1,
            rollout_fragment_length="auto",
            sample_timeout_s=600.0,
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=train_batch,
            minibatch_size=minibatch,
            num_epochs=epochs,
            lr=lr,
            gamma=gamma,
            lambda_=0.95,
            clip_param=0.2,
            vf_clip_param=100.0,
        )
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
