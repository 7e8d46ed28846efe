"""GentleDump-v2: the Gymnasium contract, determinism, mass accounting, reward terms,
vector envs, pickling, rendering and bad input."""

import hashlib
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import hislo_env  # noqa: F401  (registers the env)
from hislo_env.agents import make_policy
from hislo_env.config.loader import ConfigError
from hislo_env.envs import GentleDumpEnv
from hislo_env.envs.contract import ActionLimits

ENV_ID = "hislo/GentleDump-v2"


def _digest(seed: int, n_steps: int, action_seed: int = 7) -> str:
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    h = hashlib.sha256(obs.tobytes())
    for _ in range(n_steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, size=2).astype(np.float32))
        h.update(obs.tobytes())
        h.update(np.float64(reward).tobytes())
        h.update(np.asarray(info["seat_acc_mps2"]).tobytes())
        if terminated or truncated:
            break
    return h.hexdigest()


def test_both_registered_ids_and_config_conventions():
    env = gym.make(ENV_ID)
    assert env.spec.max_episode_steps == 1000
    env2 = gym.make("hislo_env:hislo/GentleDump-v2", n_passes=1)
    assert env2.unwrapped.cfg.n_passes == 1
    env3 = GentleDumpEnv({"n_passes": 3, "reward": {"measure": "aw_energy"}}, control_period_s=0.2)
    assert (env3.cfg.n_passes, env3.cfg.reward.measure, env3.cfg.control_period_s) == (3, "aw_energy", 0.2)
    assert env3.cfg.reward.time_cost_per_s == env.unwrapped.cfg.reward.time_cost_per_s  # merged, not replaced


def test_bad_config_names_field_and_value():
    with pytest.raises(ConfigError, match=r"n_passes = 0"):
        GentleDumpEnv(n_passes=0)
    with pytest.raises(ConfigError, match=r"reward.measure = 'energy'"):
        GentleDumpEnv({"reward": {"measure": "energy"}})
    with pytest.raises(ConfigError, match=r"pass_count: unknown field"):
        GentleDumpEnv(pass_count=2)
    with pytest.raises(ValueError, match="render_mode"):
        GentleDumpEnv(render_mode="video")


@pytest.mark.parametrize("tier", ["full", "fast"])
def test_checkers_pass_without_warnings(tier):
    """Gymnasium's and Stable-Baselines3's env checkers, warnings as errors, on both tiers."""
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from hislo_env.envs.gentle_dump_fast import GentleDumpFastEnv

    env = GentleDumpEnv() if tier == "full" else GentleDumpFastEnv()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


def test_bad_actions_raise():
    env = GentleDumpEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, np.inf]))


def test_same_seed_same_episode_in_process_and_across_processes():
    a = _digest(seed=11, n_steps=60)
    assert a == _digest(seed=11, n_steps=60)
    assert a != _digest(seed=12, n_steps=60)
    code = "from tests.test_env import _digest; print(_digest(11, 60))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == a


def test_mass_accounting_and_reward_terms_every_step():
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(3)
    obs, info = env.reset(seed=5)
    dug_seen = []
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, size=2).astype(np.float32))
        parts = (
            info["mass_dipper_kg"] + info["mass_airborne_kg"] + info["mass_body_kg"] + info["mass_spilled_kg"]
        )
        assert abs(parts - info["mass_dug_kg"]) <= 1e-9 * info["mass_dug_kg"]
        assert info["mass_total_kg"] == pytest.approx(info["mass_dug_kg"], rel=1e-9)
        assert (
            min(
                info["mass_dipper_kg"],
                info["mass_airborne_kg"],
                info["mass_body_kg"],
                info["mass_spilled_kg"],
            )
            >= -1e-6
        )
        assert reward == info["reward_exposure"] + info["reward_time"] + info["reward_spill"]
        assert info["reward_exposure"] <= 0 and info["reward_time"] <= 0 and info["reward_spill"] <= 0
        assert obs in env.observation_space
        dug_seen.append(info["mass_dug_kg"])
        if terminated or truncated:
            break
    assert terminated, "random actions should finish two passes within 400 steps"
    assert dug_seen[-1] == pytest.approx(2 * 100000.0)


def test_episode_structure_with_the_impulse_policy():
    env = gym.make(ENV_ID)
    policy = make_policy("impulse")
    limits = ActionLimits.of(env)
    obs, info = env.reset(seed=1)
    returns, steps, long_steps = 0.0, 0, []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs, limits))
        returns += reward
        steps += 1
        if info["step_duration_s"] > 1.0:
            long_steps.append((info["pass_index"], info["step_duration_s"]))
        if terminated or truncated:
            break
    assert terminated and not truncated
    # One automatic swing (pass 1 -> 2) and the final settling: the agent is not asked to act then.
    assert len(long_steps) == 2 and long_steps[0][0] == 1
    assert info["cycle_time_s"] == pytest.approx(info["over_truck_s"] + 35.0, abs=0.2)
    assert info["seat_vdv"][3] > 0 and info["bed_force_peak_n"] >= 0
    assert info["mass_body_kg"] + info["mass_spilled_kg"] == pytest.approx(2e5, rel=1e-9)
    r = env.unwrapped.cfg.reward
    expected = (
        -info["seat_vdv"][3]
        - r.time_cost_per_s * info["over_truck_s"]
        - r.spill_cost_per_t * info["mass_spilled_kg"] / 1000
    )
    assert returns == pytest.approx(expected, rel=1e-6)


def test_pass_time_limit_releases_a_held_pass():
    env = gym.make(ENV_ID, n_passes=1, pass_time_limit_s=1.0, settle_time_limit_s=2.0)
    env.reset(seed=3)
    forced, steps = [], 0
    while True:
        # Door shut, dipper at the top: only the time limit can release this pass.
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 1.0], dtype=np.float32))
        forced.append(info["forced_release"])
        steps += 1
        assert info["mass_dipper_kg"] + info["mass_airborne_kg"] + info["mass_body_kg"] + info[
            "mass_spilled_kg"
        ] == pytest.approx(info["mass_total_kg"], rel=1e-9)
        if terminated or truncated:
            break
    assert terminated and not truncated
    first = forced.index(True)
    assert first == 10 and not any(forced[:first])  # 1.0 s of 0.1 s steps, then full rate
    assert info["mass_dipper_kg"] == 0.0 and info["mass_body_kg"] + info["mass_spilled_kg"] == pytest.approx(
        1e5, rel=1e-9
    )
    # Then the pass leaves as fast as with the impulse policy (door opening ramp included).
    assert info["cycle_time_s"] <= 1.0 + 4.5


def test_pickle_and_vector_envs():
    from gymnasium.vector import AsyncVectorEnv
    from stable_baselines3.common.vec_env import SubprocVecEnv

    env = GentleDumpEnv(n_passes=1)
    clone = pickle.loads(pickle.dumps(env))
    o1, _ = env.reset(seed=3)
    o2, _ = clone.reset(seed=3)
    assert np.array_equal(o1, o2)
    assert np.array_equal(env.step(np.ones(2))[0], clone.step(np.ones(2))[0])

    def make():
        # The module-prefixed id imports hislo_env in fresh worker processes too.
        return gym.make("hislo_env:hislo/GentleDump-v2", n_passes=1)

    venv = AsyncVectorEnv([make, make])
    obs, _ = venv.reset(seed=[1, 2])
    for _ in range(3):
        obs, *_ = venv.step(np.ones((2, 2), dtype=np.float32))
    assert obs.shape == (2, 16)
    venv.close()
    sb3 = SubprocVecEnv([make, make])
    sb3.seed(4)
    obs = sb3.reset()
    for _ in range(3):
        obs, rewards, dones, infos = sb3.step(np.ones((2, 2), dtype=np.float32))
    assert obs.shape == (2, 16) and len(infos) == 2
    sb3.close()


def test_rgb_array_render_shows_the_scene():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(8):
        env.step(np.ones(2, dtype=np.float32))
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # not a blank image
    env.close()


def test_dump_physics_plot_shows_a_harder_fast_dump(tmp_path, capsys):
    from hislo_env.cli import dump_physics

    out = tmp_path / "physics.png"
    assert dump_physics.main(["--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith(("fast", "slow"))]
    fast, slow = ([float(x) for x in row.split()[-5:]] for row in rows)
    # dump s, peak force MN, seat VDV z, seat a_w z, spilled t: the slow low dump takes
    # longer and is gentler in force and in every seat measure.
    assert slow[0] > fast[0] and slow[1] < fast[1] and slow[2] < fast[2] and slow[3] < fast[3]


def test_documented_action_ranges_are_the_envs():
    """The door-height and rate ranges the README and the env's docstring give are the ones
    the env maps its action to (the top height follows from the shovel and the truck)."""
    from pathlib import Path

    from hislo_env.envs.gentle_dump import GentleDumpEnv

    env = gym.make(ENV_ID)
    lim = env.unwrapped.action_limits
    env.close()
    top = f"{lim.max_height_m:.2f}"
    rate_t = f"{lim.max_rate_kg_per_s / 1000:g}"
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert f"0-{rate_t} t/s and {lim.min_height_m:g}-{top} m above" in readme
    assert f"[{lim.min_height_m:g}, {top} m]" in GentleDumpEnv.__doc__


def test_rgb_array_without_an_opengl_context_says_how_to_get_one():
    """Without a display and with GLFW chosen, MuJoCo cannot make a context: the env says to
    set MUJOCO_GL instead of ending in MuJoCo's FatalError (a machine where GLFW does get a
    context renders, which is fine too)."""
    import os
    import subprocess
    import sys

    code = (
        "import gymnasium as gym, hislo_env\n"
        "env = gym.make(hislo_env.ENV_ID, render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "try:\n"
        "    env.render()\n"
        "    print('rendered')\n"
        "except gym.error.DependencyNotInstalled as err:\n"
        "    print('refused:', err)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "rendered" in out.stdout or "MUJOCO_GL=egl" in out.stdout, out.stdout


def test_the_info_table_lists_every_info_key_of_both_tiers():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "environment.md").read_text()
    section = text.split("## Info (every step)", 1)[1].split("\n## ", 1)[0]
    documented = set()
    for row in re.findall(r"^\| (`[^|]+`) \|", section, flags=re.MULTILINE):
        documented |= set(re.findall(r"`([a-z_0-9]+)`", row))
    for env_id in (ENV_ID, "hislo/GentleDumpFast-v2"):
        env = gym.make(env_id)
        env.reset(seed=0)
        *_, info = env.step(env.action_space.sample())
        env.close()
        optional = {"mass_initial_kg"}  # only with material in the truck at reset (the table says so)
        assert set(info) == documented - optional, (env_id, set(info) ^ (documented - optional))
