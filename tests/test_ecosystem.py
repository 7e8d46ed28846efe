"""What an RL researcher tries first: CleanRL's single-file PPO, and offline-RL datasets
in Minari's format (issue 14, items 10 and 12)."""

import importlib.util
import json

import gymnasium as gym
import numpy as np
import pytest

SHORT_ENV = {"n_passes": 1, "settle_time_limit_s": 1.0, "max_episode_steps": 20}


def test_cleanrl_upstream_call_fails_on_gymnasium_1_and_the_shipped_example_trains(
    tmp_path, monkeypatch, capsys
):
    import hislo_env  # noqa: F401
    from hislo_env.agents import cleanrl_ppo

    # CleanRL HEAD's call, which fails before it reaches the env on Gymnasium >= 1.0:
    env = gym.make("hislo/GentleDump-v2", config=SHORT_ENV)
    with pytest.raises(TypeError):
        gym.wrappers.TransformObservation(env, lambda obs: np.clip(obs, -10, 10))
    monkeypatch.chdir(tmp_path)
    argv = [
        "--total-timesteps",
        "96",
        "--num-steps",
        "24",
        "--num-minibatches",
        "2",
        "--update-epochs",
        "1",
        "--env-config",
        json.dumps(SHORT_ENV),
        "--save-model",
        "true",
        "--seed",
        "3",
    ]
    assert cleanrl_ppo.main(argv) == 0
    out = capsys.readouterr().out
    assert "episodic_return=" in out and "SPS:" in out  # episodes ended and were logged
    models = list((tmp_path / "runs").rglob("*.cleanrl_model"))
    assert len(models) == 1
    import torch

    state = torch.load(models[0], weights_only=True)
    assert "actor_logstd" in state and np.all(np.isfinite(state["actor_logstd"].numpy()))


@pytest.mark.skipif(importlib.util.find_spec("minari") is None, reason="needs the datasets extra (minari)")
def test_hislo_dataset_writes_a_minari_dataset_that_rebuilds_the_env_and_replays(tmp_path, monkeypatch):
    import minari

    from hislo_env.cli import dataset

    cfg = tmp_path / "short.yaml"
    cfg.write_text(json.dumps(SHORT_ENV))
    argv = [
        "--id",
        "hislo/test-scripted-v0",
        "--policy",
        "impulse",
        "--policy",
        "constant:rate_fraction=0.5,height_m=3",
        "--episodes",
        "2",
        "--seed",
        "7",
        "--config",
        str(cfg),
        "--root",
        str(tmp_path / "minari"),
        "--record-infos",
        "--quiet",
    ]
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    assert dataset.main(argv) == 0
    ds = minari.load_dataset("hislo/test-scripted-v0")
    assert ds.total_episodes == 4
    meta = ds.storage.metadata
    assert "impulse; constant" in meta["algorithm_name"] and any(
        r.startswith("mujoco==") for r in meta["requirements"]
    )
    env = ds.recover_environment()
    assert env.unwrapped.cfg.n_passes == 1 and env.spec.max_episode_steps == 20
    episodes = list(ds.iterate_episodes())
    assert [ep.id for ep in episodes] == [0, 1, 2, 3]
    ep = episodes[3]  # constant policy, second seed (8)
    assert ep.infos["seat_vdv"].shape == (ep.observations.shape[0], 4)
    obs, _ = env.reset(seed=8)
    assert np.array_equal(obs, ep.observations[0])
    for action, recorded, reward in zip(ep.actions, ep.observations[1:], ep.rewards, strict=True):
        obs, r, *_ = env.step(action)
        assert np.array_equal(obs, recorded) and r == pytest.approx(reward, abs=0)
    # Same id again: a clear error, nothing overwritten.
    assert dataset.main(argv) == 2


@pytest.mark.skipif(importlib.util.find_spec("minari") is None, reason="needs the datasets extra (minari)")
def test_hislo_dataset_refuses_a_bad_target_before_any_episode(tmp_path, monkeypatch, capsys):
    from hislo_env.cli import dataset
    from hislo_env.evaluation import dataset as builder

    played = []

    def no_episode(*args, **kwargs):  # an episode played before the refusal is a failure
        played.append(args)
        raise AssertionError("an episode ran before the target was checked")

    monkeypatch.setattr(builder, "_episode", no_episode)
    root = tmp_path / "minari"
    base = ["--policy", "impulse", "--episodes", "1", "--root", str(root), "--quiet"]
    assert dataset.main(["--id", "badid", *base]) == 2
    assert "[namespace/]name-vN" in capsys.readouterr().err
    (root / "hislo" / "taken-v0").mkdir(parents=True)
    assert dataset.main(["--id", "hislo/taken-v0", *base]) == 2
    assert "exists already" in capsys.readouterr().err
    if importlib.util.find_spec("h5py") is None:
        assert dataset.main(["--id", "hislo/fresh-v0", "--data-format", "hdf5", *base]) == 2
        assert "needs h5py" in capsys.readouterr().err
    assert not played and not (root / "badid").exists() and not (root / "hislo" / "fresh-v0").exists()
