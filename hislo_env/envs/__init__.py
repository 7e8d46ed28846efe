"""Gymnasium environments of hislo_env."""

from hislo_env.envs.gentle_dump import OBSERVATION_NAMES, GentleDumpEnv, make_gentle_dump

__all__ = ["GentleDumpEnv", "OBSERVATION_NAMES", "make_gentle_dump"]
