"""Stable-Baselines3 files without pickle: models, normalisation statistics, replay buffers.

An SB3 model zip holds tensors (``*.pth``, which SB3 reads with
``torch.load(weights_only=True)``: data only) and a JSON ``data`` file in which every
value JSON cannot hold (the policy class, the spaces, the schedules, the replay buffer
class, ...) is a base64 *cloudpickle*. ``PPO.load`` unpickles them, and unpickling runs
whatever code the file's author put there. `load_model` never does: it reads ``data``
as JSON and hands SB3 a replacement for every pickled entry (``custom_objects``, which
SB3 uses *instead of* unpickling), built from names on an allow-list, the readable
parts SB3 writes beside each pickle, and the model's ``model.json`` sidecar. An entry it
cannot replace is an error that says so; ``trust_pickle=True`` (``--trust-pickle`` on
the command line) is the explicit opt-in to SB3's own loader, for files from a trusted
source only.

VecNormalize statistics are written as JSON (`save_normalization`), read back without
pickle (`load_normalization`); ``vecnormalize.pkl`` is still written beside them for
rl-baselines3-zoo, and read only with ``trust_pickle``. Replay buffers are saved as
``.npz`` of their arrays (`save_replay_buffer`), read with ``allow_pickle=False``.
"""

from __future__ import annotations

import importlib
import json
import re
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

NORMALIZATION_FORMAT = "hislo-vecnormalize/1"

# Classes a model's data may name, by module: only these modules are imported and only
# subclasses of the expected base are accepted.
_POLICY_MODULES = (
    "stable_baselines3.common.policies",
    "stable_baselines3.sac.policies",
    "stable_baselines3.td3.policies",
    "stable_baselines3.ppo.policies",
)
_BUFFER_MODULES = ("stable_baselines3.common.buffers",)
# Pickled entries a policy does not need to act (training state): replaced by None.
_TRAINING_STATE = (
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
    "action_noise",
)


class UnsafeModelError(ValueError):
    """A model file has a pickled entry that cannot be replaced without unpickling it."""


def read_data(path: str | Path) -> dict[str, Any]:
    """The JSON ``data`` of an SB3 zip, pickled entries left as they are (dicts)."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            return json.loads(zf.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, OSError) as err:
        raise ValueError(f"{path}: not a Stable-Baselines3 model zip ({err})") from None


def _is_pickled(value: Any) -> bool:
    return isinstance(value, dict) and ":serialized:" in value


def _class_from_readable(
    entry: dict[str, Any], modules: tuple[str, ...], base_name: str, key: str, path: Path
) -> type:
    """The class a pickled class entry names: its module (``__module__``) and its name
    (from the readable ``<function Name.__init__ ...>``), both on the allow-list."""
    module = str(entry.get("__module__", ""))
    match = re.match(r"<function (\w+)\.__init__", str(entry.get("__init__", "")))
    if module not in modules or match is None:
        raise UnsafeModelError(
            f"{path}: '{key}' is a pickled class from module {module!r}, not on the allow-list "
            f"{list(modules)}"
        )
    cls = getattr(importlib.import_module(module), match.group(1), None)
    base = getattr(importlib.import_module(modules[0]), base_name)
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise UnsafeModelError(f"{path}: '{key}' names {module}.{match.group(1)}, not a {base_name}")
    return cls


def _box_from_readable(entry: dict[str, Any], key: str, path: Path, bounded: bool):
    """A Box from the readable part of a pickled Box: dtype and shape; bounds from
    scalar low/high (or +-inf when ``bounded`` is False: an observation space's bounds
    do not enter an MLP policy)."""
    import gymnasium as gym

    if "Box" not in str(entry.get(":type:", "")):
        raise UnsafeModelError(
            f"{path}: '{key}' is a pickled {entry.get(':type:')}, only Box spaces are read safely"
        )
    raw_shape = entry.get("_shape")
    if not (isinstance(raw_shape, list) and all(isinstance(n, int) and n >= 0 for n in raw_shape)):
        raise UnsafeModelError(f"{path}: '{key}' has no readable shape ({raw_shape!r})")
    shape = tuple(raw_shape)
    try:
        dtype = np.dtype(str(entry.get("dtype", "float32")))
    except TypeError:
        raise UnsafeModelError(f"{path}: '{key}' has an unreadable dtype {entry.get('dtype')!r}") from None
    if not bounded:
        return gym.spaces.Box(-np.inf, np.inf, shape=shape, dtype=dtype)
    try:
        low, high = float(entry["low_repr"]), float(entry["high_repr"])
    except (KeyError, TypeError, ValueError):
        # Gymnasium >= 1.4 leaves low_repr / high_repr None on a space that crossed a
        # process boundary (SubprocVecEnv); the bounds are also stored as numpy's text.
        low, high = (_bounds_from_text(entry.get(k), shape, dtype) for k in ("low", "high"))
        if low is None or high is None:
            raise UnsafeModelError(
                f"{path}: '{key}' has bounds that its readable part does not hold exactly"
            ) from None
    return gym.spaces.Box(low, high, shape=shape, dtype=dtype)


def _bounds_from_text(text: Any, shape: tuple[int, ...], dtype: np.dtype) -> np.ndarray | None:
    """numpy's text of a bounds array ('[-1. -1.]', wrapped over lines) as an array of
    ``shape`` and ``dtype``, or None unless the text gives it exactly: numpy prints at
    most 8 decimals, so a value the text rounds (0.0123456789) is refused, not guessed;
    round bounds such as the env's action box (-1, 1) pass."""
    if not isinstance(text, str) or "..." in text:
        return None
    try:
        values = np.array(text.replace("[", " ").replace("]", " ").split(), dtype=np.float64)
    except ValueError:
        return None
    if values.size != int(np.prod(shape)):
        return None
    typed = values.astype(dtype)
    if not np.array_equal(typed.astype(np.float64), values, equal_nan=True):
        return None  # the printed decimals are not a value of this dtype: rounded
    return typed.reshape(shape)


def safe_custom_objects(
    path: str | Path, sidecar: dict[str, Any] | None = None, fresh=None
) -> dict[str, Any]:
    """A replacement for every pickled entry of ``path``'s data (see the module docstring).

    ``fresh``: a model built from the same hyperparameters (resuming a run): its own
    attributes replace the pickled ones. Otherwise they are rebuilt for acting: the
    policy class and replay buffer class from the allow-list, the spaces from their
    readable parts, constant schedules, ``policy_kwargs`` from the sidecar."""
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

    from hislo_env.agents import kwargs_syntax

    path = Path(path)
    data = read_data(path)
    objects: dict[str, Any] = {}
    for key, value in data.items():
        if not _is_pickled(value):
            continue
        if key in _TRAINING_STATE:
            objects[key] = None
        elif fresh is not None and hasattr(fresh, key):
            objects[key] = getattr(fresh, key)
        elif key == "policy_class":
            objects[key] = _class_from_readable(value, _POLICY_MODULES, "BasePolicy", key, path)
        elif key in ("replay_buffer_class", "rollout_buffer_class"):
            objects[key] = _class_from_readable(value, _BUFFER_MODULES, "BaseBuffer", key, path)
        elif key in ("observation_space", "action_space"):
            objects[key] = _box_from_readable(value, key, path, bounded=key == "action_space")
        elif key in ("lr_schedule", "learning_rate", "clip_range", "clip_range_vf"):
            objects[key] = _constant(0.0)  # training schedules; acting does not use them
        elif key == "train_freq":
            objects[key] = TrainFreq(1, TrainFrequencyUnit.STEP)
        elif key == "policy_kwargs" and sidecar and "policy_kwargs" in sidecar:
            objects[key] = kwargs_syntax.from_yaml(
                sidecar["policy_kwargs"], f"{path.with_suffix('.json')}: policy_kwargs"
            )
        else:
            raise UnsafeModelError(
                f"{path}: data entry '{key}' is a pickled {value.get(':type:', 'object')} that cannot be "
                "replaced without running it"
            )
    if fresh is None and "buffer_size" in data:
        objects["buffer_size"] = 1  # acting needs no replay buffer: do not allocate one
    return objects


def _constant(value: float) -> Callable[[float], float]:
    from stable_baselines3.common.utils import ConstantSchedule

    return ConstantSchedule(value)


def load_model(
    path: str | Path,
    algo: str,
    env=None,
    device: str = "cpu",
    sidecar: dict[str, Any] | None = None,
    fresh=None,
    trust_pickle: bool = False,
):
    """An SB3 model from ``path``, without unpickling unless ``trust_pickle``."""
    import warnings

    import stable_baselines3 as sb3

    cls = getattr(sb3, algo.upper())
    objects = None if trust_pickle else safe_custom_objects(path, sidecar, fresh)
    with warnings.catch_warnings():
        # A model trained with n-step returns saved its NStepReplayBuffer class; SB3
        # warns at load that n_steps is "ignored", which only matters for training.
        warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored")
        return cls.load(path, env=env, device=device, custom_objects=objects)


# ---------------------------------------------------------------- normalisation
def _rms(rms) -> dict[str, Any]:
    return {
        "mean": np.asarray(rms.mean, dtype=float).tolist(),
        "var": np.asarray(rms.var, dtype=float).tolist(),
        "count": float(rms.count),
    }


def normalization_data(vec_norm) -> dict[str, Any]:
    """A VecNormalize's statistics and settings as JSON-safe data (exact: JSON floats
    round-trip)."""
    return {
        "format": NORMALIZATION_FORMAT,
        "norm_obs": bool(vec_norm.norm_obs),
        "norm_reward": bool(vec_norm.norm_reward),
        "clip_obs": float(vec_norm.clip_obs),
        "clip_reward": float(vec_norm.clip_reward),
        "gamma": float(vec_norm.gamma),
        "epsilon": float(vec_norm.epsilon),
        "obs_rms": _rms(vec_norm.obs_rms),
        "ret_rms": _rms(vec_norm.ret_rms),
        # An unpickled VecNormalize has no venv, and attribute lookups then recurse: read
        # its own __dict__ (returns is absent from older files).
        "returns": np.asarray(vars(vec_norm).get("returns", []), dtype=float).tolist(),
    }


def save_normalization(vec_norm, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(normalization_data(vec_norm)))
    return path


def load_normalization(path: str | Path) -> dict[str, Any]:
    """The statistics `save_normalization` wrote, checked, with arrays as numpy."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not readable normalisation statistics ({err})") from None
    if not isinstance(data, dict) or data.get("format") != NORMALIZATION_FORMAT:
        raise ValueError(f"{path}: not a {NORMALIZATION_FORMAT} file")
    try:
        for name in ("obs_rms", "ret_rms"):
            data[name] = {k: np.asarray(data[name][k], dtype=np.float64) for k in ("mean", "var", "count")}
            if not all(np.all(np.isfinite(v)) for v in data[name].values()) or np.any(data[name]["var"] < 0):
                raise ValueError(f"{path}: {name} holds non-finite values or a negative variance")
        data["returns"] = np.asarray(data["returns"], dtype=np.float64)
        for key in ("clip_obs", "clip_reward", "gamma", "epsilon"):
            data[key] = float(data[key])
        for key in ("norm_obs", "norm_reward"):
            data[key] = bool(data[key])
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(
            f"{path}: malformed normalisation statistics ({type(err).__name__}: {err})"
        ) from None
    return data


def apply_normalization(vec_norm, data: dict[str, Any]) -> None:
    """Put statistics read by `load_normalization` into a VecNormalize."""
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(vec_norm, name)
        if np.shape(rms.mean) != np.shape(data[name]["mean"]):
            raise ValueError(
                f"{name}: shape {np.shape(data[name]['mean'])} does not match the env's {np.shape(rms.mean)}"
            )
        rms.mean, rms.var, rms.count = (
            data[name]["mean"].copy(),
            data[name]["var"].copy(),
            float(data[name]["count"]),
        )
    for key in ("clip_obs", "clip_reward", "gamma", "epsilon", "norm_obs", "norm_reward"):
        setattr(vec_norm, key, data[key])
    if data["returns"].shape == np.shape(vars(vec_norm).get("returns")):
        vec_norm.returns = data["returns"].copy()


# ---------------------------------------------------------------- replay buffer
def save_replay_buffer(buffer, path: str | Path) -> Path:
    """The filled part of a replay buffer's arrays, its position and ``full`` flag."""
    arrays = {k: v for k, v in vars(buffer).items() if isinstance(v, np.ndarray)}
    rows = buffer.buffer_size if buffer.full else buffer.pos
    out = {
        f"array_{k}": v[:rows] for k, v in arrays.items() if v.ndim >= 1 and v.shape[0] == buffer.buffer_size
    }
    out.update(
        pos=np.int64(buffer.pos),
        full=np.bool_(buffer.full),
        buffer_size=np.int64(buffer.buffer_size),
        n_envs=np.int64(buffer.n_envs),
    )
    path = Path(path)
    with open(path, "wb") as fh:
        np.savez(fh, **out)
    return path


def load_replay_buffer(buffer, path: str | Path) -> None:
    """Fill a freshly built replay buffer of the same size from `save_replay_buffer`."""
    with np.load(path, allow_pickle=False) as data:
        if int(data["buffer_size"]) != buffer.buffer_size or int(data["n_envs"]) != buffer.n_envs:
            raise ValueError(
                f"{path}: a buffer of {int(data['buffer_size'])} x {int(data['n_envs'])} envs, "
                f"not {buffer.buffer_size} x {buffer.n_envs}"
            )
        for key in data.files:
            if key.startswith("array_"):
                name = key.removeprefix("array_")
                target = getattr(buffer, name)
                target[: data[key].shape[0]] = data[key]
        buffer.pos, buffer.full = int(data["pos"]), bool(data["full"])


def cut_episodes_at_end(buffer) -> None:
    """Mark the newest transition of every env as a time-out (unless it ended its
    episode): after a resume the next transitions belong to new episodes."""
    if buffer.pos == 0 and not buffer.full:
        return
    last = (buffer.pos - 1) % buffer.buffer_size
    buffer.timeouts[last] = np.logical_or(
        buffer.timeouts[last], np.logical_not(buffer.dones[last].astype(bool))
    )


def convert_pickle(pkl: str | Path, out: str | Path | None = None) -> Path:
    """Unpickle a VecNormalize file you trust and write its statistics as JSON."""
    import pickle

    pkl = Path(pkl)
    with open(pkl, "rb") as fh:
        vec_norm = pickle.load(fh)  # noqa: S301 - the caller vouches for the file
    return save_normalization(vec_norm, out or pkl.with_suffix(".json"))


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 2 or not sys.argv[1].endswith(".pkl"):
        sys.exit(
            "usage: python -m hislo_env.agents.sb3_files "
            "TRUSTED_VECNORMALIZE.pkl  (writes the .json beside it)"
        )
    print(f"wrote {convert_pickle(sys.argv[1])}")
