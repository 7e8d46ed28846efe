"""Scripted dumping policies, one interface for evaluation, sweeps and baselines.

A policy maps the observation (and the env's published `ActionLimits`) to an action. Policies think in
physical units, a release rate in kg/s and a door height above the floor in m; `Policy`
turns them into the env's normalised action with the env's own limits, so a policy
works unchanged for another shovel configuration. All are deterministic.

- ``impulse``: the dissertation's case: every pass released at the maximum rate from
  the top dumping height the moment it arrives;
- ``constant(rate_fraction, height_m)``: a fixed rate from a fixed height;
- ``lower-then-release(height_m, rate_fraction)``: keep the door shut while hoisting
  down to ``height_m``, then release at ``rate_fraction``;
- ``feathered(height_m, start_fraction, end_fraction)``: release at ``start_fraction``
  of the maximum rate while the body is bare and ramp up linearly to ``end_fraction``
  as the dipper empties (the pile builds and cushions).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from hislo_env.envs.contract import OBSERVATION_NAMES, ActionLimits

_HEIGHT = OBSERVATION_NAMES.index("dipper_height_m")
_FILL = OBSERVATION_NAMES.index("dipper_fill")
_PILE = OBSERVATION_NAMES.index("pile_under_door_m")


class Policy:
    """Base class: subclasses implement `command` (rate kg/s, height m)."""

    name = "policy"

    def reset(self) -> None:
        """Called at the start of every episode."""

    def command(self, obs: np.ndarray, limits: ActionLimits) -> tuple[float, float]:
        raise NotImplementedError

    def act(self, obs: np.ndarray, limits: ActionLimits) -> np.ndarray:
        rate, height = self.command(np.asarray(obs), limits)
        return limits.action(rate, height)

    def __post_init__(self) -> None:
        """Check the parameters by their names (dataclass subclasses): ``*_fraction``
        in [0, 1], ``height_m`` a door height (the env's own range is checked in
        `check_limits`), ``tolerance_m`` in [0, 1] m."""
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name.endswith("_fraction"):
                setattr(self, f.name, _check_fraction(f.name, value))
            elif f.name == "height_m":
                setattr(self, f.name, _check_height(value))
            elif f.name == "tolerance_m":
                setattr(self, f.name, _check_tolerance(value))

    def params(self) -> dict[str, float]:
        return (
            {f.name: getattr(self, f.name) for f in fields(self)}
            if hasattr(self, "__dataclass_fields__")
            else {}
        )

    def check_limits(self, limits: ActionLimits) -> None:
        """Refuse a door height the env would clip (the policy would not do what its
        parameters, as recorded in the results, say)."""
        height = getattr(self, "height_m", None)
        if height is not None and not limits.min_height_m <= height <= limits.max_height_m:
            raise ValueError(
                f"{self.name}: height_m = {height!r} m is outside this shovel's door-height range "
                f"[{limits.min_height_m:g}, {limits.max_height_m:g}] m above the body floor"
            )


def _check_fraction(name: str, value: float) -> float:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1], got {value}")
    return float(value)


def _check_tolerance(value: float) -> float:
    if not 0.0 <= value <= 1.0:  # NaN fails too: the door would wait for the forced release
        raise ValueError(f"tolerance_m must lie in [0, 1] m, got {value}")
    return float(value)


def _check_height(value: float) -> float:
    if not 0.0 < value < 100.0:  # NaN and infinity fail too; the env's own range is checked in check_limits
        raise ValueError(f"height_m must be a door height above the floor in m, got {value}")
    return float(value)


@dataclass
class Impulse(Policy):
    name = "impulse"

    def command(self, obs, limits):
        return limits.max_rate_kg_per_s, limits.max_height_m


@dataclass
class Constant(Policy):
    rate_fraction: float = 0.5
    height_m: float = 3.0
    name = "constant"

    def command(self, obs, limits):
        return self.rate_fraction * limits.max_rate_kg_per_s, self.height_m


@dataclass
class LowerThenRelease(Policy):
    height_m: float = 2.0
    rate_fraction: float = 1.0
    tolerance_m: float = 0.1
    name = "lower-then-release"

    def command(self, obs, limits):
        target = float(np.clip(self.height_m, limits.min_height_m, limits.max_height_m))
        # Release once the door is down, or as low as the material under it lets it go
        # (a later pass meets the pile of the earlier ones); once released, keep going.
        lowest = max(target, float(obs[_PILE]) + limits.pile_clearance_m)
        arrived = obs[_HEIGHT] <= lowest + self.tolerance_m or obs[_FILL] < 1.0
        return (self.rate_fraction * limits.max_rate_kg_per_s if arrived else 0.0), target


@dataclass
class Feathered(Policy):
    height_m: float = 2.0
    start_fraction: float = 0.1
    end_fraction: float = 1.0
    name = "feathered"

    def command(self, obs, limits):
        emptied = 1.0 - float(np.clip(obs[_FILL], 0.0, 1.0))
        fraction = self.start_fraction + (self.end_fraction - self.start_fraction) * emptied
        return fraction * limits.max_rate_kg_per_s, self.height_m


POLICIES: dict[str, type[Policy]] = {p.name: p for p in (Impulse, Constant, LowerThenRelease, Feathered)}


def make_policy(name: str, **params: Any) -> Policy:
    """A scripted policy by name with its parameters (``make_policy("constant", rate_fraction=0.3)``)."""
    if name not in POLICIES:
        raise ValueError(
            f"unknown policy {name!r}; choose from {sorted(POLICIES)} or a path to a trained model (.zip)"
        )
    cls = POLICIES[name]
    known = {f.name for f in fields(cls)}
    unknown = set(params) - known
    if unknown:
        raise ValueError(
            f"policy {name!r} has no parameter(s) {sorted(unknown)}; its parameters: {sorted(known)}"
        )
    return cls(**{k: float(v) for k, v in params.items()})
