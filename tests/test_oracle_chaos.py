"""The arithmetic of bench/oracle_chaos.py on synthetic episodes (the run itself, 420
full-env episodes, is ``python bench/oracle_chaos.py``)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from oracle_chaos import POLICIES, analyse, draw_rng, jobs_of, perturb  # noqa: E402


def test_perturb_moves_every_entry_inside_the_bounds_by_about_sigma():
    u = np.array([0.0, 1.0, 0.5, 1.0, 0.0, 0.3, 0.999, 0.001])
    rng = np.random.default_rng(0)
    v = np.array([perturb(u, 0.002, rng) for _ in range(2000)])
    assert np.all((v >= 0.0) & (v <= 1.0))
    assert np.all(v != u)  # entries at a bound move inward, not nowhere
    # away from a bound, or at it (reflected), an entry moves by |N(0, sigma)|; near one by less
    assert np.abs(v - u)[:, :6].mean() == pytest.approx(0.002 * np.sqrt(2 / np.pi), rel=0.05)
    assert np.all(v[:, 1] < 1.0) and np.all(v[:, 0] > 0.0)
    with pytest.raises(ValueError, match="sigma"):
        perturb(u, 0.0, rng)


def test_jobs_are_fixed_by_seed_k_and_policy():
    sched = {p: {7: np.full(8, 0.5), 8: np.full(8, 0.5)} for p in POLICIES}
    a, b = jobs_of(sched, [7, 8], 2, 0.002), jobs_of(sched, [7, 8], 2, 0.002)
    assert len(a) == 2 * len(POLICIES) * 3
    for ja, jb in zip(a, b, strict=True):
        assert ja[:3] == jb[:3] and np.array_equal(ja[3], jb[3])
    k0 = [j for j in a if j[2] == 0]
    assert all(np.array_equal(j[3], np.full(8, 0.5)) for j in k0)  # k = 0 is the schedule itself
    assert a[1][:3] == ("oracle", 7, 1) and a[4][:3] == ("constant 100 %, 3 m", 7, 1)
    assert np.array_equal(a[1][3], perturb(np.full(8, 0.5), 0.002, draw_rng(7, 1, 0)))
    assert not np.array_equal(a[1][3], a[4][3])  # each policy its own draw of (seed, k)


def _rows(returns: dict[str, np.ndarray]) -> list[dict]:
    out = []
    for p, R in returns.items():
        for i, seed in enumerate((1, 2)):
            for k, r in enumerate(R[i]):
                out.append(
                    {
                        "policy": p,
                        "seed": seed,
                        "k": k,
                        "return": r,
                        "spilled_kg": 1000.0 * k,
                        "seat_vdv_total": 2.0 + 0.1 * k,
                        "loading_time_s": 42.0,
                    }
                )
    return out


def test_analyse_leads_scatter_and_share_kept():
    # oracle: -5 as found on both seeds, perturbed -6 and -8 (mean -7 / -7);
    # constant: -6 as found, perturbed mean -6.5; impulse -8 everywhere
    R = {
        "oracle": np.array([[-5.0, -6.0, -8.0], [-5.0, -7.0, -7.0]]),
        "constant 100 %, 3 m": np.array([[-6.0, -6.0, -7.0], [-6.0, -6.5, -6.5]]),
        "impulse": np.array([[-8.0, -8.0, -8.0], [-8.0, -8.0, -8.0]]),
    }
    res = analyse(_rows(R), [1, 2], 2)
    o = res["policies"]["oracle"]
    assert o["mean_return_unperturbed"] == -5.0 and o["mean_return_perturbed"] == -7.0
    # pooled within-seed std: residuals (1, -1) and (0, 0) over 4 - 2 degrees of freedom
    assert o["within_seed_std"] == pytest.approx(1.0)
    assert res["oracle_lead_over_constant"]["unperturbed"]["mean"] == pytest.approx(1.0)
    assert res["oracle_lead_over_constant"]["perturbed"]["mean"] == pytest.approx(-0.5)
    assert res["oracle_share_kept"] == pytest.approx(1.0 / 3.0)  # gain 3 as found, 1 perturbed
    assert res["constant_score_of_means"]["unperturbed_anchors"] == pytest.approx(200 / 3)
    assert res["constant_score_of_means"]["perturbed_anchors"] == pytest.approx(150.0)
    assert o["mean_spilled_kg_perturbed"] == pytest.approx(1500.0)
    assert o["seat_vdv_total"]["perturbed"] == pytest.approx(2.15)
    assert o["episodes_changed_by_perturbation"] == 4
    with pytest.raises(ValueError, match="not every episode"):
        analyse(_rows(R)[:-1], [1, 2], 2)


def test_agent_rows_and_offset_actor():
    from oracle_chaos import AGENT, OffsetActor

    R = {
        "oracle": np.array([[-5.0, -6.0, -8.0], [-5.0, -7.0, -7.0]]),
        "constant 100 %, 3 m": np.array([[-6.0, -6.0, -7.0], [-6.0, -6.5, -6.5]]),
        "impulse": np.array([[-8.0, -8.0, -8.0], [-8.0, -8.0, -8.0]]),
        AGENT: np.array([[-6.5, -6.0, -6.0], [-6.5, -6.0, -6.0]]),
    }
    res = analyse(_rows(R), [1, 2], 2, agent=True)
    assert res["agent_lead_over_constant"]["perturbed"]["mean"] == pytest.approx(0.5)
    assert res["agent_lead_over_oracle"]["unperturbed"]["mean"] == pytest.approx(-1.5)
    assert res["agent_lead_over_oracle"]["perturbed"]["mean"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="not every episode"):  # the agent's rows are required
        analyse(_rows({k: v for k, v in R.items() if k != AGENT}), [1, 2], 2, agent=True)

    class Fixed:
        def __init__(self, a):
            self.a = np.asarray(a, dtype=np.float32)

        def reset(self):
            pass

        def act(self, obs, limits):
            return self.a

    assert np.array_equal(
        OffsetActor(Fixed([0.3, -1.0]), np.zeros(2)).act(None, None), np.float32([0.3, -1.0])
    )
    # [0, 1] units: 1.0 + 0.01 reflects to 0.99 (action 0.98); 0.0 - 0.01 reflects to 0.01 (-0.98)
    a = OffsetActor(Fixed([1.0, -1.0]), np.array([0.01, -0.01])).act(None, None)
    assert a == pytest.approx([0.98, -0.98], abs=1e-6)
