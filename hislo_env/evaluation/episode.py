"""Run one GentleDump episode with a policy and keep what an evaluation needs."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from hislo_env.agents.scripted import Limits


class Actor(Protocol):
    def reset(self) -> None: ...
    def act(self, obs: np.ndarray, limits: Limits) -> np.ndarray: ...


@dataclass
class Episode:
    """One episode: the final info, per-step records, wall time, and (if recorded)
    the per-physics-step history."""

    seed: int
    steps: int
    terminated: bool
    truncated: bool
    total_reward: float
    final_info: dict[str, Any]
    wall_s: float
    step_records: list[dict[str, float]] = field(default_factory=list)
    history: dict[str, np.ndarray] | None = None

    def reward_terms(self) -> dict[str, float]:
        return {k: float(sum(r[k] for r in self.step_records)) for k in ("reward_exposure", "reward_time", "reward_spill")}


_RECORDED = ("time_s", "pass_index", "dipper_height_m", "release_rate_kg_s", "bed_force_peak_n", "mass_body_kg",
             "mass_spilled_kg", "reward_exposure", "reward_time", "reward_spill", "step_duration_s")  # fmt: skip


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity mask, not the machine's count)."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def make_env(overrides: dict[str, Any] | None = None, record: bool = False) -> gym.Env:
    """A GentleDump env for evaluation, as `gymnasium.make` builds it (the
    configuration's TimeLimit applied), so an episode always ends."""
    from hislo_env.envs.gentle_dump import make_gentle_dump

    return make_gentle_dump(dict(overrides or {}), record=record)


def run_episode(env: gym.Env, actor: Actor, seed: int) -> Episode:
    """Play one episode of ``actor`` on ``env`` from ``reset(seed=seed)``."""
    limits = Limits.of(env)
    if hasattr(actor, "check_limits"):
        actor.check_limits(limits)
    actor.reset()
    obs, info = env.reset(seed=seed)
    records, total, steps = [], 0.0, 0
    terminated = truncated = False
    t0 = time.perf_counter()
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(actor.act(obs, limits))
        total += float(reward)
        steps += 1
        records.append({k: float(info[k]) for k in _RECORDED})
    wall = time.perf_counter() - t0
    unwrapped = env.unwrapped
    history = unwrapped.history() if unwrapped.sim.meter.record else None
    return Episode(seed, steps, terminated, truncated, total, info, wall, records, history)
