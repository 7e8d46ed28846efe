"""The full env's compiled kernels (`hislo_env.simulation._kernels`: the door's test for a
free place, the pile's ceiling and column look-up; `hislo_env.iso2631._kernels.sosfilt`)
give their numpy (scipy) forms' results: each on its own, and whole episodes bit for bit."""

import gymnasium as gym
import numpy as np
import pytest

import hislo_env
from hislo_env.agents.scripted import make_policy
from hislo_env.iso2631 import _kernels as iso_kernels
from hislo_env.simulation import _kernels

pytestmark = pytest.mark.skipif(_kernels.first_clear is None, reason="numba is not installed")


def test_the_doors_compiled_test_for_a_free_place_is_the_numpy_one():
    """Mid-dump (lumps in flight under the door and on the heap), random candidate places
    at heights through the stream: the same first clear candidate, or none, every time."""
    env = gym.make(hislo_env.ENV_ID, n_passes=1)
    env.reset(seed=1)
    sim = env.unwrapped.sim
    rng = np.random.default_rng(0)
    outcomes = {"clear": 0, "blocked": 0}
    most_active = most_flying = 0
    for _ in range(40):
        *_, terminated, _, _ = env.step(np.array([1.0, 1.0]))  # full rate from the top
        if terminated:
            break
        t = float(sim.data.time)
        most_active = max(most_active, len(sim.material.active))
        most_flying = max(most_flying, len(sim.material.flying))
        zs = [p[2] for p in sim.material.flying_positions(t)[0][:6]] + [float(rng.uniform(2.0, 9.0))]
        for z in zs:
            for radius in (0.2, 0.6):
                xy = sim.dipper.candidate_positions(rng, radius, 30)
                k = sim._first_clear(xy, z, radius, t)
                assert k == sim._first_clear_numpy(xy, z, radius, t)
                outcomes["clear" if k >= 0 else "blocked"] += 1
    assert most_active > 10 and most_flying > 3  # lumps of both kinds were in the way
    assert min(outcomes.values()) > 10  # both answers were tested


def _episode(policy: str, seed: int, **params):
    env = gym.make(hislo_env.ENV_ID, n_passes=1)
    pol = make_policy(policy, **params) if policy != "random" else None
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    trace, done = [obs], False
    while not done:
        a = pol.act(obs, env.unwrapped.action_limits) if pol else rng.uniform(-1, 1, 2).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        done = term or trunc
        d = env.unwrapped.sim.data
        values = [np.asarray(v, dtype=float).ravel() for v in info.values() if not isinstance(v, str)]
        trace += [obs, np.array([r]), *values, d.qpos.copy(), d.qvel.copy(), d.sensordata.copy()]
    return trace, info


@pytest.mark.parametrize(("policy", "seed", "params"), [("impulse", 1, {}), ("random", 5, {})])
def test_episodes_with_the_compiled_kernels_are_the_numpy_forms_bit_for_bit(
    monkeypatch, policy, seed, params
):
    compiled, info = _episode(policy, seed, **params)
    assert info["mass_body_kg"] > 50e3  # a pass went in
    for module, name in [
        (_kernels, "first_clear"),
        (_kernels, "ceiling"),
        (_kernels, "column_indices"),
        (iso_kernels, "sosfilt"),
    ]:
        monkeypatch.setattr(module, name, None)
    reference, _ = _episode(policy, seed, **params)
    assert len(compiled) == len(reference)
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(compiled, reference, strict=True))
