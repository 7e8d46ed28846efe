"""Gymnasium environments of hislo_env and their contract (`contract`: action limits,
observation table, info indices)."""

from hislo_env.envs.contract import OBSERVATION_NAMES, OBSERVATIONS, SEAT_TOTAL, ActionLimits
from hislo_env.envs.gentle_dump import GentleDumpEnv, make_gentle_dump

__all__ = [
    "OBSERVATIONS",
    "OBSERVATION_NAMES",
    "SEAT_TOTAL",
    "ActionLimits",
    "GentleDumpEnv",
    "make_gentle_dump",
]
