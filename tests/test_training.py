"""hislo-train with tiny budgets (PPO and SAC), the zoo file format, loading a saved
model and evaluating it deterministically, rl_zoo3 and RLlib smoke runs."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import hislo_env
from hislo_env import ENV_ID
from hislo_env.agents import training
from hislo_env.agents.learned import LearnedPolicy, algorithm_of
from hislo_env.cli import eval as ev
from hislo_env.envs import make_gentle_dump
from hislo_env.envs.contract import ActionLimits
from hislo_env.evaluation.episode import run_episode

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


def _train_fast(tmp_path: Path, algo: str, run: Path, seed: int, eval_episodes: int = 1, **kwargs):
    """A tiny `training.train` run on the fast tier's batch, in this process."""
    hp = training.load_hyperparameters(_tiny_zoo(tmp_path, algo), algo)
    return hp, training.train(
        hp,
        run,
        seed=seed,
        eval_freq=100,
        eval_episodes=eval_episodes,
        checkpoint_freq=100,
        subproc=False,
        progress_bar=False,
        tier="fast",
        **kwargs,
    )


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_embedded_zoo_files_parse(algo):
    hp = training.load_hyperparameters(training.default_config(algo), algo)
    assert hp.n_envs >= 1 and hp.n_timesteps >= 10_000
    assert hp.normalize is not None and hp.normalize["norm_obs"] is True
    assert "net_arch" in hp.algo_kwargs["policy_kwargs"]


def test_zoo_file_errors_name_the_problem(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"CartPole-v1": {"n_timesteps": 10}}))
    with pytest.raises(ValueError, match="no entry for 'hislo/GentleDump-v2'"):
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
    result = training.train(
        hp,
        run,
        seed=1,
        eval_freq=100,
        eval_episodes=1,
        checkpoint_freq=100,
        subproc=False,
        progress_bar=False,
    )
    final = result.model
    assert result.interrupted_by is None and result.num_timesteps == 200
    for rel in (
        "config.yaml",
        "final/model.zip",
        "final/vecnormalize.json",
        "final/vecnormalize.pkl",
        "final/model.json",
        "episodes.csv",
        "eval/evaluations.npz",
        "best/best_model.zip",
        "best/vecnormalize.json",
        "state/model.zip",
        "state/state.json",
    ):
        assert (run / rel).is_file(), rel
    resolved = yaml.safe_load((run / "config.yaml").read_text())
    assert resolved["algo"] == algo and resolved["seed"] == 1 and resolved["env_config"]["n_passes"] == 1
    assert algorithm_of(final) == algo.upper()
    policy = LearnedPolicy.load(final)
    assert policy.obs_rms is not None
    # A checkpoint has no sidecar of its own: the algorithm comes from the zip, the
    # statistics from its own <prefix>_vecnormalize_<N>_steps.json.
    checkpoint = run / "checkpoints" / f"{algo}_100_steps.zip"
    assert not checkpoint.with_suffix(".json").exists()
    assert (run / "checkpoints" / f"{algo}_vecnormalize_100_steps.json").is_file()
    assert algorithm_of(checkpoint) == algo.upper()
    assert LearnedPolicy.load(checkpoint).obs_rms is not None
    env = make_gentle_dump(SHORT_ENV)
    a = run_episode(env, policy, seed=5)
    b = run_episode(env, LearnedPolicy.load(final), seed=5)
    assert [r["release_rate_kg_s"] for r in a.step_records] == [
        r["release_rate_kg_s"] for r in b.step_records
    ]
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
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        ENV_ID,
        "--gym-packages",
        "hislo_env",
        "-conf",
        str(conf),
        "-n",
        "100",
        "--eval-freq",
        "-1",
        "-f",
        str(tmp_path / "logs"),
        "--seed",
        "3",
        "--n-eval-envs",
        "1",
        "--vec-env",
        "dummy",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    models = list((tmp_path / "logs").rglob("*.zip"))
    assert models, proc.stdout[-2000:]
    # The zoo's files are pickles: refused by default, read when trusted (our own run).
    with pytest.raises(ValueError, match="trust-pickle"):
        LearnedPolicy.load(models[0])
    policy = LearnedPolicy.load(models[0], trust_pickle=True)
    assert policy.obs_rms is not None  # the zoo's vecnormalize.pkl was found beside it


@pytest.mark.slow
@pytest.mark.skipif(
    importlib.util.find_spec("ray") is None, reason="needs the distributed extra (ray[rllib])"
)
def test_rllib_ppo_trains_on_a_local_ray_with_two_env_runners(tmp_path):
    import ray

    from hislo_env.agents import rllib_ppo

    ray.init(num_cpus=3, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
    try:
        history = rllib_ppo.train(
            1, tmp_path / "ckpt", env_config=SHORT_ENV, env_runners=2, train_batch=120, minibatch=60, epochs=1
        )
    finally:
        ray.shutdown()
    assert history[0]["env_steps"] >= 120
    assert any((tmp_path / "ckpt").iterdir())


def _train_command(tmp_path: Path, algo: str, run: Path, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "hislo_env.cli.train",
        "--algo",
        algo,
        "--config",
        str(_tiny_zoo(tmp_path, algo)),
        "--run",
        str(run),
        "--no-progress",
        "--state-every-min",
        "0.002",
        "--eval-freq",
        "100",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "100",
        "--env",
        "full",  # the CLI's default is the fast tier; these runs test the full env's path
        *extra,
    ]


def _wait_for_state(run: Path, proc: subprocess.Popen, at_least: int, timeout_s: float = 600.0) -> int:
    import time

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        state = run / "state" / "state.json"
        if state.is_file():
            try:
                steps = json.loads(state.read_text())["num_timesteps"]
            except (json.JSONDecodeError, KeyError):
                steps = -1
            if steps >= at_least:
                return steps
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.5)
    raise AssertionError("no state saved in time")


@pytest.mark.parametrize("algo", ["ppo", pytest.param("sac", marks=pytest.mark.slow)])
def test_a_killed_run_resumes_to_the_same_step_count(tmp_path, algo):
    """SIGKILL mid-run (nothing to catch), then --resume: the run ends at the step count
    an uninterrupted run ends at, with a loadable model, its episodes up to the state
    kept once, and the held-out evaluations of before the kill kept."""
    import signal

    run = tmp_path / "run"
    proc = subprocess.Popen(
        _train_command(tmp_path, algo, run, "--no-subproc"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    saved = _wait_for_state(run, proc, at_least=100)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert saved < 200
    done = subprocess.run(
        [sys.executable, "-m", "hislo_env.cli.train", "--resume", str(run), "--no-progress", "--no-subproc"],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"at step {saved} of 200" in done.stdout
    meta = json.loads((run / "final" / "model.json").read_text())
    assert meta["timestep"] == 200
    policy = LearnedPolicy.load(run / "final" / "model.zip")
    assert policy.model.num_timesteps == 200 and policy.obs_rms is not None
    steps = [int(r.split(",")[0]) for r in (run / "episodes.csv").read_text().splitlines()[1:]]
    assert steps == sorted(steps)  # no episode logged twice
    evaluations = np.load(run / "eval" / "evaluations.npz")
    assert (
        list(evaluations["timesteps"]) == sorted(set(evaluations["timesteps"]))
        and evaluations["timesteps"][-1] == 200
    )
    assert "resumed at step" in (run / "resumes.log").read_text()
    cost = json.loads((run / "training_cost.json").read_text())  # the resumed invocation's cost
    assert cost["env_steps"] == 200 and cost["invocations"][0]["steps_from"] == saved
    assert cost["env_steps_played"] == 200 - saved and cost["env_steps_per_s"] > 0


def test_sigterm_saves_the_state_and_exits_with_one_line(tmp_path):
    import signal

    run = tmp_path / "run"
    proc = subprocess.Popen(
        _train_command(tmp_path, "sac", run),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    _wait_for_state(run, proc, at_least=60)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 143, err[-2000:]
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[-1].startswith("hislo-train: SIGTERM") and "--resume" in lines[-1]
    assert "Traceback" not in err
    for name in ("model.zip", "vecnormalize.json", "replay_buffer.npz", "rng.npz", "state.json"):
        assert (run / "state" / name).is_file(), name
    state = json.loads((run / "state" / "state.json").read_text())
    assert f"state at step {state['num_timesteps']} saved" in lines[-1]  # the message tells the saved step
    with np.load(run / "state" / "replay_buffer.npz") as buf:
        # The buffer holds exactly the transitions of the saved steps (2 envs per row).
        assert int(buf["pos"]) * 2 == state["num_timesteps"]
    # The same command again does not overwrite the run.
    again = subprocess.run(
        _train_command(tmp_path, "sac", run), capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert again.returncode == 2 and "--resume" in again.stderr and "--overwrite" in again.stderr


def test_preference_conditioned_training_on_the_fast_tier(tmp_path):
    """hislo-train --env fast --preference: the batched fast tier with a per-episode time price;
    the saved model records the range, observes the price it is told, and evaluates on the full env."""
    run = tmp_path / "run"
    _, result = _train_fast(tmp_path, "ppo", run, seed=2, eval_episodes=2, preference=(0.1, 2.0))
    assert result.interrupted_by is None
    resolved = yaml.safe_load((run / "config.yaml").read_text())
    assert resolved["tier"] == "fast" and resolved["preference_time_cost_per_s"] == [0.1, 2.0]
    assert resolved["env_id"] == hislo_env.FAST_ENV_ID
    policy = LearnedPolicy.load(result.model)
    assert policy.preference == (0.1, 2.0)
    assert (
        policy.model.observation_space.shape[0] == make_gentle_dump(SHORT_ENV).observation_space.shape[0] + 1
    )
    with pytest.raises(ValueError, match="range"):
        policy.with_time_cost(5.0)
    env = make_gentle_dump(SHORT_ENV)
    cheap = run_episode(env, LearnedPolicy.load(result.model).with_time_cost(0.1), seed=5)
    dear = run_episode(env, LearnedPolicy.load(result.model).with_time_cost(2.0), seed=5)
    assert cheap.steps > 0 and dear.steps > 0
    # The price reaches the policy: its first action differs between the two prices.
    obs, _ = env.reset(seed=5)
    limits = ActionLimits.of(env)
    assert not np.array_equal(
        LearnedPolicy.load(result.model).with_time_cost(0.1).act(obs, limits),
        LearnedPolicy.load(result.model).with_time_cost(2.0).act(obs, limits),
    )
    # A model without a price refuses one.
    with pytest.raises(ValueError, match="not preference-conditioned"):
        LearnedPolicy(policy.model).with_time_cost(0.5)


def test_the_fast_tiers_training_files_are_the_defaults_there():
    """hislo-train's default tier is the fast one, whose files batch many envs; both load."""
    for algo in ("ppo", "sac"):
        path = training.default_config(algo, "fast")
        assert path.name == f"{algo}_fast.yaml"
        hp = training.load_hyperparameters(path, algo, training.hyperparameter_ids("fast"))
        assert hp.n_envs >= 8
    assert training.default_config("sac").name == "sac.yaml"
    with pytest.raises(ValueError, match="tier"):
        training.default_config("sac", "medium")


def test_fine_tuning_starts_from_the_source_models_weights_and_statistics(tmp_path):
    """hislo-train --init-from: a fresh model (another seed, so other initial weights) gets
    the source's weights, SAC's entropy coefficient and the observation statistics exactly;
    a model of another algorithm or a missing file is refused by name."""
    import copy

    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from hislo_env.agents import sb3_files

    hp, first = _train_fast(tmp_path, "sac", tmp_path / "a", seed=1)
    env = VecNormalize(training._vec_env(hp.env_kwargs, 2, 9, False, "full", None), **hp.normalize)
    model = sb3.SAC(hp.policy, env, seed=5, **copy.deepcopy(hp.algo_kwargs))
    src = sb3_files.load_model(first.model, "sac", fresh=model)
    before = copy.deepcopy(model.policy.state_dict())
    training._initialise_from(model, env, first.model, hp, "cpu")
    after, want = model.policy.state_dict(), src.policy.state_dict()
    assert any(not torch.equal(before[k], want[k]) for k in want)  # it was different before
    assert all(torch.equal(after[k], want[k]) for k in want)
    assert model.log_ent_coef.item() == src.log_ent_coef.item()
    stats = sb3_files.load_normalization(first.model.parent / "vecnormalize.json")
    np.testing.assert_array_equal(env.obs_rms.mean, stats["obs_rms"]["mean"])
    env.close()
    with pytest.raises(training.InitFromError, match="sac model"):
        training.check_init_from(first.model, "ppo")
    with pytest.raises(training.InitFromError, match="no model file"):
        training.check_init_from(tmp_path / "nothing.zip", "sac")


def test_domain_randomised_training_records_its_spec_and_refuses_what_the_tier_cannot(tmp_path, capsys):
    """hislo-train --randomize: the run's envs draw conditions from the spec (the fast tier's
    batch holds it), config.yaml records it; the fast tier refuses a spec with ground or
    truck ranges before any work, naming them."""
    from hislo_env.cli import train as cli

    run = tmp_path / "run"
    hp, _ = _train_fast(tmp_path, "ppo", run, seed=0, randomize="material")
    assert yaml.safe_load((run / "config.yaml").read_text())["randomize"] == "material"
    venv = training._vec_env(hp.env_kwargs, 2, 0, False, "fast", None, "material")
    assert venv.venv.batch.randomize is not None
    venv.close()
    bad = tmp_path / "bad"
    assert cli.main(["--algo", "ppo", "--env", "fast", "--randomize", "default", "--run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--randomize" in err and "ground" in err and not bad.exists()


def test_fast_tier_config_reaches_the_batch_and_the_record(tmp_path, capsys):
    """hislo-train --fast: the run's batch (and its eval batch) use that fast-tier config,
    config.yaml records it for --resume; a bad name, or --fast with --env full, is refused
    before any work, naming the option."""
    from hislo_env.cli import train as cli

    run = tmp_path / "run"
    hp, _ = _train_fast(tmp_path, "ppo", run, seed=0, fast_config="logistic_spill")
    assert yaml.safe_load((run / "config.yaml").read_text())["fast_config"] == "logistic_spill"
    assert training.resume_settings(run)["fast_config"] == "logistic_spill"
    venv = training._vec_env(hp.env_kwargs, 2, 0, False, "fast", None, None, "logistic_spill")
    assert venv.venv.batch.sim.fast.spill_model == "logistic"
    venv.close()
    default = training._vec_env(hp.env_kwargs, 2, 0, False, "fast")
    assert default.venv.batch.sim.fast.spill_model == "impact_speed"
    default.close()
    with pytest.raises(ValueError, match="fast_config"):
        training._vec_env(hp.env_kwargs, 1, 0, False, "full", None, None, "logistic_spill")
    bad = tmp_path / "bad"
    assert cli.main(["--algo", "ppo", "--env", "fast", "--fast", "no_such_config", "--run", str(bad)]) == 2
    assert "--fast" in capsys.readouterr().err and not bad.exists()
    with pytest.raises(SystemExit):
        cli.main(["--algo", "ppo", "--env", "full", "--fast", "logistic_spill", "--run", str(bad)])
