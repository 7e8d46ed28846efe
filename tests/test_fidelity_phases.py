"""bench/fidelity_phases.py: an episode's parts add up to its seat VDV (the run itself, 360
episodes of both tiers, is ``python bench/fidelity_phases.py``)."""

import sys
from pathlib import Path

import numpy as np
import pytest

import hislo_env

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from fidelity_phases import PARTS, TIERS, episode, parts_of, summarise  # noqa: E402


@pytest.mark.parametrize("tier", list(TIERS))
def test_the_parts_of_an_episode_add_up_to_its_seat_vdv(tier):
    row = episode((tier, "impulse", 3))
    parts = np.array([row[k] for k in PARTS])
    assert np.all(parts > 0.0)  # both passes, the wait and the settling shake the seat
    assert parts.sum() ** 0.25 == pytest.approx(row["vdv_total"], rel=1e-9)


def test_parts_split_at_the_bounds_with_the_health_factors():
    t = np.arange(10) * 0.5
    w = np.zeros((10, 3))
    w[1, 0] = 1.0  # x, before the first bound: k_x^4 = 1.4^4
    w[3, 2] = 2.0  # z, at the first bound exactly: in the wait
    w[9, 1] = 1.0  # y, after the last bound: settling
    p = parts_of(t, w, (1.5, 3.0, 4.0))
    assert p["pass 1"] == pytest.approx(1.4**4 * 0.5)
    assert p["wait"] == pytest.approx(16.0 * 0.5)
    assert p["pass 2"] == 0.0
    assert p["settling"] == pytest.approx(1.4**4 * 0.5)
    with pytest.raises(ValueError, match="two samples"):
        parts_of(t[:1], w[:1], (1.0, 2.0, 3.0))


def test_summary_ratios():
    rows = [
        {"tier": tier, "policy": "a", "seed": 0, "vdv_total": 1.0, **dict.fromkeys(PARTS, v)}
        for tier, v in (("full", 2.0), ("fast", 1.0))
    ]
    s = summarise(rows, ["a"])["a"]
    assert s["full"]["sum"] == 8.0 and s["ratio"]["sum"] == 0.5
    assert set(TIERS.values()) == {hislo_env.ENV_ID, hislo_env.FAST_ENV_ID}
