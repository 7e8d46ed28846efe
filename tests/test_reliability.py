"""Reliability: no code from data files, strict configs and parameters, clear errors,
headless rendering, streaming hislo-wbv (issue 14). Each test names what a user saw."""

import base64
import json
import pickle
import shutil
import time
import tracemalloc
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from hislo_env import ENV_ID
from hislo_env.agents import kwargs_syntax, sb3_files, training
from hislo_env.agents.learned import LearnedPolicy
from hislo_env.config import loader, yaml_io
from hislo_env.envs import GentleDumpEnv
from hislo_env.envs.gentle_dump import default_config
from hislo_env.evaluation.results import dumps

REPO = Path(__file__).resolve().parents[1]
AGENT = REPO / "agents" / "trained" / "sac_gentle_dump.zip"
# the committed agents: the fine-tuned SAC (the first release's) and PPO seed 2 on the fast tier (the best)
AGENTS = (AGENT, REPO / "agents" / "trained" / "ppo" / "ppo_gentle_dump.zip")
SHORT_ENV = {"n_passes": 1, "settle_time_limit_s": 1.0, "max_episode_steps": 60}


# ------------------------------------------------------------------ code from data files
class _Marker:
    """Unpickling this creates a file: the proof that loading ran code."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (Path.touch, (Path(self.path),))


def test_policy_kwargs_are_read_as_data_not_run(tmp_path):
    marker = tmp_path / "marker"
    text = f"nn.init.torch.os.system('touch {marker}') or dict()"
    with pytest.raises(ValueError, match="not allowed"):
        kwargs_syntax.parse(text)
    cfg = tmp_path / "evil.yaml"
    cfg.write_text(yaml.safe_dump({ENV_ID: {"n_timesteps": 10, "policy_kwargs": text}}))
    with pytest.raises(ValueError, match="policy_kwargs"):
        training.load_hyperparameters(cfg, "ppo")
    assert not marker.exists()
    for bad in (
        '__import__("os")',
        "dict(**x)",
        "nn.Module",
        "[].__class__",
        "lambda: 1",
        "dict(a=open('f'))",
    ):
        with pytest.raises(ValueError):
            kwargs_syntax.parse(bad)
    # What the zoo files write still reads, and a YAML mapping with class names too.
    import torch

    parsed = kwargs_syntax.parse(
        "dict(net_arch=dict(pi=[64, 64], vf=[64]), activation_fn=nn.Tanh, log_std_init=-0.5)"
    )
    assert parsed == {
        "net_arch": {"pi": [64, 64], "vf": [64]},
        "activation_fn": torch.nn.Tanh,
        "log_std_init": -0.5,
    }
    assert (
        kwargs_syntax.from_yaml({"net_arch": [8], "activation_fn": "nn.ReLU"})["activation_fn"]
        is torch.nn.ReLU
    )
    assert kwargs_syntax.to_data(parsed)["activation_fn"] == "nn.Tanh"


def _zip_with(tmp_path: Path, name: str, replace: dict) -> Path:
    """A copy of the committed agent with some ``data`` entries replaced."""
    out = tmp_path / name
    with zipfile.ZipFile(AGENT) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.namelist():
            payload = src.read(item)
            if item == "data":
                data = json.loads(payload)
                data.update(replace)
                payload = json.dumps(data).encode()
            dst.writestr(item, payload)
    return out


def test_a_model_zip_is_loaded_without_unpickling(tmp_path):
    marker = tmp_path / "marker"
    evil = {
        ":type:": "<class 'dict'>",
        ":serialized:": base64.b64encode(pickle.dumps(_Marker(marker))).decode(),
    }
    path = _zip_with(tmp_path, "evil.zip", {"policy_kwargs": evil})
    shutil.copy(AGENT.parent / "vecnormalize.json", tmp_path / "vecnormalize.json")
    with pytest.raises(sb3_files.UnsafeModelError, match="--trust-pickle"):
        LearnedPolicy.load(path)
    assert not marker.exists()
    # A pickled policy class from a module off the allow-list is refused by name.
    path = _zip_with(
        tmp_path,
        "evil2.zip",
        {"policy_class": {**evil, "__module__": "os", "__init__": "<function system.__init__>"}},
    )
    with pytest.raises(sb3_files.UnsafeModelError, match="allow-list"):
        LearnedPolicy.load(path)
    assert not marker.exists()


@pytest.mark.parametrize("agent", AGENTS, ids=lambda p: p.stem)
def test_the_committed_agent_acts_the_same_loaded_safely_or_trusted(agent):
    safe = LearnedPolicy.load(agent)
    trusted = LearnedPolicy.load(agent, trust_pickle=True)
    obs = np.random.default_rng(0).uniform(0, 2, size=(32, 16)).astype(np.float32)
    a, _ = safe.model.predict(safe.normalize(obs), deterministic=True)
    b, _ = trusted.model.predict(trusted.normalize(obs), deterministic=True)
    assert np.array_equal(a, b)
    # The JSON statistics are the pickle's, exactly.
    with open(agent.parent / "vecnormalize.pkl", "rb") as fh:
        vec = pickle.load(fh)  # noqa: S301 - the project's own file
    assert np.array_equal(safe.obs_rms.mean, vec.obs_rms.mean) and np.array_equal(
        safe.obs_rms.var, vec.obs_rms.var
    )


def test_a_vecnormalize_pickle_is_read_only_when_trusted(tmp_path):
    shutil.copy(AGENT, tmp_path / "m.zip")
    shutil.copy(AGENT.with_suffix(".json"), tmp_path / "m.json")
    shutil.copy(AGENT.parent / "vecnormalize.pkl", tmp_path / "vecnormalize.pkl")
    with pytest.raises(sb3_files.UnsafeModelError, match="pickle"):
        LearnedPolicy.load(tmp_path / "m.zip")
    assert LearnedPolicy.load(tmp_path / "m.zip", trust_pickle=True).obs_rms is not None


def test_a_normalised_model_refuses_to_run_without_its_statistics(tmp_path, capsys):
    from hislo_env.cli import eval as ev

    shutil.copy(AGENT, tmp_path / "m.zip")
    shutil.copy(AGENT.with_suffix(".json"), tmp_path / "m.json")
    with pytest.raises(FileNotFoundError, match="refusing to run it unnormalised"):
        LearnedPolicy.load(tmp_path / "m.zip")
    assert ev.main(["--policy", str(tmp_path / "m.zip"), "--quiet"]) == 2
    assert "VecNormalize" in capsys.readouterr().err
    # Without a sidecar nothing says how it was trained: refused unless told.
    (tmp_path / "m.json").unlink()
    with pytest.raises(ValueError, match="--no-normalize"):
        LearnedPolicy.load(tmp_path / "m.zip")
    assert LearnedPolicy.load(tmp_path / "m.zip", normalize=False).obs_rms is None


def test_yaml_aliases_are_refused_before_they_expand(tmp_path, capsys):
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    levels += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("\n".join(levels) + "\n")
    assert bomb.stat().st_size < 1000
    t0 = time.perf_counter()
    with pytest.raises(yaml_io.YamlError, match="aliases are not allowed"):
        yaml_io.load(bomb)
    with pytest.raises(loader.ConfigError, match="aliases"):
        loader.load("env", bomb)
    from hislo_env.cli import eval as ev

    assert ev.main(["--config", str(bomb), "--quiet"]) == 2
    assert "aliases are not allowed" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 5.0  # refused, not expanded (expanding takes minutes and GBs)
    # YAML 1.2 numbers: 1.0e9 and 2e7 are floats (PyYAML's 1.1 reads them as strings).
    assert yaml_io.loads("a: 1.0e9\nb: 2e7\nc: 12\nd: -2.5E-3") == {
        "a": 1.0e9,
        "b": 2.0e7,
        "c": 12,
        "d": -2.5e-3,
    }


# -------------------------------------------------------------------- strict configs
@pytest.mark.parametrize("period", [1e-9, 1e-6, 0.0025, 0.0])
def test_control_period_must_be_a_whole_number_of_physics_steps(period):
    with pytest.raises(loader.ConfigError, match="control_period_s"):
        loader.validate("env", {**default_config(), "control_period_s": period})


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("n_passes", True),
        ("n_passes", "2"),
        ("absorb_settled", "no"),
        ("n_lumps", 60.0),
        ("reward", {"measure": "vdv", "exposure_scale": "1"}),
    ],
)
def test_config_types_are_strict(key, value):
    cfg = default_config()
    cfg[key] = {**cfg[key], **value} if isinstance(value, dict) else value
    with pytest.raises(loader.ConfigError, match=key):
        loader.validate("env", cfg)


def test_config_must_be_a_mapping_and_record_a_bool():
    with pytest.raises(TypeError, match="must be a mapping"):
        GentleDumpEnv([1, 2])
    with pytest.raises(loader.ConfigError, match="must be a mapping"):
        loader.validate("env", [1, 2])
    with pytest.raises(TypeError, match="record"):
        GentleDumpEnv(record="yes")


def test_max_episode_steps_has_one_source():
    env = gym.make(ENV_ID, config={"max_episode_steps": 5, "n_passes": 1})
    assert env.spec.max_episode_steps == 5
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated) and steps < 10:
        _, _, terminated, truncated, _ = env.step(np.array([-1.0, 1.0], dtype=np.float32))
        steps += 1
    assert (steps, truncated) == (5, True)
    assert gym.make(ENV_ID).spec.max_episode_steps == 1000


def test_an_absurd_part_mass_is_a_config_error_naming_it(tmp_path):
    path = tmp_path / "heavy_seat.yaml"
    path.write_text(
        yaml.safe_dump(
            {"extends": "cat793d", "masses": {"seat_kg": 1e30}, "sources": {"masses.seat_kg": "test"}}
        )
    )
    with pytest.raises(loader.ConfigError, match="seat_kg"):
        loader.load("truck", path)


# ------------------------------------------------------------------ policy parameters
def test_policy_parameters_are_validated_and_results_are_strict_json(capsys):
    from hislo_env.agents import make_policy
    from hislo_env.cli import eval as ev

    with pytest.raises(ValueError, match="tolerance_m"):
        make_policy("lower-then-release", tolerance_m=float("nan"))
    with pytest.raises(ValueError, match="height_m"):
        make_policy("constant", height_m=float("inf"))
    # A height the env would clip is refused before the episode, naming the range.
    t0 = time.perf_counter()
    assert ev.main(["--policy", "constant", "--param", "height_m=50", "--quiet"]) == 2
    assert "door-height range" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 30.0
    assert "NaN" not in dumps({"x": float("nan"), "y": [float("inf")]})


# --------------------------------------------------------------------- clear errors
def test_env_errors_name_the_problem():
    env = GentleDumpEnv(SHORT_ENV)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=0)
    for bad in ("ab", {"rate": 1}, [1.0]):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)


def test_human_render_without_a_display_raises(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(gym.error.DependencyNotInstalled, match="display"):
        GentleDumpEnv(render_mode="human")
    with pytest.raises(gym.error.DependencyNotInstalled):
        gym.make(ENV_ID, render_mode="human")


def test_the_dipper_is_where_the_observation_says_right_after_reset():
    env = GentleDumpEnv(SHORT_ENV)
    env.reset(seed=3)
    sim = env.sim
    body = sim.model.body("dipper").id
    assert np.allclose(sim.data.xpos[body], sim.data.mocap_pos[sim.scene.dipper_mocap])
    assert sim.data.xpos[body][2] - sim.floor_z_m == pytest.approx(sim.dipper.height_m)


def test_train_config_errors_come_before_any_work(tmp_path, capsys):
    from hislo_env.cli import train as cli

    base = yaml.safe_load(training.default_config("ppo").read_text())[ENV_ID]
    for change, words in (
        ({"n_envs": "two"}, "n_envs"),
        ({"learning_rat": 0.1}, "learning_rat"),
        ({"env_kwargs": {"n_passes": 0}}, "n_passes"),
        ({"n_timesteps": True}, "n_timesteps"),
    ):
        cfg = tmp_path / "bad.yaml"
        cfg.write_text(yaml.safe_dump({ENV_ID: {**base, **change}}))
        run = tmp_path / "run"
        assert cli.main(["--algo", "ppo", "--config", str(cfg), "--run", str(run)]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
        assert not run.exists()


def test_eval_rejects_bad_options_before_any_episode(monkeypatch, capsys):
    from hislo_env.cli import eval as ev

    def no_episode(*args, **kwargs):
        raise AssertionError("an episode ran")

    monkeypatch.setattr(ev, "evaluate", no_episode)
    for argv, words in (
        (["--shift-hours", "-1"], "--shift-hours"),
        (["--seed", "-3"], "--seed"),
        (["--episodes", "0"], "--episodes"),
    ):
        assert ev.main([*argv, "--quiet"]) == 2
        assert words in capsys.readouterr().err


# ------------------------------------------------------------------------ hislo-wbv
def _wbv(argv, capsys):
    from hislo_env.cli.wbv import main

    with pytest.raises(SystemExit) as stop:
        main(argv)
    return stop.value.code, capsys.readouterr().err


def test_wbv_refuses_absurd_values_and_warns_on_short_records(tmp_path, capsys):
    from hislo_env.cli.wbv import main

    path = tmp_path / "huge.csv"
    path.write_text("t,ax,ay,az\n0,0,0,0\n0.001,1e200,0,0\n0.002,0,0,0\n")
    code, err = _wbv([str(path)], capsys)
    assert code == 2 and "1e+200" in err and "column 'ax'" in err and "data row 2" in err
    path = tmp_path / "two.csv"
    path.write_text("t,ax,ay,az\n0,0.1,0,0.2\n0.001,0,0.1,0\n")
    assert main([str(path), "--json"]) == 0
    out = capsys.readouterr()
    report = json.loads(out.out)
    assert report["warnings"] and "0.002 s" in out.err and "8 h" in out.err


def _record(path: Path, n: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    t = np.arange(n) / 1000.0
    acc = rng.normal(size=(n, 3)) * [0.3, 0.2, 0.5]
    acc[n // 3 : n // 3 + 30, 2] += 25.0  # a shock
    np.savetxt(path, np.column_stack([t, acc]), delimiter=",", header="t,ax,ay,az", comments="", fmt="%.9g")
    return np.loadtxt(path, delimiter=",", skiprows=1)


def _peak_memory(path: Path):
    from hislo_env.iso2631.files import evaluate_file

    tracemalloc.start()
    evaluation, samples = evaluate_file(
        str(path), ["ax", "ay", "az"], None, "t", ",", "health", plot=True, chunk_rows=4096
    )
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return evaluation, samples, peak


def test_wbv_streams_a_long_file_with_bounded_memory_and_the_same_result(tmp_path):
    from hislo_env.iso2631 import acceleration_dose, seat_exposure

    short, long = tmp_path / "short.csv", tmp_path / "long.csv"
    _record(short, 30_000)
    data = _record(long, 150_000)
    _, _, peak_short = _peak_memory(short)
    evaluation, samples, peak_long = _peak_memory(long)
    assert samples == 150_000
    # Memory is that of a chunk and the filters: it does not grow with the file (loading
    # the whole record took ~11x the file's size).
    assert peak_long < 1.3 * peak_short, (peak_short, peak_long)
    assert peak_long < 8e6, peak_long  # ~3.5 MB here, whatever the length
    fs_file = 1.0 / ((data[-1, 0] - data[0, 0]) / (data.shape[0] - 1))
    ref = seat_exposure(*data[:, 1:].T, fs_file)
    got = evaluation.exposure(8.0)
    assert got.a_v == pytest.approx(ref.a_v, rel=1e-12) and got.vdv_total == pytest.approx(
        ref.vdv_total, rel=1e-12
    )
    for a, b in zip(got.axes, ref.axes, strict=True):
        for key in ("a_w", "vdv", "mtvv_linear", "mtvv_exponential", "crest_factor"):
            assert getattr(a, key) == pytest.approx(getattr(b, key), rel=1e-10), key
    assert evaluation.spine.dose_mps2 == pytest.approx(acceleration_dose(data[:, 3], fs_file), rel=1e-7)
    assert evaluation.trace.centres.size <= 3 * 4000


# ------------------------------------------------------------------------ the README
def test_readme_says_model_files_are_code():
    text = (REPO / "README.md").read_text()
    assert "--trust-pickle" in text and "trusted source" in text


def test_no_loader_evaluates_or_unpickles_by_default():
    # The two dangerous calls appear only behind the explicit opt-in.
    for path in (REPO / "agents").glob("*.py"):
        src = path.read_text()
        assert "eval(" not in src.replace("_eval(", "").replace("evaluate(", ""), path
    learned = (REPO / "agents" / "learned.py").read_text()
    assert learned.count("pickle.load(") == 1 and "if not trust_pickle" in learned


# ------------------------------------------------------------ found in review (cheap)
def test_resumed_replay_buffer_ends_the_cut_episodes():
    import gymnasium as gym
    from stable_baselines3.common.buffers import ReplayBuffer

    buf = ReplayBuffer(10, gym.spaces.Box(-1, 1, (2,)), gym.spaces.Box(-1, 1, (1,)), n_envs=2)
    for i in range(3):
        buf.add(
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            np.zeros((2, 1)),
            np.zeros(2),
            np.array([0.0, 1.0 if i == 2 else 0.0]),
            [{}, {}],
        )
    sb3_files.cut_episodes_at_end(buf)
    # env 0 was mid-episode: its last transition becomes a time-out; env 1 had ended.
    assert buf.timeouts[2].tolist() == [1.0, 0.0] and buf.timeouts[:2].sum() == 0


def test_yaml_signed_leading_dot_floats_and_junk():
    assert yaml_io.loads("a: -.5\nb: +.5\nc: 1_000\nd: 1e") == {"a": -0.5, "b": 0.5, "c": 1000, "d": "1e"}
    assert yaml_io.loads("a: ._") == {"a": "._"}


def test_kwargs_errors_name_the_problem():
    with pytest.raises(ValueError, match="repeated"):
        kwargs_syntax.parse("dict(a=1, a=2)")
    with pytest.raises(ValueError, match="dict key"):
        kwargs_syntax.parse("{[1]: 2}")
    with pytest.raises(ValueError, match="activation_fn: 'nn.Mish'"):
        kwargs_syntax.from_yaml({"activation_fn": "nn.Mish"})
    with pytest.raises(ValueError, match=r"'os.system\(\"x\"\)' is not allowed"):
        kwargs_syntax.parse('   os.system("x")')


def test_train_refuses_reserved_keys_and_deleting_a_foreign_folder(tmp_path, capsys):
    from hislo_env.cli import train as cli

    base = yaml.safe_load(training.default_config("ppo").read_text())[ENV_ID]
    cfg = tmp_path / "seeded.yaml"
    cfg.write_text(yaml.safe_dump({ENV_ID: {**base, "seed": 3}}))
    assert cli.main(["--algo", "ppo", "--config", str(cfg), "--run", str(tmp_path / "r")]) == 2
    assert "seed" in capsys.readouterr().err
    cfg.write_text(yaml.safe_dump({ENV_ID: {**base, "normalize": "{'norm_ob': True}"}}))
    assert cli.main(["--algo", "ppo", "--config", str(cfg), "--run", str(tmp_path / "r")]) == 2
    assert "norm_ob" in capsys.readouterr().err
    precious = tmp_path / "home"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    assert cli.main(["--algo", "ppo", "--run", str(precious), "--overwrite"]) == 2
    assert "not a hislo-train run folder" in capsys.readouterr().err and (precious / "thesis.tex").is_file()


def test_wbv_one_row_chunks_lose_no_sample(tmp_path):
    from hislo_env.iso2631 import seat_exposure
    from hislo_env.iso2631.files import evaluate_file

    n = 600
    t = np.arange(n) / 512.0  # exact binary steps: the first two samples give the exact rate
    acc = np.random.default_rng(2).normal(size=(n, 3))
    path = tmp_path / "r.csv"
    np.savetxt(path, np.column_stack([t, acc]), delimiter=",", header="t,ax,ay,az", comments="", fmt="%.17g")
    evaluation, samples = evaluate_file(
        str(path), ["ax", "ay", "az"], None, "t", ",", "health", plot=False, chunk_rows=1
    )
    assert samples == n and evaluation.weighting.n_samples == n
    assert evaluation.exposure(8.0).a_v == pytest.approx(seat_exposure(*acc.T, 512.0).a_v, rel=1e-12)


def test_box_bounds_are_read_from_numpy_text_when_gymnasium_left_no_scalar_repr(tmp_path):
    """Gymnasium >= 1.4 leaves low_repr None on a space that crossed a process boundary;
    the bounds then come from numpy's text (wrapped over lines), exactly."""
    import numpy as np

    from hislo_env.agents import sb3_files

    high = np.arange(1, 17, dtype=np.float32) * np.float32(1.25)  # exact in float32 and in text
    entry = {
        ":type:": "<class 'gymnasium.spaces.box.Box'>",
        "dtype": "float32",
        "_shape": [16],
        "low": str(np.zeros(16, np.float32)),
        "high": str(high),
        "low_repr": None,
        "high_repr": None,
    }
    assert "\n" in entry["high"]
    box = sb3_files._box_from_readable(entry, "action_space", tmp_path / "m.zip", bounded=True)
    assert box.shape == (16,) and np.array_equal(box.high, high) and np.all(box.low == 0.0)
    for text in ("[1. ... 2.]", str(np.full(16, 0.0123456789, dtype=np.float32))):  # summarised, rounded
        entry["high"] = text
        with pytest.raises(sb3_files.UnsafeModelError, match="bounds"):
            sb3_files._box_from_readable(entry, "action_space", tmp_path / "m.zip", bounded=True)
