"""Gymnasium environments of hislo_env."""

from hislo_env.envs.gentle_dump import OBSERVATION_NAMES, GentleDumpEnv

__all__ = ["GentleDumpEnv", "OBSERVATION_NAMES"]
