"""The tier gap (`hislo_env.evaluation.transfer`): paired by seed, and its reward terms add up
to the gap in return."""

from __future__ import annotations

import numpy as np
import pytest

from hislo_env.evaluation.transfer import TERMS, tier_gap


def _eval(seeds, shift: dict[str, float], rng) -> dict:
    eps = []
    for k in seeds:
        terms = {t: float(rng.normal(-2.0, 0.5)) + shift.get(t, 0.0) for t in TERMS}
        eps.append(
            {
                "seed": k,
                "total_reward": sum(terms.values()),
                "reward_terms": terms,
                "seat_vdv_total": 2.0 + shift.get("vdv", 0.0),
                "cycle_time_s": 42.0 + shift.get("time", 0.0),
                "spilled_kg": 3000.0 + shift.get("spill_kg", 0.0),
            }
        )
    return {"episodes": eps}


def test_tier_gap_pairs_by_seed_and_its_terms_add_up_to_the_return_gap():
    rng = np.random.default_rng(0)
    fast = _eval(range(1000, 1020), {}, rng)
    full = _eval(
        range(1005, 1025), {"reward_time": -0.3, "time": 0.6, "spill_kg": 1500.0}, np.random.default_rng(0)
    )
    g = tier_gap(full, fast)
    assert g["seeds"] == list(range(1005, 1020))  # only the seeds both played
    assert sum(g[t]["gap"] for t in TERMS) == pytest.approx(g["return"]["gap"], abs=1e-12)
    assert g["loading_time_s"]["gap"] == pytest.approx(0.6)
    assert g["spilled_t"]["gap"] == pytest.approx(1.5)
    assert g["loading_time_s"]["gap_se"] == pytest.approx(0.0, abs=1e-12)
    # paired: the same draws shifted by -0.3 give a gap of about -0.3 with the seeds' own scatter
    assert abs(g["reward_time"]["gap"] + 0.3) < 4 * g["reward_time"]["gap_se"] + 1e-9
    with pytest.raises(ValueError, match="2 seeds"):
        tier_gap(_eval([1], {}, rng), _eval([2], {}, rng))
