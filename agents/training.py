"""Train SB3 agents on GentleDump from rl-baselines3-zoo hyperparameter files.

The hyperparameter file is the zoo's format, keyed by env id (``configs/train/ppo.yaml``):

    hislo/GentleDump-v2:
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
    run/final/model.zip        last model, with vecnormalize.json (.pkl for the zoo) and model.json beside it
    run/best/best_model.zip    best model on the held-out seeds (same companions)
    run/checkpoints/           periodic checkpoints with their VecNormalize statistics (JSON)
    run/state/                 the latest resumable state (model, statistics, replay buffer, RNG, counters)
    run/resumes.log            one line per --resume
    run/episodes.csv           every training episode: step, return, seat VDV, cycle time
    run/eval/evaluations.npz   EvalCallback's record
    run/tb/                    TensorBoard logs (when tensorboard is installed)
    run/learning_curves.png
"""

from __future__ import annotations

import copy
import csv
import datetime
import json
import platform
import shutil
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from hislo_env import ENV_ID, FAST_ENV_ID
from hislo_env.config import yaml_io
from hislo_env.envs.contract import SEAT_TOTAL

EVAL_SEED_OFFSET = (
    1_000_000  # model-selection seeds start here (training uses seed + i; final tests use 1000-1019)
)
ALGORITHMS = ("ppo", "sac")
# Zoo keys that hislo-train understands; everything else goes to the algorithm itself.
_ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "policy_kwargs"}
_UNSUPPORTED_ZOO_KEYS = {
    "frame_stack",
    "env_wrapper",
    "callback",
    "vec_env_wrapper",
    "normalize_kwargs",
    "monitor_kwargs",
    "noise_type",
    "noise_std",
    "replay_buffer_class",
    "replay_buffer_kwargs",
}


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


def _number(raw: dict[str, Any], key: str, where: Path, integer: bool = False) -> Any:
    value = raw[key]
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or (integer and isinstance(value, float) and not value.is_integer())
    ):
        kind = "a whole number" if integer else "a number"
        raise ValueError(f"{where}: {key} = {value!r}: must be {kind}")
    return int(value) if integer else float(value)


def _algo_parameters(algo: str) -> set[str]:
    import inspect

    import stable_baselines3 as sb3

    # hislo-train sets these itself (a file that sets them would clash at construction).
    reserved = {"self", "policy", "env", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model"}
    return set(inspect.signature(getattr(sb3, algo.upper()).__init__).parameters) - reserved


def hyperparameter_ids(tier: str) -> tuple[str, ...]:
    """The entries of a zoo file that hold a tier's hyperparameters, in order of preference: a
    fast-tier file may be keyed by the fast tier's id (what rl-zoo looks up) or by the
    contract's env id (the fast tier has GentleDump-v2's action, observation and reward)."""
    return (FAST_ENV_ID, ENV_ID) if tier == "fast" else (ENV_ID,)


def load_hyperparameters(
    path: str | Path, algo: str, env_id: str | tuple[str, ...] = ENV_ID
) -> Hyperparameters:
    """Read ``env_id``'s entry of a zoo hyperparameter file (with several ids, the first the
    file has), with clear errors.

    Everything is checked here, before any env starts or any run folder exists: the
    zoo keys' types, every other key against the algorithm's own parameters, the
    ``policy_kwargs``/``normalize`` strings (parsed as data, `kwargs_syntax`), the
    schedules, and ``env_kwargs`` against the env's config schema."""
    algo = algo.lower()
    if algo not in ALGORITHMS:
        raise ValueError(f"--algo must be one of {ALGORITHMS}, got {algo!r}")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"--config {path}: no such file")
    data = yaml_io.load(path) or {}
    if not isinstance(data, dict):
        raise ValueError(
            f"{path}: expected a mapping of env ids to hyperparameters, got {type(data).__name__}"
        )
    ids = (env_id,) if isinstance(env_id, str) else tuple(env_id)
    env_id = next((i for i in ids if i in data), None)
    if env_id is None:
        raise ValueError(f"{path}: no entry for {' or '.join(map(repr, ids))}; entries: {sorted(data)}")
    if not isinstance(data[env_id], dict):
        raise ValueError(f"{path}: the entry for {env_id!r} must be a mapping, got {data[env_id]!r:.80}")
    return parse_hyperparameters(dict(data[env_id]), algo, path)


def parse_hyperparameters(
    raw: dict[str, Any], algo: str, path: str | Path = "<hyperparameters>"
) -> Hyperparameters:
    """Check and split one env's zoo entry (see `load_hyperparameters`)."""
    from hislo_env.agents import kwargs_syntax
    from hislo_env.config import loader

    algo = algo.lower()
    if algo not in ALGORITHMS:
        raise ValueError(f"--algo must be one of {ALGORITHMS}, got {algo!r}")
    raw = dict(raw)
    bad = sorted(set(raw) & _UNSUPPORTED_ZOO_KEYS)
    if bad:
        raise ValueError(f"{path}: zoo key(s) {bad} are not supported by hislo-train")
    unknown = sorted(set(raw) - _ZOO_KEYS - _algo_parameters(algo))
    if unknown:
        raise ValueError(
            f"{path}: unknown key(s) {unknown} for {algo.upper()} (neither zoo keys {sorted(_ZOO_KEYS)} "
            f"nor parameters of stable_baselines3.{algo.upper()})"
        )
    raw.setdefault("n_envs", 1)
    n_envs = _number(raw, "n_envs", path, integer=True)
    if "n_timesteps" not in raw:
        raise ValueError(f"{path}: n_timesteps is missing")
    n_timesteps = _number(raw, "n_timesteps", path, integer=True)
    if n_envs < 1:
        raise ValueError(f"{path}: n_envs = {n_envs}: must be >= 1")
    if n_timesteps < 1:
        raise ValueError(f"{path}: n_timesteps = {raw.get('n_timesteps')!r}: must be >= 1")
    normalize = raw.get("normalize", False)
    if isinstance(normalize, str):
        normalize = kwargs_syntax.parse(normalize, f"{path}: normalize")
    if normalize is True:
        normalize = {}
    if normalize is False:
        normalize = None
    if normalize is not None and not isinstance(normalize, dict):
        raise ValueError(
            f"{path}: normalize = {raw['normalize']!r}: must be true, "
            "false or a mapping of VecNormalize arguments"
        )
    if normalize:
        import inspect

        from stable_baselines3.common.vec_env import VecNormalize

        allowed = set(inspect.signature(VecNormalize.__init__).parameters) - {"self", "venv", "training"}
        wrong = sorted(set(normalize) - allowed)
        if wrong:
            raise ValueError(
                f"{path}: normalize: unknown VecNormalize argument(s) {wrong}; allowed: {sorted(allowed)}"
            )
    if normalize is not None and "gamma" in raw:
        normalize = {
            **normalize,
            "gamma": raw["gamma"],
        }  # as the zoo does: returns discounted like the algorithm
    algo_kwargs = {k: v for k, v in raw.items() if k not in _ZOO_KEYS}
    if "policy_kwargs" in raw:
        algo_kwargs["policy_kwargs"] = kwargs_syntax.from_yaml(raw["policy_kwargs"], f"{path}: policy_kwargs")
    for key in ("learning_rate", "clip_range"):
        value = algo_kwargs.get(key)
        if isinstance(value, str):
            try:
                algo_kwargs[key] = (
                    linear_schedule(float(value[4:])) if value.startswith("lin_") else float(value)
                )
            except ValueError:
                raise ValueError(f"{path}: {key} = {value!r}: must be a number or lin_<number>") from None
    env_kwargs = raw.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{path}: env_kwargs = {env_kwargs!r:.80}: must be a mapping of GentleDump settings")
    loader.check_env_config(env_kwargs, where=f"{path}: env_kwargs")
    return Hyperparameters(
        algo,
        n_envs,
        n_timesteps,
        str(raw.get("policy", "MlpPolicy")),
        normalize,
        dict(env_kwargs),
        algo_kwargs,
        raw,
    )


def make_env(env_kwargs: dict[str, Any], seed: int) -> Callable[[], gym.Env]:
    """A picklable env factory for SubprocVecEnv (Monitor-wrapped, seeded)."""
    return _EnvFactory(dict(env_kwargs), seed)


class _EnvFactory:
    def __init__(
        self,
        env_kwargs: dict[str, Any],
        seed: int,
        worker: bool = False,
        preference: tuple[float, float] | None = None,
        randomize: str | None = None,
    ):
        self.env_kwargs = env_kwargs
        self.seed = seed
        self.worker = worker
        self.preference = preference
        self.randomize = randomize

    def __call__(self) -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        from hislo_env.envs import make_gentle_dump

        if self.worker:
            # Ctrl-C reaches the whole process group: the trainer saves and stops the
            # workers itself, so a worker must not die of the signal first.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        # As gym.make builds it: the configuration's own TimeLimit.
        env = make_gentle_dump(self.env_kwargs, randomize=self.randomize)
        if self.preference is not None:
            from hislo_env.envs.preference import PreferenceConditioned

            env = PreferenceConditioned(env, self.preference)
        env = Monitor(env)
        env.reset(seed=self.seed)
        env.action_space.seed(self.seed)
        return env


TIERS = ("full", "fast")


def _vec_env(
    env_kwargs: dict[str, Any],
    n_envs: int,
    seed: int,
    subproc: bool,
    tier: str = "full",
    preference: tuple[float, float] | None = None,
    randomize: str | None = None,
    fast_config: str | None = None,
):
    """``n_envs`` envs of ``tier``: the full env in processes (one per env) or in this one,
    or the fast tier's batch (one ``VecEnv`` stepping them together, with the fast tier's
    config ``fast_config``, a name or path of configs/fast/, None: its default); with
    ``preference``, every episode draws its own time price (`hislo_env.envs.preference`); with
    ``randomize`` (a name or path of configs/randomize/), its own conditions."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if tier not in TIERS:
        raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
    if fast_config is not None and tier != "fast":
        raise ValueError(f"fast_config = {fast_config!r}: the fast tier's config applies to tier 'fast' only")
    if tier == "fast":
        from hislo_env.agents.fast_vec import FastVecEnv

        kwargs = dict(env_kwargs)
        if randomize is not None:
            kwargs["randomize"] = randomize
        if fast_config is not None:
            kwargs["fast"] = fast_config
        venv = FastVecEnv(n_envs, config=kwargs.pop("config", None), **kwargs)
        venv.seed(seed)
        if preference is not None:
            from hislo_env.agents.preference_vec import PreferenceVecEnv

            venv = PreferenceVecEnv(venv, preference)
            venv.seed(seed)
        return VecMonitor(venv)
    if subproc and n_envs > 1:
        return SubprocVecEnv(
            [
                _EnvFactory(dict(env_kwargs), seed + i, True, preference=preference, randomize=randomize)
                for i in range(n_envs)
            ],
            start_method="forkserver",
        )
    return DummyVecEnv(
        [
            _EnvFactory(dict(env_kwargs), seed + i, preference=preference, randomize=randomize)
            for i in range(n_envs)
        ]
    )


_EPISODE_COLUMNS = [
    "timestep",
    "episode_return",
    "episode_steps",
    "seat_vdv_total",
    "cycle_time_s",
    "spilled_kg",
    "over_truck_s",
]


def _truncate_episodes(path: Path, up_to_step: int) -> None:
    """Keep the rows of episodes that ended by ``up_to_step`` (a resumed run goes on from
    its saved state; episodes logged after it were lost with the process)."""
    if not path.is_file():
        return
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    kept = (
        [rows[0]] + [r for r in rows[1:] if r and int(float(r[0])) <= up_to_step]
        if rows
        else [_EPISODE_COLUMNS]
    )
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows(kept)


def _episode_logger(path: Path, append: bool = False):
    from stable_baselines3.common.callbacks import BaseCallback

    class EpisodeLogger(BaseCallback):
        """Writes every finished training episode (return, seat VDV, cycle time) to a CSV
        and to TensorBoard, from the infos of the episode's last step."""

        def _on_training_start(self) -> None:
            self._fh = open(path, "a" if append and path.is_file() else "w", newline="")  # noqa: SIM115 - closed at training end
            self._csv = csv.writer(self._fh)
            if self._fh.tell() == 0:
                self._csv.writerow(_EPISODE_COLUMNS)

        def _on_step(self) -> bool:
            wrote = False
            for info in self.locals.get("infos", []):
                ep = info.get("episode")
                if ep is None:
                    continue
                wrote = True
                vdv = float(info["seat_vdv"][SEAT_TOTAL])
                self._csv.writerow(
                    [
                        self.num_timesteps,
                        float(ep["r"]),
                        int(ep["l"]),
                        vdv,
                        float(info["cycle_time_s"]),
                        float(info["mass_spilled_kg"]),
                        float(info["over_truck_s"]),
                    ]
                )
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
    """Beside a saved model: its normalisation statistics as JSON (read without pickle)
    and as the zoo's ``vecnormalize.pkl`` (for rl-baselines3-zoo's enjoy), and the
    ``model.json`` sidecar (algorithm, env, whether normalised, policy_kwargs as data)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from hislo_env.agents import sb3_files

    if isinstance(vec_env, VecNormalize):
        sb3_files.save_normalization(vec_env, model_path.parent / "vecnormalize.json")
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


@dataclass
class TrainResult:
    """What `train` did: the model it saved last, the step count, and the signal that
    stopped it (None when it ran to the end)."""

    model: Path
    num_timesteps: int
    interrupted_by: str | None = None


STATE_DIR = "state"  # the latest resumable state of a run


class _Stop:
    """SIGINT / SIGTERM set a flag that the training callback reads between env steps:
    the trainer then saves its state and stops. A second signal stops at once."""

    def __init__(self):
        self.signal: str | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _Stop:
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame) -> None:  # noqa: ANN001 - signal handler signature
        if self.signal is not None:
            raise KeyboardInterrupt  # the second Ctrl-C: the user does not want to wait
        self.signal = signal.Signals(signum).name

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _write_state(run: Path, model, env, algo: str, num_timesteps: int, extra: dict[str, Any]) -> Path:
    """Everything a resumed run needs, written to ``run/state`` atomically (a new folder
    renamed over the old one; ``state.json``, written last, marks it complete)."""
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from hislo_env.agents import sb3_files

    new, cur, old = run / f"{STATE_DIR}.new", run / STATE_DIR, run / f"{STATE_DIR}.old"
    shutil.rmtree(new, ignore_errors=True)
    new.mkdir(parents=True)
    model.save(str(new / "model.zip"))
    if isinstance(env, VecNormalize):
        sb3_files.save_normalization(env, new / "vecnormalize.json")
    if getattr(model, "replay_buffer", None) is not None:
        sb3_files.save_replay_buffer(model.replay_buffer, new / "replay_buffer.npz")
    np_state = np.random.get_state()  # noqa: NPY002 - SB3 seeds and draws from the legacy global RNG
    np.savez(
        new / "rng.npz",
        torch=torch.get_rng_state().numpy(),
        np_keys=np_state[1],
        np_meta=np.array([np_state[2], np_state[3], np_state[4]], dtype=np.float64),
    )
    state = {
        "algo": algo,
        "num_timesteps": int(num_timesteps),
        "n_updates": int(getattr(model, "_n_updates", 0)),
        "episode_num": int(getattr(model, "_episode_num", 0)),
        "action_space_rng": model.action_space.np_random.bit_generator.state,
        "saved": datetime.datetime.now().isoformat(timespec="seconds"),
        **extra,
    }
    (new / "state.json").write_text(json.dumps(state, indent=1))
    shutil.rmtree(old, ignore_errors=True)
    if cur.exists():
        cur.rename(old)
    new.rename(cur)
    shutil.rmtree(old, ignore_errors=True)
    return cur


def find_state(run: str | Path) -> Path | None:
    """The run's latest complete state folder (after a kill between the renames of
    `_write_state`, the old or the new one)."""
    run = Path(run)
    for name in (STATE_DIR, f"{STATE_DIR}.new", f"{STATE_DIR}.old"):  # newest complete first
        if (run / name / "state.json").is_file() and (run / name / "model.zip").is_file():
            return run / name
    return None


def _restore_rng(state_dir: Path, model, state: dict[str, Any]) -> None:
    import torch

    with np.load(state_dir / "rng.npz", allow_pickle=False) as rng:
        torch.set_rng_state(torch.from_numpy(rng["torch"].copy()))
        pos, has_gauss, cached = rng["np_meta"]
        np.random.set_state(("MT19937", rng["np_keys"].copy(), int(pos), int(has_gauss), float(cached)))  # noqa: NPY002
    model.action_space.np_random.bit_generator.state = state["action_space_rng"]


def _restore_evaluations(callback, run: Path, up_to_step: int) -> None:
    """A resumed EvalCallback keeps the earlier evaluations (and the best score) in its
    record instead of starting it over."""
    path = run / "eval" / "evaluations.npz"
    if not path.is_file():
        return
    with np.load(path, allow_pickle=False) as data:
        keep = data["timesteps"] <= up_to_step
        callback.evaluations_timesteps = [int(t) for t in data["timesteps"][keep]]
        callback.evaluations_results = [list(r) for r in data["results"][keep]]
        callback.evaluations_length = [list(r) for r in data["ep_lengths"][keep]]
    if callback.evaluations_results:
        callback.best_mean_reward = float(max(np.mean(r) for r in callback.evaluations_results))


def train(
    hp: Hyperparameters,
    run_dir: str | Path,
    seed: int = 0,
    timesteps: int | None = None,
    n_envs: int | None = None,
    eval_freq: int = 10_000,
    eval_episodes: int = 3,
    checkpoint_freq: int = 20_000,
    subproc: bool = True,
    progress_bar: bool = True,
    device: str = "cpu",
    verbose: int = 0,
    state_every_s: float = 300.0,
    resume: bool = False,
    tier: str = "full",
    preference: tuple[float, float] | None = None,
    init_from: str | Path | None = None,
    randomize: str | None = None,
    fast_config: str | None = None,
) -> TrainResult:
    """Train and save everything in ``run_dir``; returns what was saved last.

    ``init_from`` fine-tunes: the run starts from that model's weights (policy, critics,
    optimiser states, SAC's entropy coefficient) and its observation statistics (which go
    on adapting), e.g. a model trained on the fast tier continued on the full env. The
    architecture of ``hp`` must match it; SAC's replay buffer starts empty (its first
    ``learning_starts`` steps act at random, as in any SAC run).

    The run's state (model, VecNormalize statistics, replay buffer, RNG, counters) is
    saved to ``run/state`` every ``state_every_s`` seconds of wall time, at every
    checkpoint, at the end, and when SIGINT or SIGTERM arrives (the run then stops
    cleanly: ``interrupted_by`` names the signal). ``resume=True`` continues from that
    state: the step counter, the schedules (they follow the step counter), the
    optimisers, the replay buffer, the normaliser and the RNG go on where they were; the
    episodes in progress are started over (their envs cannot be saved), so a resumed run
    is not bit-identical to an uninterrupted one. SAC's state holds the transitions up
    to the saved step; PPO's is taken at the start of a rollout (a partial rollout is
    collected again)."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from hislo_env.agents import sb3_files

    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    n_envs = n_envs or hp.n_envs
    total = int(timesteps or hp.n_timesteps)
    state_dir = find_state(run) if resume else None
    if resume and state_dir is None:
        raise FileNotFoundError(f"{run}: no saved state to resume from ({run / STATE_DIR}/state.json)")
    state = json.loads((state_dir / "state.json").read_text()) if state_dir else None
    start_steps = int(state["num_timesteps"]) if state else 0
    set_random_seed(seed)
    torch.set_num_threads(1)  # the envs use the cores; a small MLP gains nothing from threads

    # A resumed run starts new episodes: seeded past the ones already played.
    env = _vec_env(
        hp.env_kwargs, n_envs, seed + start_steps, subproc, tier, preference, randomize, fast_config
    )
    # One eval env per held-out episode, reseeded before every evaluation, so every
    # evaluation plays the same episodes (seeds EVAL_SEED_OFFSET + seed + i).
    eval_env = _vec_env(
        hp.env_kwargs,
        eval_episodes,
        EVAL_SEED_OFFSET + seed,
        subproc=False,
        tier=tier,
        preference=preference,
        randomize=randomize,  # model selection on the training distribution of conditions
        fast_config=fast_config,
    )
    if hp.normalize is not None:
        env = VecNormalize(env, **hp.normalize)
        eval_env = VecNormalize(
            eval_env,
            training=False,
            norm_reward=False,
            **{k: v for k, v in hp.normalize.items() if k not in ("norm_reward", "training")},
        )
        if state_dir is not None:
            sb3_files.apply_normalization(env, sb3_files.load_normalization(state_dir / "vecnormalize.json"))

    try:
        import tensorboard  # noqa: F401

        tb_dir: str | None = str(run / "tb")
    except ImportError:
        tb_dir = None
        print(
            "tensorboard is not installed (pip install -e '.[train]'): no TensorBoard logs", file=sys.stderr
        )

    resolved = {
        "algo": hp.algo,
        "env_id": ENV_ID if tier == "full" else FAST_ENV_ID,
        "tier": tier,
        "preference_time_cost_per_s": list(preference) if preference is not None else None,
        "seed": seed,
        "n_envs": n_envs,
        "n_timesteps": total,
        "eval": {"freq_steps": eval_freq, "episodes": eval_episodes, "seed_offset": EVAL_SEED_OFFSET + seed},
        "checkpoint_freq_steps": checkpoint_freq,
        "state_every_s": state_every_s,
        "hyperparameters": hp.raw,
        "env_config": env.get_attr("cfg")[0].model_dump(),
        "versions": _versions(),
        "command": " ".join(sys.argv),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "init_from": str(init_from) if init_from is not None else None,
        "randomize": randomize,
        "fast_config": fast_config,
    }
    if state is None:
        (run / "config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    else:
        with open(run / "resumes.log", "a") as fh:  # config.yaml stays the run's first record
            fh.write(
                f"{resolved['started']} resumed at step {start_steps} of {total}: {resolved['command']}\n"
            )
        _truncate_episodes(run / "episodes.csv", start_steps)

    algo_cls = getattr(sb3, hp.algo.upper())
    # A copy: SB3 adds its own keys to the policy_kwargs it is given.
    model = algo_cls(
        hp.policy,
        env,
        seed=seed,
        device=device,
        tensorboard_log=tb_dir,
        verbose=verbose,
        **copy.deepcopy(hp.algo_kwargs),
    )
    if init_from is not None and state_dir is None:
        _initialise_from(model, env, Path(init_from), hp, device)
    if state_dir is not None:
        fresh = model
        model = sb3_files.load_model(state_dir / "model.zip", hp.algo, env=env, device=device, fresh=fresh)
        model.tensorboard_log = tb_dir
        model.num_timesteps = start_steps
        model._n_updates = int(state["n_updates"])
        model._episode_num = int(state["episode_num"])
        if getattr(model, "replay_buffer", None) is not None and (state_dir / "replay_buffer.npz").is_file():
            sb3_files.load_replay_buffer(model.replay_buffer, state_dir / "replay_buffer.npz")
            # The episodes in progress were cut at the save: mark their last transitions as
            # time-outs, so that n-step returns (NStepReplayBuffer) do not run on into the
            # episodes the resumed run writes next to them.
            sb3_files.cut_episodes_at_end(model.replay_buffer)
        del fresh  # its own replay buffer is not needed
        _restore_rng(state_dir, model, state)
        # Loading re-seeded the envs with seed + i (SB3's set_random_seed): the resumed run
        # starts new episodes, seeded past the ones already played.
        env.seed(seed + start_steps)
    best_dir = run / "best"
    on_policy = hp.algo == "ppo"
    # What a loader needs to feed the model: the tier it learned on and, for a
    # preference-conditioned model, the price range its last observation entry spans.
    extra_meta = {
        "tier": tier,
        "preference_time_cost_per_s": list(preference) if preference else None,
        "randomize": randomize,
    }

    class SaveNormalizationWithBest(BaseCallback):
        def _on_step(self) -> bool:
            _save_companions(
                best_dir / "best_model.zip",
                env,
                hp.algo,
                {
                    "timestep": self.num_timesteps,
                    "seed": seed,
                    "policy_kwargs": _kwargs_data(hp),
                    **extra_meta,
                },
            )
            return True

    class HeldOutEval(EvalCallback):
        """Evaluates when the step counter passes a multiple of ``eval_freq`` (so a
        resumed run keeps the schedule), on the same reseeded held-out episodes."""

        def _on_step(self) -> bool:
            due = self.num_timesteps // eval_freq > self._last_k
            if not due:
                return True
            self._last_k = self.num_timesteps // eval_freq
            self.eval_env.seed(EVAL_SEED_OFFSET + seed)
            return super()._on_step()

    class Saver(BaseCallback):
        """Checkpoints every ``checkpoint_freq`` steps (model + statistics, for looking
        back) and the resumable state by wall time, at checkpoints and on a signal."""

        def __init__(self, stop: _Stop):
            super().__init__()
            self.stop = stop
            self.last_state = time.monotonic()
            self.last_k = start_steps // checkpoint_freq
            self.rollout_start = start_steps
            self.saved_steps = start_steps

        def save_state(self) -> None:
            # SAC: the transition of the current step is not in the buffer yet (SB3
            # stores it after the callback): the state is that of the step before.
            steps = (
                self.rollout_start
                if on_policy
                else self.num_timesteps - (n_envs if self.num_timesteps > start_steps else 0)
            )
            _write_state(run, self.model, env, hp.algo, steps, {"total_timesteps": total, "seed": seed})
            self.saved_steps = steps
            self.last_state = time.monotonic()

        def _on_rollout_start(self) -> None:
            self.rollout_start = self.num_timesteps
            if on_policy and time.monotonic() - self.last_state >= state_every_s:
                self.save_state()

        def _on_step(self) -> bool:
            if self.stop.signal is not None:
                self.save_state()
                return False
            k = self.num_timesteps // checkpoint_freq
            if k > self.last_k:
                self.last_k = k
                ckpt = run / "checkpoints" / f"{hp.algo}_{k * checkpoint_freq}_steps.zip"
                ckpt.parent.mkdir(exist_ok=True)
                self.model.save(str(ckpt))
                if isinstance(env, VecNormalize):
                    sb3_files.save_normalization(
                        env, ckpt.parent / f"{hp.algo}_vecnormalize_{k * checkpoint_freq}_steps.json"
                    )
                ckpt.with_name("checkpoints.json").write_text(
                    json.dumps(
                        {
                            "algo": hp.algo,
                            "env_id": ENV_ID,
                            "normalize": isinstance(env, VecNormalize),
                            "policy_kwargs": _kwargs_data(hp),
                        },
                        indent=1,
                    )
                )
                if not on_policy:
                    self.save_state()
            if not on_policy and time.monotonic() - self.last_state >= state_every_s:
                self.save_state()
            return True

    evaluator = HeldOutEval(
        eval_env,
        n_eval_episodes=eval_episodes,
        eval_freq=1,
        best_model_save_path=str(best_dir),
        log_path=str(run / "eval"),
        deterministic=True,
        callback_on_new_best=SaveNormalizationWithBest(),
        verbose=0,
    )
    evaluator._last_k = start_steps // eval_freq
    if state is not None:
        _restore_evaluations(evaluator, run, start_steps)
    with _Stop() as stop:
        saver = Saver(stop)
        callbacks = [_episode_logger(run / "episodes.csv", append=state is not None), evaluator, saver]
        if total > start_steps:
            model.learn(
                total_timesteps=total - start_steps,
                callback=CallbackList(callbacks),
                progress_bar=progress_bar,
                tb_log_name=hp.algo,
                reset_num_timesteps=state is None,
            )
        # A signal during the last update ends learning without another step: the run
        # is then complete and is saved as such below.
        if stop.signal is not None and model.num_timesteps < total:
            env.close()
            eval_env.close()
            return TrainResult(run / STATE_DIR / "model.zip", int(saver.saved_steps), stop.signal)
    final = run / "final" / "model.zip"
    final.parent.mkdir(exist_ok=True)
    model.save(str(final))
    _save_companions(
        final,
        env,
        hp.algo,
        {"timestep": model.num_timesteps, "seed": seed, "policy_kwargs": _kwargs_data(hp), **extra_meta},
    )
    _write_state(
        run,
        model,
        env,
        hp.algo,
        model.num_timesteps,
        {"total_timesteps": total, "seed": seed, "finished": True},
    )
    env.close()
    eval_env.close()
    try:
        plot_learning_curves(run, run / "learning_curves.png")
    except (ValueError, FileNotFoundError) as err:
        print(f"learning curves not plotted: {err}", file=sys.stderr)
    return TrainResult(final, int(model.num_timesteps))


class InitFromError(ValueError):
    """The model to fine-tune from is missing or does not fit the run."""


def check_init_from(source: str | Path, algo: str) -> None:
    """Refuse a model to fine-tune from that is missing or of another kind, before any work."""
    source = Path(source)
    if not source.is_file():
        raise InitFromError(f"init_from: no model file {source}")
    sidecar_path = source.with_suffix(".json")
    if sidecar_path.is_file():
        meta = json.loads(sidecar_path.read_text())
        if meta.get("algo") not in (None, algo):
            raise InitFromError(f"init_from: {source} is a {meta['algo']} model, this run trains {algo}")
        if meta.get("preference_time_cost_per_s"):
            raise InitFromError(
                f"init_from: {source} is preference-conditioned (not supported for fine-tuning)"
            )


def _initialise_from(model, env, source: Path, hp: Hyperparameters, device: str) -> None:
    """Copy a saved model's weights, optimiser states and (SAC) entropy coefficient into the
    fresh ``model``, and its normalisation statistics into ``env``."""
    from hislo_env.agents import sb3_files

    check_init_from(source, hp.algo)
    src = sb3_files.load_model(source, hp.algo, device=device, fresh=model)
    try:
        model.set_parameters(src.get_parameters(), exact_match=True, device=device)
    except (RuntimeError, ValueError) as err:
        raise InitFromError(f"init_from: {source} does not match this run's network ({err})") from None
    if getattr(src, "log_ent_coef", None) is not None and getattr(model, "log_ent_coef", None) is not None:
        model.log_ent_coef.data.copy_(src.log_ent_coef.data)
    stats = source.parent / "vecnormalize.json"
    if hp.normalize is not None:
        if not stats.is_file():
            raise InitFromError(f"init_from: {source} has no {stats.name} beside it (its statistics)")
        sb3_files.apply_normalization(env, sb3_files.load_normalization(stats))


def _kwargs_data(hp: Hyperparameters) -> Any:
    from hislo_env.agents import kwargs_syntax

    return kwargs_syntax.to_data(hp.algo_kwargs.get("policy_kwargs", {}))


def resume_settings(run: str | Path) -> dict[str, Any]:
    """What `train` needs to resume ``run``: from its config.yaml (the hyperparameters
    are parsed again, as data) and its state."""
    run = Path(run)
    cfg_path = run / "config.yaml"
    if not cfg_path.is_file():
        raise FileNotFoundError(f"--resume {run}: not a hislo-train run folder (no config.yaml)")
    cfg = yaml_io.load(cfg_path)
    if find_state(run) is None:
        raise FileNotFoundError(
            f"--resume {run}: no saved state ({run / STATE_DIR}/state.json); the run stopped before "
            "its first save"
        )
    hp = parse_hyperparameters(cfg["hyperparameters"], cfg["algo"], cfg_path)
    state = json.loads((find_state(run) / "state.json").read_text())
    # The total of the latest (re)start: a resume with --timesteps may have raised it.
    total = int(state.get("total_timesteps", cfg["n_timesteps"]))
    return {
        "hp": hp,
        "seed": int(cfg["seed"]),
        "n_envs": int(cfg["n_envs"]),
        "timesteps": total,
        "eval_freq": int(cfg["eval"]["freq_steps"]),
        "eval_episodes": int(cfg["eval"]["episodes"]),
        "checkpoint_freq": int(cfg.get("checkpoint_freq_steps", 20_000)),
        "state_every_s": float(cfg.get("state_every_s", 300.0)),
        "tier": str(cfg.get("tier", "full")),
        "preference": (
            tuple(cfg["preference_time_cost_per_s"]) if cfg.get("preference_time_cost_per_s") else None
        ),
        "randomize": cfg.get("randomize"),
        "fast_config": cfg.get("fast_config"),
    }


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


def plot_learning_curves(
    run: str | Path, out: str | Path, baselines: dict[str, dict[str, float]] | None = None
) -> Path:
    """Reward, seat VDV and cycle time over training (episodes and held-out evaluation),
    with optional horizontal lines for baselines ``{"impulse": {"seat_vdv_total": ...}}``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = Path(run)
    ep = read_episodes(run)
    n = max(1, min(25, ep["timestep"].size // 10))
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    series = (
        ("episode_return", "episode return"),
        ("seat_vdv_total", "seat VDV (health k), m/s$^{1.75}$"),
        ("cycle_time_s", "loading time, s"),
    )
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
        axes[0].errorbar(
            data["timesteps"],
            data["results"].mean(axis=1),
            yerr=data["results"].std(axis=1),
            fmt="o-",
            color="C1",
            ms=4,
            label="held-out evaluation (deterministic)",
        )
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("environment steps")
    fig.suptitle(f"GentleDump training: {run.name}")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def default_config(algo: str, tier: str = "full") -> Path:
    """The embedded zoo file for ``algo`` on ``tier``: configs/train/<algo>.yaml for the full
    env, configs/train/<algo>_fast.yaml for the fast tier's batch (more envs, more steps)."""
    import importlib.resources

    if tier not in TIERS:
        raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
    name = f"{algo.lower()}{'_fast' if tier == 'fast' else ''}.yaml"
    return Path(str(importlib.resources.files("hislo_env.configs") / "train" / name))
