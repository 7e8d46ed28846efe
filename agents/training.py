"""Train SB3 agents on GentleDump from rl-baselines3-zoo hyperparameter files.

The hyperparameter file is the zoo's format, keyed by env id (``configs/train/ppo.yaml``):

    hislo/GentleDump-v1:
      n_envs: 2
      n_timesteps: !!float 1e5
      policy: MlpPolicy
      normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.99}"
      policy_kwargs: "dict(net_arch=[64, 64])"
      learning_rate: lin_3e-4
      ...

so the same file runs with ``python -m rl_zoo3.train -conf``. `train` builds the
vectorised envs (``n_envs`` in a SubprocVecEnv, one per core by default; env i seeded ``seed + i``), wraps
them in VecNormalize, evaluates on the same held-out seeds every time (``EVAL_SEED_OFFSET + seed + i``)
with EvalCallback, saves checkpoints, TensorBoard logs, per-episode learning curves
(reward, seat VDV, cycle time) and the resolved configuration in one run folder:

    run/config.yaml            resolved hyperparameters, env config, versions, command
    run/final/model.zip        last model, with vecnormalize.pkl and model.json beside it
    run/best/best_model.zip    best model on the held-out seeds (same companions)
    run/checkpoints/           periodic checkpoints with their VecNormalize statistics
    run/episodes.csv           every training episode: step, return, seat VDV, cycle time
    run/eval/evaluations.npz   EvalCallback's record
    run/tb/                    TensorBoard logs (when tensorboard is installed)
    run/learning_curves.png
"""

from __future__ import annotations

import csv
import datetime
import json
import platform
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from hislo_env import ENV_ID
from hislo_env.envs.gentle_dump import SEAT_TOTAL

EVAL_SEED_OFFSET = 1_000_000  # model-selection seeds start here (training uses seed + i; final tests use 1000-1019)
ALGORITHMS = ("ppo", "sac")
# Zoo keys that hislo-train understands; everything else goes to the algorithm itself.
_ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "policy_kwargs"}
_UNSUPPORTED_ZOO_KEYS = {"frame_stack", "env_wrapper", "callback", "vec_env_wrapper", "normalize_kwargs", "monitor_kwargs",
                         "noise_type", "noise_std", "replay_buffer_class", "replay_buffer_kwargs"}


@dataclass
class Hyperparameters:
    """One env's entry of a zoo file, split into what the trainer and the algorithm need."""

    algo: str
    n_envs: int
    n_timesteps: int
    policy: str
    normalize: dict[str, Any] | None
    env_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any]
    raw: dict[str, Any]


def linear_schedule(initial: float) -> Callable[[float], float]:
    """The zoo's ``lin_<value>``: decays linearly from ``initial`` to 0 over training."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def _eval_kwargs(text: str, key: str) -> Any:
    # The zoo writes policy_kwargs as Python source ("dict(net_arch=[64, 64])"); evaluate
    # it with only the names such files use.
    import torch.nn as nn

    try:
        return eval(text, {"__builtins__": {}}, {"dict": dict, "nn": nn, "list": list, "True": True, "False": False})  # noqa: S307
    except Exception as err:  # noqa: BLE001 - reported with the key and text
        raise ValueError(f"{key}: cannot read {text!r} ({err})") from None


def load_hyperparameters(path: str | Path, algo: str, env_id: str = ENV_ID) -> Hyperparameters:
    """Read ``env_id``'s entry of a zoo hyperparameter file, with clear errors."""
    algo = algo.lower()
    if algo not in ALGORITHMS:
        raise ValueError(f"--algo must be one of {ALGORITHMS}, got {algo!r}")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"--config {path}: no such file")
    data = yaml.safe_load(path.read_text()) or {}
    if env_id not in data:
        raise ValueError(f"{path}: no entry for {env_id!r}; entries: {sorted(data)}")
    raw = dict(data[env_id])
    bad = sorted(set(raw) & _UNSUPPORTED_ZOO_KEYS)
    if bad:
        raise ValueError(f"{path}: zoo key(s) {bad} are not supported by hislo-train")
    n_envs = int(raw.get("n_envs", 1))
    n_timesteps = int(float(raw.get("n_timesteps", 0)))
    if n_envs < 1:
        raise ValueError(f"{path}: n_envs must be >= 1, got {n_envs}")
    if n_timesteps < 1:
        raise ValueError(f"{path}: n_timesteps must be >= 1, got {raw.get('n_timesteps')!r}")
    normalize = raw.get("normalize", False)
    if isinstance(normalize, str):
        normalize = _eval_kwargs(normalize, "normalize")
    if normalize is True:
        normalize = {}
    if normalize is False:
        normalize = None
    if normalize is not None and "gamma" in raw:
        normalize = {**normalize, "gamma": raw["gamma"]}  # as the zoo does: returns discounted like the algorithm
    algo_kwargs = {k: v for k, v in raw.items() if k not in _ZOO_KEYS}
    if "policy_kwargs" in raw:
        pk = raw["policy_kwargs"]
        algo_kwargs["policy_kwargs"] = _eval_kwargs(pk, "policy_kwargs") if isinstance(pk, str) else dict(pk)
    for key in ("learning_rate", "clip_range"):
        value = algo_kwargs.get(key)
        if isinstance(value, str):
            if value.startswith("lin_"):
                algo_kwargs[key] = linear_schedule(float(value[4:]))
            else:
                algo_kwargs[key] = float(value)
    return Hyperparameters(algo, n_envs, n_timesteps, str(raw.get("policy", "MlpPolicy")), normalize,
                           dict(raw.get("env_kwargs") or {}), algo_kwargs, raw)  # fmt: skip


def make_env(env_kwargs: dict[str, Any], seed: int) -> Callable[[], gym.Env]:
    """A picklable env factory for SubprocVecEnv (Monitor-wrapped, seeded)."""
    return _EnvFactory(dict(env_kwargs), seed)


class _EnvFactory:
    def __init__(self, env_kwargs: dict[str, Any], seed: int):
        self.env_kwargs = env_kwargs
        self.seed = seed

    def __call__(self) -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        from hislo_env.evaluation.episode import make_env as make_eval_env

        # The configuration's TimeLimit, as in evaluation (gym.make would apply the
        # registry's 1000 steps whatever max_episode_steps the config sets).
        env = Monitor(make_eval_env(self.env_kwargs))
        env.reset(seed=self.seed)
        env.action_space.seed(self.seed)
        return env


def _vec_env(env_kwargs: dict[str, Any], n_envs: int, seed: int, subproc: bool):
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    factories = [make_env(env_kwargs, seed + i) for i in range(n_envs)]
    if subproc and n_envs > 1:
        return SubprocVecEnv(factories, start_method="forkserver")
    return DummyVecEnv(factories)


def _episode_logger(path: Path):
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeLogger(BaseCallback):
        """Writes every finished training episode (return, seat VDV, cycle time) to a CSV
        and to TensorBoard, from the infos of the episode's last step."""

        def _on_training_start(self) -> None:
            self._fh = open(path, "w", newline="")
            self._csv = csv.writer(self._fh)
            self._csv.writerow(["timestep", "episode_return", "episode_steps", "seat_vdv_total", "cycle_time_s",
                                "spilled_kg", "over_truck_s"])  # fmt: skip

        def _on_step(self) -> bool:
            wrote = False
            for info in self.locals.get("infos", []):
                ep = info.get("episode")
                if ep is None:
                    continue
                wrote = True
                vdv = float(info["seat_vdv"][SEAT_TOTAL])
                self._csv.writerow([self.num_timesteps, float(ep["r"]), int(ep["l"]), vdv, float(info["cycle_time_s"]),
                                    float(info["mass_spilled_kg"]), float(info["over_truck_s"])])  # fmt: skip
                self.logger.record_mean("hislo/seat_vdv_total", vdv)
                self.logger.record_mean("hislo/cycle_time_s", float(info["cycle_time_s"]))
                self.logger.record_mean("hislo/spilled_t", float(info["mass_spilled_kg"]) / 1000.0)
            if wrote:
                self._fh.flush()  # the CSV is readable while training runs
            return True

        def _on_training_end(self) -> None:
            self._fh.close()

    return EpisodeLogger()


def _save_companions(model_path: Path, vec_env, algo: str, meta: dict[str, Any]) -> None:
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(vec_env, VecNormalize):
        vec_env.save(str(model_path.parent / "vecnormalize.pkl"))
    meta = {"algo": algo, "env_id": ENV_ID, "normalize": isinstance(vec_env, VecNormalize), **meta}
    model_path.with_suffix(".json").write_text(json.dumps(meta, indent=1))


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("hislo_env", "mujoco", "gymnasium", "stable_baselines3", "torch", "numpy"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def train(hp: Hyperparameters, run_dir: str | Path, seed: int = 0, timesteps: int | None = None, n_envs: int | None = None,
          eval_freq: int = 10_000, eval_episodes: int = 3, checkpoint_freq: int = 20_000, subproc: bool = True,
          progress_bar: bool = True, device: str = "cpu", verbose: int = 0) -> Path:  # fmt: skip
    """Train and save everything in ``run_dir``; returns the final model's path."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    n_envs = n_envs or hp.n_envs
    total = int(timesteps or hp.n_timesteps)
    set_random_seed(seed)
    torch.set_num_threads(1)  # the envs use the cores; a small MLP gains nothing from threads

    env = _vec_env(hp.env_kwargs, n_envs, seed, subproc)
    # One eval env per held-out episode, reseeded before every evaluation, so every
    # evaluation plays the same episodes (seeds EVAL_SEED_OFFSET + seed + i).
    eval_env = _vec_env(hp.env_kwargs, eval_episodes, EVAL_SEED_OFFSET + seed, subproc=False)
    if hp.normalize is not None:
        env = VecNormalize(env, **hp.normalize)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                **{k: v for k, v in hp.normalize.items() if k not in ("norm_reward", "training")})  # fmt: skip

    try:
        import tensorboard  # noqa: F401

        tb_dir: str | None = str(run / "tb")
    except ImportError:
        tb_dir = None
        print("tensorboard is not installed (pip install -e '.[train]'): no TensorBoard logs", file=sys.stderr)

    resolved = {
        "algo": hp.algo, "env_id": ENV_ID, "seed": seed, "n_envs": n_envs, "n_timesteps": total,
        "eval": {"freq_steps": eval_freq, "episodes": eval_episodes, "seed_offset": EVAL_SEED_OFFSET + seed},
        "hyperparameters": hp.raw,
        "env_config": env.get_attr("cfg")[0].model_dump(),
        "versions": _versions(),
        "command": " ".join(sys.argv),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
    }  # fmt: skip
    (run / "config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))

    algo_cls = getattr(sb3, hp.algo.upper())
    model = algo_cls(hp.policy, env, seed=seed, device=device, tensorboard_log=tb_dir, verbose=verbose, **hp.algo_kwargs)
    best_dir = run / "best"

    from stable_baselines3.common.callbacks import BaseCallback

    class SaveNormalizationWithBest(BaseCallback):
        def _on_step(self) -> bool:
            _save_companions(best_dir / "best_model.zip", env, hp.algo,
                             {"timestep": self.num_timesteps, "seed": seed})  # fmt: skip
            return True

    class HeldOutEval(EvalCallback):
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(EVAL_SEED_OFFSET + seed)
            return super()._on_step()

    callbacks = [
        _episode_logger(run / "episodes.csv"),
        HeldOutEval(eval_env, n_eval_episodes=eval_episodes, eval_freq=max(eval_freq // n_envs, 1),
                     best_model_save_path=str(best_dir), log_path=str(run / "eval"), deterministic=True,
                     callback_on_new_best=SaveNormalizationWithBest(), verbose=0),
        CheckpointCallback(max(checkpoint_freq // n_envs, 1), str(run / "checkpoints"), name_prefix=hp.algo,
                           save_vecnormalize=hp.normalize is not None),
    ]  # fmt: skip
    model.learn(total_timesteps=total, callback=CallbackList(callbacks), progress_bar=progress_bar, tb_log_name=hp.algo)
    final = run / "final" / "model.zip"
    final.parent.mkdir(exist_ok=True)
    model.save(str(final))
    _save_companions(final, env, hp.algo, {"timestep": model.num_timesteps, "seed": seed})
    env.close()
    eval_env.close()
    try:
        plot_learning_curves(run, run / "learning_curves.png")
    except (ValueError, FileNotFoundError) as err:
        print(f"learning curves not plotted: {err}", file=sys.stderr)
    return final


def read_episodes(run: Path) -> dict[str, np.ndarray]:
    path = Path(run) / "episodes.csv"
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path}: no finished training episode yet")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _smooth(y: np.ndarray, n: int) -> np.ndarray:
    if y.size < n or n < 2:
        return y
    kernel = np.ones(n) / n
    return np.convolve(y, kernel, mode="valid")


def plot_learning_curves(run: str | Path, out: str | Path, baselines: dict[str, dict[str, float]] | None = None) -> Path:
    """Reward, seat VDV and cycle time over training (episodes and held-out evaluation),
    with optional horizontal lines for baselines ``{"impulse": {"seat_vdv_total": ...}}``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = Path(run)
    ep = read_episodes(run)
    n = max(1, min(25, ep["timestep"].size // 10))
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    series = (("episode_return", "episode return"), ("seat_vdv_total", "seat VDV (health k), m/s$^{1.75}$"),
              ("cycle_time_s", "loading time, s"))  # fmt: skip
    for ax, (key, label) in zip(axes, series, strict=True):
        ax.plot(ep["timestep"], ep[key], ".", color="0.75", ms=3, label="training episodes")
        if ep[key].size >= n:
            ax.plot(ep["timestep"][n - 1 :], _smooth(ep[key], n), color="C0", lw=2, label=f"mean of {n}")
        for k, (name, values) in enumerate((baselines or {}).items()):
            if key in values:
                ax.axhline(values[key], color=f"C{k + 2}", ls="--", lw=1.2, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    evals = run / "eval" / "evaluations.npz"
    if evals.is_file():
        data = np.load(evals)
        axes[0].errorbar(data["timesteps"], data["results"].mean(axis=1), yerr=data["results"].std(axis=1), fmt="o-",
                         color="C1", ms=4, label="held-out evaluation (deterministic)")  # fmt: skip
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("environment steps")
    fig.suptitle(f"GentleDump training: {run.name}")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def default_config(algo: str) -> Path:
    """The embedded zoo file for ``algo`` (configs/train/<algo>.yaml)."""
    import importlib.resources

    return Path(str(importlib.resources.files("hislo_env.configs") / "train" / f"{algo.lower()}.yaml"))


