"""Run one GentleDump episode with a policy and keep what an evaluation needs."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from hislo_env.evaluation.rollout import Actor, Step, rollout

__all__ = ["Actor", "Episode", "run_episode", "usable_cores"]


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
        return {
            k: float(sum(r[k] for r in self.step_records))
            for k in ("reward_exposure", "reward_time", "reward_spill")
        }


RECORDED = (
    "time_s",
    "pass_index",
    "dipper_height_m",
    "release_rate_kg_s",
    "bed_force_peak_n",
    "mass_body_kg",
    "mass_spilled_kg",
    "reward_exposure",
    "reward_time",
    "reward_spill",
    "step_duration_s",
)


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity mask, not the machine's count)."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def run_episode(env: gym.Env, actor: Actor, seed: int, options: dict[str, Any] | None = None) -> Episode:
    """Play one episode of ``actor`` on ``env`` from ``reset(seed=seed, options=options)``,
    keeping the `RECORDED` info entries of every step."""
    records: list[dict[str, float]] = []

    def record(step: Step) -> None:
        records.append({k: float(step.next_info[k]) for k in RECORDED})

    r = rollout(env, actor, seed, on_step=record, options=options)
    return Episode(
        seed, r.steps, r.terminated, r.truncated, r.total_reward, r.final_info, r.wall_s, records, r.history
    )
