"""The spill model: the full env's lump traces (they only read the state, and account for
every spilled kilogram), the per-lump logistic fit (it recovers known coefficients), and the
fast tier with the logistic spill model (configs/fast/logistic_spill: it spills at the rate
its model gives; the default config keeps GentleDumpFast-v2's impact-speed model)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from hislo_env import ENV_ID
from hislo_env.evaluation import fidelity, spill_study
from hislo_env.simulation import fast as fast_sim
from hislo_env.simulation.spill import spill_probability


def test_spill_probability_is_the_logistic_of_its_features():
    coef = (-12.0, 0.02, -2.5, 8.0)
    body, fwd, r = np.array([0.0, 150e3, 150e3]), np.array([0.0, -1.0, 1.0]), np.array([0.3, 0.6, 0.6])
    s = coef[0] + coef[1] * body / 1000 + coef[2] * fwd + coef[3] * r
    assert spill_probability(coef, body, fwd, r) == pytest.approx(1 / (1 + np.exp(-s)), rel=1e-12)
    # more material, further back, bigger: more likely to spill
    assert np.all(
        np.diff(spill_probability(coef, np.array([0, 50e3, 100e3]), np.zeros(3), np.full(3, 0.5))) > 0
    )
    # no overflow far out in the tails
    with np.errstate(over="raise"):
        p = spill_probability((0.0, 0.0, 0.0, 1.0), 0.0, 0.0, np.array([-900.0, 900.0]))
    assert p[0] == 0.0 and p[1] == 1.0


def test_fit_logistic_recovers_known_coefficients():
    rng = np.random.default_rng(3)
    n = 40_000
    X = np.column_stack((rng.uniform(0, 200, n), rng.normal(0, 1, n), rng.uniform(0.2, 0.8, n)))
    truth = np.array([-8.0, 0.02, -1.5, 6.0])
    p = 1 / (1 + np.exp(-(truth[0] + X @ truth[1:])))
    y = (rng.uniform(size=n) < p).astype(float)
    fit = spill_study.fit_logistic(X, y)
    assert fit["converged"]
    assert np.all(np.abs(np.array(fit["coef"]) - truth) < 4 * np.array(fit["se"]))
    assert fit["nll"] < fit["nll_intercept_only"]
    # a feature that does not matter gets a coefficient within its error of zero
    X2 = np.column_stack((X, rng.normal(0, 1, n)))
    fit2 = spill_study.fit_logistic(X2, y)
    assert abs(fit2["coef"][-1]) < 4 * fit2["se"][-1]


def test_full_env_lump_trace_reads_only_and_accounts_for_the_spill():
    env = gym.make(ENV_ID, n_passes=1)
    plain = fidelity.summary(env, "impulse", 104)
    traced = spill_study.trace_episode(env, "impulse", 104)
    plain.pop("wall_s"), traced["row"].pop("wall_s")
    assert traced["row"] == plain  # the same episode, to the bit
    lumps = traced["lumps"]
    assert set(lumps["outcome"]) <= {"settled", "spilled", "loose"}
    assert len(lumps["outcome"]) == env.unwrapped.sim.material.ledger.emitted_count
    assert sum(lumps["mass_kg"]) == pytest.approx(env.unwrapped.sim.shovel.pass_mass_kg, rel=1e-12)
    spilled = sum(m for m, o in zip(lumps["mass_kg"], lumps["outcome"], strict=True) if o == "spilled")
    assert spilled == pytest.approx(plain["spilled_kg"], abs=1e-6)
    # the body's material when a lump arrives never decreases within the pass
    assert np.all(np.diff(lumps["body_kg"]) >= -1e-6)
    assert env.unwrapped.sim.material.lump_trace is None


def test_fast_tier_spills_at_its_models_rate(monkeypatch):
    """Every landing's probability, summed with its mass, against the mass the batch spilled
    (48 episodes to their ends, at different constant rates and heights)."""
    from hislo_env.config import loader

    seen = []
    model = fast_sim.spill_probability

    def spy(coef, body_kg, forward_m, radius_m):
        p = model(coef, body_kg, forward_m, radius_m)
        seen.append((p, np.asarray(radius_m).copy()))
        return p

    monkeypatch.setattr(fast_sim, "spill_probability", spy)
    n = 48
    sim = fast_sim.FastLoadingSim(loader.env_config(None, {}), loader.load("fast", "logistic_spill"), n)
    sim.reset_envs(np.arange(n), [np.random.default_rng(500 + k) for k in range(n)])
    rate = np.linspace(0.2, 1.0, n) * sim.shovel.max_release_rate_kg_per_s
    height = np.linspace(sim.dipper_limits.min_height_m, sim.dipper_limits.max_height_m, n)
    live = np.arange(n)
    for _ in range(2000):
        report = sim.step(live, rate[live], height[live])
        live = live[~report.terminated]
        if not live.size:
            break
    assert not live.size
    p = np.concatenate([x[0] for x in seen])
    r = np.concatenate([x[1] for x in seen])
    rho = sim.material.particle_density_kg_per_m3
    mass = rho * 4.0 / 3.0 * np.pi * r**3
    assert mass.sum() == pytest.approx(n * sim.cfg.n_passes * sim.shovel.pass_mass_kg, rel=1e-9)
    expected, sd = (p * mass).sum(), np.sqrt((p * (1 - p) * mass**2).sum())
    assert 0.0 <= p.min() and p.max() < 1.0
    assert abs(sim.spilled_kg.sum() - expected) < 4 * sd
    # the spill of the second pass (a full body) is larger than the first's
    assert p[: p.size // 4].mean() < p[-p.size // 4 :].mean()


def test_fit_fast_spill_writes_the_fitted_model(tmp_path):
    """hislo-fit-fast --spill on traces already there (synthetic lumps that spill with a known
    logistic law): the config it writes holds those coefficients, its other parameters are the
    start's, and the provenance says how the spill model was fitted."""
    import json

    import yaml

    from hislo_env.cli import fit_fast
    from hislo_env.config import loader

    rng = np.random.default_rng(5)
    truth = (-9.0, 0.02, -2.0, 6.0)
    traces = []
    for _, spec in fidelity.POLICY_SET:
        n = 3000
        body = rng.uniform(0, 200e3, n)
        fwd = rng.normal(0, 1, n)
        r = rng.uniform(0.2, 0.8, n)
        spilled = rng.uniform(size=n) < spill_probability(truth, body, fwd, r)
        mass = 2050.0 * 4 / 3 * np.pi * r**3
        lumps = {
            "body_kg": body.tolist(),
            "forward_m": fwd.tolist(),
            "radius_m": r.tolist(),
            "vz_mps": (-rng.uniform(0, 3, n)).tolist(),
            "mass_kg": mass.tolist(),
            "outcome": ["spilled" if s else "settled" for s in spilled],
        }
        row = {"policy": spec, "seed": 7, "spilled_kg": float(mass[spilled].sum())}
        traces.append({"policy": spec, "seed": 7, "row": row, "lumps": lumps, "g_mps2": 9.81})
    path = tmp_path / "traces.jsonl"
    path.write_text("".join(json.dumps(t) + "\n" for t in traces))
    out = tmp_path / "fast.yaml"
    assert (
        fit_fast.main(["--spill", "--seeds", "7", "--traces", str(path), "--out", str(out), "--no-progress"])
        == 0
    )
    fitted = loader.load("fast", str(out))
    start = loader.load("fast", "default")
    assert fitted.spill_model == "logistic" and fitted.spill_per_mps == 0.0
    got = [getattr(fitted, f) for f in fit_fast.SPILL_FIELDS]
    assert np.allclose(got, truth, rtol=0.15, atol=0.3)
    assert fitted.restitution == start.restitution and fitted.pile_repose_deg == start.pile_repose_deg
    assert "27000 lumps" in fitted.provenance["spill_fit"]
    sources = yaml.safe_load(out.read_text())["sources"]
    assert all("hislo-fit-fast --spill" in sources[f] for f in fit_fast.SPILL_FIELDS)


def test_default_fast_tier_keeps_the_impact_speed_spill_model():
    """GentleDumpFast-v2's episodes do not change: the default config is its own."""
    from hislo_env.config import loader

    fast = loader.load("fast", "default")
    assert fast.spill_model == "impact_speed" and fast.spill_per_mps > 0
    assert loader.load("fast", "logistic_spill").spill_model == "logistic"


def _spill_rows(shift_t: float, n_seeds: int = 30, seed: int = 3) -> dict[str, dict[int, float]]:
    """Three policies' spillage (kg) by seed, drawn from one gamma distribution; the third
    policy shifted by ``shift_t``."""
    rng = np.random.default_rng(seed)
    rows = {p: {k: float(rng.gamma(1.0, 3000.0)) for k in range(n_seeds)} for p in ("a", "b", "c")}
    rows["c"] = {k: v + 1000.0 * shift_t for k, v in rows["c"].items()}
    return rows


def test_policy_effect_finds_a_real_difference_and_not_an_absent_one():
    alike = spill_study.policy_effect(_spill_rows(0.0))
    assert min(alike["kruskal_p"], alike["friedman_p"], alike["anova_p"]) > 0.05
    apart = spill_study.policy_effect(_spill_rows(6.0))  # two standard deviations
    assert max(apart["kruskal_p"], apart["friedman_p"], apart["anova_p"]) < 1e-3
    assert apart["per_policy_t"]["c"]["mean"] == pytest.approx(
        apart["per_policy_t"]["a"]["mean"] + 6.0, abs=2.5
    )
    # the resolvable difference: 2.8 sd sqrt(2/n) with the pooled sd of the three policies
    M = np.array([[v / 1000.0 for v in r.values()] for r in _spill_rows(0.0).values()])
    sd = np.sqrt(np.mean(M.var(axis=1, ddof=1)))
    assert alike["resolvable_difference_t"] == pytest.approx(2.8 * sd * np.sqrt(2 / 30))
    with pytest.raises(ValueError, match="common seeds"):
        spill_study.policy_effect({"a": {1: 0.0, 2: 1.0}, "b": {1: 0.0, 2: 1.0}})


def test_against_scripted_pairs_the_agent_with_the_scripted_mean_by_seed():
    scripted = _spill_rows(0.0)
    mean = {k: np.mean([r[k] for r in scripted.values()]) for k in range(30)}
    same = spill_study.against_scripted({k: mean[k] for k in range(30)}, scripted)
    assert same["difference_t"] == pytest.approx(0.0, abs=1e-12)
    assert same["wilcoxon_p"] == 1.0  # no difference at all
    more = spill_study.against_scripted(
        {k: mean.get(k, 0.0) + 2000.0 + 100.0 * (k % 3) for k in range(40)}, scripted
    )
    assert more["n"] == 30  # only the seeds the scripted rows have
    assert more["difference_t"] == pytest.approx(2.1, abs=1e-9)
    assert more["wilcoxon_p"] < 1e-4
    with pytest.raises(ValueError, match="3 seeds"):
        spill_study.against_scripted({100: 1.0}, scripted)
