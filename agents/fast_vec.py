"""The fast tier's batch as a Stable-Baselines3 ``VecEnv``: N GentleDumpFast envs stepped
together with array operations (`hislo_env.envs.gentle_dump_fast.FastBatch`), with SB3's
conventions: an env whose episode ends is reset in the same step, its last observation in
``infos[k]["terminal_observation"]`` and ``infos[k]["TimeLimit.truncated"]`` set when the
TimeLimit ended it.

    from hislo_env.agents.fast_vec import FastVecEnv
    from stable_baselines3.common.vec_env import VecMonitor
    venv = VecMonitor(FastVecEnv(256))           # then SAC("MlpPolicy", venv, ...)
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from hislo_env.envs.contract import check_reset_options
from hislo_env.envs.gentle_dump_fast import FastBatch


def _one_env(info: dict[str, Any], j: int) -> dict[str, Any]:
    """Row ``j`` of a batch's info (arrays over its envs; scalars are every env's)."""
    return {key: (v[j] if np.ndim(v) else v) for key, v in info.items()}


class FastVecEnv(VecEnv):
    """``num_envs`` GentleDumpFast-v2 envs as one SB3 ``VecEnv`` (config and fast-tier
    parameters as `GentleDumpFastEnv`'s). Env k of ``seed(s)`` plays the episodes a single
    GentleDumpFast env reset with seed s + k would play first."""

    def __init__(self, num_envs: int, config: dict | None = None, fast=None, **kwargs: Any):
        self.batch = FastBatch(num_envs, config, fast, **kwargs)
        super().__init__(num_envs, self.batch.single_observation_space, self.batch.single_action_space)
        self.action_limits = self.batch.action_limits
        self._actions: np.ndarray | None = None
        self._rng = np.random.default_rng()

    def reset(self) -> np.ndarray:
        """New episodes in every env, with the seeds and options SB3's ``seed()`` and
        ``set_options()`` gave (the options as on the single env: ``{"conditions": ...}``,
        which needs ``randomize``); their reset infos in ``reset_infos``."""
        seeds = [s if s is not None else int(self._rng.integers(2**31 - 1)) for s in self._seeds]
        conds = [check_reset_options(o, "FastVecEnv").get("conditions") for o in self._options]
        groups: dict[str, list[int]] = {}  # envs that take the same conditions reset together
        for k, c in enumerate(conds):
            groups.setdefault(json.dumps(c, sort_keys=True, default=str), []).append(k)
        obs = np.zeros((self.num_envs, *self.observation_space.shape), dtype=np.float32)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        for ks in groups.values():
            o, info = self.batch.reset(np.array(ks), [seeds[k] for k in ks], conds[ks[0]])
            obs[ks] = o
            for j, k in enumerate(ks):
                self.reset_infos[k] = _one_env(info, j)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape not in ((self.num_envs, 2), (self.num_envs * 2,)):  # SB3 may pass them flat
            raise ValueError(f"FastVecEnv: actions must have shape ({self.num_envs}, 2), got {a.shape}")
        self._actions = a.reshape(self.num_envs, 2)

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.batch.step(self.batch.all, self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [_one_env(info, i) for i in range(self.num_envs)]
        ended = np.flatnonzero(dones)
        if ended.size:
            seeds = [int(s) for s in self._rng.integers(0, 2**31 - 1, size=ended.size)]
            first, _ = self.batch.reset(ended, seeds)
            for j, k in enumerate(ended.tolist()):
                infos[k]["terminal_observation"] = obs[k].copy()
                infos[k]["TimeLimit.truncated"] = bool(truncated[k] and not terminated[k])
                obs[k] = first[j]
        return obs, rewards.astype(np.float32), dones, infos

    def seed(self, seed: int | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed + self.num_envs)
        return super().seed(seed)

    def close(self) -> None:
        pass

    # The batch has no sub-env objects: attributes are the batch's own, the same for all.
    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.batch, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError("FastVecEnv: the batch's envs share their settings; build a new FastVecEnv")

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        raise AttributeError(f"FastVecEnv has no sub-env objects to call {method_name!r} on")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))
