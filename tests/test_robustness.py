"""A modest robustness run (the large one: python bench/robustness.py --episodes 300)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from robustness import check_episode  # noqa: E402


@pytest.mark.parametrize("seed", [101, 202, 303])
def test_random_actions_raise_no_warning_nan_or_mass_error(seed):
    res = check_episode(seed, max_steps=600, n_passes=1 if seed != 303 else 2)
    assert res["exception"] is None, res["exception"]
    assert res["mujoco_warnings"] == 0
    assert res["non_finite"] == 0 and res["outside_space"] == 0 and res["mass_errors"] == 0
    assert res["steps"] > 0
