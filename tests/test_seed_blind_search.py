"""bench/seed_blind_search.py's starting schedule: the `Schedule` u it calls ``constant 100 %,
3 m`` must be that scripted policy, or the search's baseline and the held-out comparison
would be against another policy (the full-env run itself is ``python bench/seed_blind_search.py``)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from seed_blind_search import CONSTANT_HEIGHT_M, constant_u  # noqa: E402

from hislo_env.agents.scripted import Constant  # noqa: E402
from hislo_env.envs.contract import OBSERVATION_NAMES, ActionLimits  # noqa: E402
from hislo_env.evaluation.oracle import Schedule  # noqa: E402

LIMITS = ActionLimits(  # the full env's (hislo/GentleDump-v2 default config)
    50000.0, 1.8, 6.31031256935233, 1.8, 1.0, 0.5
)


def test_constant_u_acts_as_constant_on_observations():
    schedule, constant = Schedule(constant_u(LIMITS, 2), 2), Constant(1.0, CONSTANT_HEIGHT_M)
    rng = np.random.default_rng(0)
    idx = {n: OBSERVATION_NAMES.index(n) for n in ("dipper_height_m", "dipper_fill", "pass_fraction")}
    for _ in range(200):
        obs = rng.uniform(0.0, 1.0, len(OBSERVATION_NAMES))
        obs[idx["dipper_height_m"]] = rng.uniform(LIMITS.min_height_m, LIMITS.max_height_m)
        obs[idx["dipper_fill"]] = rng.choice([1.0, rng.uniform(0.0, 1.0)])
        obs[idx["pass_fraction"]] = rng.choice([0.0, 0.5, 1.0])
        np.testing.assert_array_equal(schedule.act(obs, LIMITS), constant.act(obs, LIMITS))


def test_constant_u_refuses_a_height_outside_the_door_range():
    with pytest.raises(ValueError, match="outside"):
        constant_u(LIMITS, 2, height_m=7.0)
