"""hislo-train with tiny budgets (PPO and SAC), the zoo file format, loading a saved
model and evaluating it deterministically, rl_zoo3 and RLlib smoke runs."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hislo_env.agents import training
from hislo_env.agents.learned import LearnedPolicy, algorithm_of

from hislo_env import ENV_ID
from hislo_env.cli import eval as ev
from hislo_env.evaluation.episode import make_env, run_episode

SHORT_ENV = {"n_passes": 1, "settle_time_limit_s": 1.0, "max_episode_steps": 60}
REPO = Path(__file__).resolve().parents[1]


def _tiny_zoo(tmp_path: Path, algo: str) -> Path:
    base = yaml.safe_load(training.default_config(algo).read_text())[ENV_ID]
    base.update(n_envs=2, n_timesteps=200, env_kwargs=SHORT_ENV)
    if algo == "ppo":
        base.update(n_steps=50, batch_size=50, n_epochs=1)
    else:
        base.update(learning_starts=50, buffer_size=1000, batch_size=32)
    path = tmp_path / f"{algo}.yaml"
    path.write_text(yaml.safe_dump({ENV_ID: base}))
    return path


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_embedded_zoo_files_parse(algo):
    hp = training.load_hyperparameters(training.default_config(algo), algo)
    assert hp.n_envs >= 1 and hp.n_timesteps >= 10_000
    assert hp.normalize is not None and hp.normalize["norm_obs"] is True
    assert "net_arch" in hp.algo_kwargs["policy_kwargs"]


def test_zoo_file_errors_name_the_problem(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"CartPole-v1": {"n_timesteps": 10}}))
    with pytest.raises(ValueError, match="no entry for 'hislo/GentleDump-v1'"):
        training.load_hyperparameters(path, "ppo")
    path.write_text(yaml.safe_dump({ENV_ID: {"n_timesteps": 10, "frame_stack": 4}}))
    with pytest.raises(ValueError, match="frame_stack"):
        training.load_hyperparameters(path, "ppo")
    path.write_text(yaml.safe_dump({ENV_ID: {"n_timesteps": 10, "policy_kwargs": "dict(net_arch=[64,"}}))
    with pytest.raises(ValueError, match="policy_kwargs"):
        training.load_hyperparameters(path, "ppo")
    with pytest.raises(ValueError, match="--algo"):
        training.load_hyperparameters(path, "dqn")


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_tiny_training_saves_a_model_that_evaluates_deterministically(tmp_path, algo):
    hp = training.load_hyperparameters(_tiny_zoo(tmp_path, algo), algo)
    run = tmp_path / "run"
    final = training.train(hp, run, seed=1, eval_freq=100, eval_episodes=1, checkpoint_freq=100, subproc=False, progress_bar=False)
    for rel in ("config.yaml", "final/model.zip", "final/vecnormalize.pkl", "final/model.json", "episodes.csv",
                "eval/evaluations.npz", "best/best_model.zip", "best/vecnormalize.pkl"):  # fmt: skip
        assert (run / rel).is_file(), rel
    resolved = yaml.safe_load((run / "config.yaml").read_text())
    assert resolved["algo"] == algo and resolved["seed"] == 1 and resolved["env_config"]["n_passes"] == 1
    assert algorithm_of(final) == algo.upper()
    policy = LearnedPolicy.load(final)
    assert policy.obs_rms is not None
    # A checkpoint has no sidecar: the algorithm comes from the zip, the statistics from
    # its own <prefix>_vecnormalize_<N>_steps.pkl.
    checkpoint = run / "checkpoints" / f"{algo}_100_steps.zip"
    assert not checkpoint.with_suffix(".json").exists()
    assert algorithm_of(checkpoint) == algo.upper()
    assert LearnedPolicy.load(checkpoint).obs_rms is not None
    env = make_env(SHORT_ENV)
    a = run_episode(env, policy, seed=5)
    b = run_episode(env, LearnedPolicy.load(final), seed=5)
    assert [r["release_rate_kg_s"] for r in a.step_records] == [r["release_rate_kg_s"] for r in b.step_records]
    assert a.total_reward == b.total_reward
    # hislo-eval takes the zip like a scripted policy.
    cfg = tmp_path / "short.yaml"
    cfg.write_text(yaml.safe_dump(SHORT_ENV))
    out = tmp_path / "eval.json"
    assert ev.main(["--policy", str(final), "--config", str(cfg), "--json", str(out), "--quiet"]) == 0
    assert json.loads(out.read_text())["policy"]["name"] == str(final)


def test_learned_policy_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such model"):
        LearnedPolicy.load(tmp_path / "missing.zip")
    bad = tmp_path / "bad.zip"
    bad.write_text("not a zip")
    with pytest.raises(ValueError, match="not a Stable-Baselines3 model"):
        algorithm_of(bad)


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("rl_zoo3") is None, reason="needs the train extra (rl_zoo3)")
def test_rl_zoo_trains_with_the_project_file(tmp_path):
    conf = _tiny_zoo(tmp_path, "ppo")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV_ID, "--gym-packages", "hislo_env",
           "-conf", str(conf), "-n", "100", "--eval-freq", "-1", "-f", str(tmp_path / "logs"), "--seed", "3",
           "--n-eval-envs", "1", "--vec-env", "dummy"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    models = list((tmp_path / "logs").rglob("*.zip"))
    assert models, proc.stdout[-2000:]
    policy = LearnedPolicy.load(models[0])
    assert policy.obs_rms is not None  # the zoo's vecnormalize.pkl was found beside it


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs the distributed extra (ray[rllib])")
def test_rllib_ppo_trains_on_a_local_ray_with_two_env_runners(tmp_path):
    import ray
    from hislo_env.agents import rllib_ppo

    ray.init(num_cpus=3, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
    try:
        history = rllib_ppo.train(1, tmp_path / "ckpt", env_config=SHORT_ENV, env_runners=2, train_batch=120, minibatch=60, epochs=1)
    finally:
        ray.shutdown()
    assert history[0]["env_steps"] >= 120
    assert any((tmp_path / "ckpt").iterdir())
