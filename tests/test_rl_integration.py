"""What an RL researcher's tooling does with the envs: SB3's make_vec_env, gymnasium's
vector-env conventions (a seed per env, one action row per env), reset options that are
read or refused, FastVecEnv's SB3 options and reset infos, and rl-zoo's folder layout."""

import gymnasium as gym
import numpy as np
import pytest

import hislo_env  # noqa: F401  (registers the envs)
from hislo_env.agents.fast_vec import FastVecEnv
from hislo_env.agents.learned import find_vecnormalize

FAST = "hislo/GentleDumpFast-v2"


def test_sb3_make_vec_env_builds_the_fast_tier():
    """SB3 asks for render_mode="rgb_array" and falls back on a TypeError."""
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(FAST, n_envs=2, seed=0)
    obs = venv.reset()
    assert obs.shape == (2, 16)
    with pytest.raises(ValueError, match="nothing to render"):
        gym.make(FAST, render_mode="rgb_array")


def test_vector_env_takes_a_seed_per_env_and_one_action_row_per_env():
    env = gym.make_vec(FAST, num_envs=3, vectorization_mode="vector_entry_point")
    by_list, _ = env.reset(seed=[5, 6, 7])
    by_int, _ = env.reset(seed=5)
    assert np.array_equal(by_list, by_int)  # env k of seed s plays seed s + k
    drawn, _ = env.reset(seed=[None, 6, None])
    assert np.array_equal(drawn[1], by_int[1])
    for bad in (np.zeros((4, 2)), np.zeros(6), np.zeros((1, 2))):
        with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
            env.step(bad)
    env.close()


@pytest.mark.parametrize(
    "make",
    [lambda: gym.make(FAST), lambda: gym.make_vec(FAST, num_envs=2, vectorization_mode="vector_entry_point")],
)
def test_unknown_reset_options_are_refused(make):
    env = make()
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['condition'\]"):
        env.reset(seed=0, options={"condition": {"initial_payload_kg": 5e4}})
    with pytest.raises(ValueError, match="preference-conditioned wrapper"):
        env.reset(seed=0, options={"time_cost_per_s": 5.0})
    env.close()


def test_fast_vec_env_passes_sb3_options_and_fills_reset_infos():
    plain = FastVecEnv(2)
    plain.set_options({"conditions": {"initial_payload_kg": 5e4}})
    with pytest.raises(ValueError, match="randomize"):
        plain.reset()  # a batch without randomize cannot size an initial payload: said, not ignored
    venv = FastVecEnv(3, randomize="material")
    venv.seed(5)
    first = venv.reset()
    assert all("condition_initial_payload_kg" in info for info in venv.reset_infos)
    venv.set_options(
        [{"conditions": {"initial_payload_kg": 5e4}}, {}, {"conditions": {"initial_payload_kg": 5e4}}]
    )
    venv.seed(5)
    venv.reset()
    assert venv.reset_infos[0]["mass_initial_kg"] == venv.reset_infos[2]["mass_initial_kg"] == 5e4
    venv.seed(5)
    assert np.array_equal(venv.reset(), first)  # the options held for one reset only
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        venv.step(np.zeros((2, 2)))


@pytest.mark.parametrize("env_id", [hislo_env.ENV_ID, FAST])
def test_rl_zoo_statistics_are_found_for_either_tier(tmp_path, env_id):
    model = tmp_path / f"{env_id.replace('/', '-')}.zip"
    model.write_bytes(b"")
    stats = tmp_path / env_id.replace("/", "-") / "vecnormalize.pkl"
    stats.parent.mkdir()
    stats.write_bytes(b"")
    assert find_vecnormalize(model) == stats


def test_rllib_creates_the_fast_tier_and_refuses_a_bad_fast_config(capsys):
    """hislo-rllib --env fast: each env runner builds GentleDumpFast with its TimeLimit and the
    fast-tier config named in the env config; a bad name fails before Ray starts."""
    from gymnasium.wrappers import TimeLimit

    from hislo_env.agents.rllib_ppo import fast_env_creator
    from hislo_env.cli import rllib

    env = fast_env_creator({"n_passes": 1, "fast": "slope"})
    assert isinstance(env, TimeLimit) and env.unwrapped.fast_cfg.landing_model == "slope"
    assert env.unwrapped.cfg.n_passes == 1
    assert rllib.main(["--env", "fast", "--fast", "no_such_config", "--iterations", "1"]) == 2
    assert "no_such_config" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        rllib.main(["--fast", "slope"])  # --fast without --env fast
