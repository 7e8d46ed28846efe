"""bench/fidelity_floor.py: the fast tier given another episode's lumps plays exactly those
lumps (and keeps its mass ledger), and the error arithmetic (the run itself, 200 full-env
episodes, is ``python bench/fidelity_floor.py``)."""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hislo_env
from hislo_env.evaluation import fidelity

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from fidelity_floor import PANELS, _inject, errors, figure, full_episode  # noqa: E402


def _lumps(pass_kg: float, rng: np.random.Generator) -> np.ndarray:
    """A pass of (mass, radius, x, y offset) rows: 40 lumps whose masses add up to the pass."""
    m = rng.uniform(0.5, 1.5, 40)
    m *= pass_kg / m.sum()
    r = 0.25 + 0.1 * rng.uniform(size=40)
    off = rng.uniform(-0.5, 0.5, (40, 2))
    return np.column_stack((m, r, off))


def test_injected_lumps_are_the_ones_the_fast_tier_launches():
    env = gym.make(hislo_env.FAST_ENV_ID)
    sim = env.unwrapped.sim.batch
    rng = np.random.default_rng(3)
    pass_kg = sim.shovel.pass_mass_kg
    record = {p: (np.array([5.0 + 0.1 * p, 0.05]), _lumps(pass_kg, rng)) for p in range(2)}
    _inject(sim, record)
    launched = []
    launch = sim._launch

    def watch(idx, plan):
        before = sim.next_lump[0]
        launch(idx, plan)
        p = int(sim.pass_index[0])
        for k in range(before, sim.next_lump[0]):
            launched.append((p, k, sim.lump_m[0, k], sim.lump_r[0, k], *sim.lump_off[0, k]))
        assert np.array_equal(sim.spot_m[0], record[p][0])

    sim._launch = watch
    obs, info = env.reset(seed=5)
    assert sim.lump_cum[0, 39] == pass_kg and np.isinf(
        sim.lump_cum[0, 40]
    )  # the pass ends with the 40th lump
    done = False
    actor = fidelity.actor_for("impulse", 5)
    actor.reset()
    while not done:
        obs, _, terminated, truncated, info = env.step(actor.act(obs, env.unwrapped.action_limits))
        done = terminated or truncated
        assert info["mass_total_kg"] == pytest.approx(info["mass_dug_kg"], rel=1e-12)
    # every injected lump of both passes left the door, in order, with its size and place
    for p in range(2):
        got = np.array([row[2:] for row in launched if row[0] == p])
        assert [row[1] for row in launched if row[0] == p] == list(range(40))
        assert np.array_equal(got, record[p][1])
    assert info["mass_dug_kg"] == pytest.approx(2 * pass_kg)


def test_a_fast_tier_without_injection_draws_its_own_lumps():
    env = gym.make(hislo_env.FAST_ENV_ID)
    sim = env.unwrapped.sim.batch
    env.reset(seed=5)
    own = sim.lump_m[0].copy()
    record = {0: (np.zeros(2), _lumps(sim.shovel.pass_mass_kg, np.random.default_rng(1)))}
    _inject(sim, record)
    env.reset(seed=5)
    assert not np.array_equal(sim.lump_m[0], own)
    assert np.count_nonzero(sim.lump_m[0]) == 40


def _row(policy, seed, value):
    return {"policy": policy, "seed": seed, "seat_vdv_total": value}


def test_errors_of_exact_scaled_and_mean_predictions():
    full = [_row("a", s, v) for s, v in enumerate([1.0, 2.0, 3.0])] + [
        _row("b", s, v) for s, v in enumerate([2.0, 4.0, 6.0])
    ]
    same = errors(full, full, "seat_vdv_total")
    assert same["episode_error"] == 0.0 and same["deviation_correlation"] == pytest.approx(1.0)
    scaled = errors(full, [dict(r, seat_vdv_total=1.1 * r["seat_vdv_total"]) for r in full], "seat_vdv_total")
    assert scaled["episode_error"] == pytest.approx(0.1)
    # a policy's mean as the prediction: |2 - 1| / 1, 0, |2 - 3| / 3 (b: twice a, relatively the same)
    assert same["full_means_as_prediction_error"] == pytest.approx((1.0 + 0.0 + 1 / 3) / 3)
    mirror = {"a": 4.0, "b": 8.0}  # each value reflected about its policy's mean
    flipped = [dict(r, seat_vdv_total=mirror[r["policy"]] - r["seat_vdv_total"]) for r in full]
    assert errors(full, flipped, "seat_vdv_total")["deviation_correlation"] == pytest.approx(-1.0)


def test_figure_of_stored_rows(tmp_path):
    rng = np.random.default_rng(0)
    full = [
        {"policy": p, "seed": k, "seat_vdv_total": v, "bed_force_peak_n": 1e6 * v}
        for p in ("a", "b")
        for k, v in enumerate(rng.uniform(1.0, 3.0, 4))
    ]
    rows = {"full": full} | {key: [dict(r) for r in full] for key, _ in PANELS}
    out = tmp_path / "floor.png"
    figure(rows, str(out))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_full_envs_recorded_lumps_are_its_passes():
    row, record = full_episode(("impulse", 2, 0.0))
    env = gym.make(hislo_env.ENV_ID)
    sim = env.unwrapped.sim
    half = np.array([sim.shovel.door_length_m, sim.shovel.door_width_m]) / 2
    assert sorted(record) == [0, 1]
    for spot, lumps in record.values():
        assert lumps[:, 0].sum() == pytest.approx(sim.shovel.pass_mass_kg, rel=1e-9)  # every lump of the pass
        # places in the door opening, about the pass's own spot
        assert np.all(np.abs(lumps[:, 2:4]) <= half - lumps[:, 1:2] + 1e-9)
        assert np.all(np.abs(spot - [sim.truck.layout.payload_cg_x_m, 0.0]) <= sim.shovel.spot_noise_m)
    assert not np.array_equal(record[0][0], record[1][0])  # each pass is spotted anew
    # the recording does not change the episode
    assert row == pytest.approx(fidelity.summary(env, "impulse", 2) | {"wall_s": row["wall_s"]})
