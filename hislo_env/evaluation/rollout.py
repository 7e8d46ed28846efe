"""The one episode loop: an actor plays an env from ``reset(seed)`` until the episode ends,
and hooks see what they need.

Every loop of the project (evaluation episodes, calibration windows, action profiles,
videos, datasets, the robustness bench) is `rollout` with its own hooks:

- ``on_reset(obs, info)``: after the reset;
- ``on_step(step)``: after every control step, with a `Step` (the observation and info
  the action was chosen on, the action, and what the env returned); returning ``True``
  ends the rollout there (the calibration stops once Kumar's window is recorded);
- at the end, the returned `Rollout` holds the last observation and info, and the
  per-physics-step signals (``env.unwrapped.history()``) when the env records them:
  per physics step there is no hook, because the env advances the physics inside a
  control step; the recorded history is the per-physics-step view.

An actor is anything with ``act(obs, limits) -> action`` (and optionally ``reset()`` and
``check_limits(limits)``): the scripted policies, a trained model, random actions.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from hislo_env.envs.contract import ActionLimits


class Actor(Protocol):
    def act(self, obs: np.ndarray, limits: ActionLimits) -> np.ndarray: ...


@dataclass
class Step:
    """One control step of a rollout."""

    index: int  # 0 for the first step
    obs: np.ndarray  # the observation the action was chosen on
    info: dict[str, Any]  # the info returned with it
    action: np.ndarray
    reward: float
    next_obs: np.ndarray
    next_info: dict[str, Any]
    terminated: bool
    truncated: bool


@dataclass
class Rollout:
    seed: int
    steps: int
    terminated: bool
    truncated: bool
    total_reward: float
    final_obs: np.ndarray
    final_info: dict[str, Any]
    wall_s: float  # wall time of the steps (the reset not included)
    history: dict[str, np.ndarray] | None  # per physics step, when the env records


def rollout(
    env: gym.Env,
    actor: Actor,
    seed: int,
    *,
    on_reset: Callable[[np.ndarray, dict[str, Any]], None] | None = None,
    on_step: Callable[[Step], bool | None] | None = None,
    max_steps: int | None = None,
    options: dict[str, Any] | None = None,
) -> Rollout:
    """Play one episode of ``actor`` on ``env`` from ``reset(seed=seed, options=options)``;
    the env's own limit (TimeLimit) or ``max_steps`` end it if it does not terminate."""
    limits = ActionLimits.of(env)
    if hasattr(actor, "check_limits"):
        actor.check_limits(limits)
    if hasattr(actor, "reset"):
        actor.reset()
    obs, info = env.reset(seed=seed, options=options)
    if on_reset is not None:
        on_reset(obs, info)
    total, steps = 0.0, 0
    terminated = truncated = False
    t0 = time.perf_counter()
    while not (terminated or truncated) and (max_steps is None or steps < max_steps):
        action = actor.act(obs, limits)
        next_obs, reward, terminated, truncated, next_info = env.step(action)
        total += float(reward)
        stop = (
            on_step(Step(steps, obs, info, action, float(reward), next_obs, next_info, terminated, truncated))
            if on_step
            else None
        )
        steps += 1
        obs, info = next_obs, next_info
        if stop:
            break
    wall = time.perf_counter() - t0
    unwrapped = env.unwrapped
    history = unwrapped.history() if getattr(unwrapped, "recording", False) else None
    return Rollout(seed, steps, bool(terminated), bool(truncated), total, obs, info, wall, history)


class RandomActor:
    """Uniformly random actions in the box from its own generator (seeded apart from the
    env's, so that the env's randomness is the same as under any other actor)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray, limits: ActionLimits) -> np.ndarray:
        return self.rng.uniform(-1, 1, size=2).astype(np.float32)
