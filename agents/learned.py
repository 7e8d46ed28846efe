"""A trained Stable-Baselines3 agent behind the scripted-policy interface.

`LearnedPolicy.load("runs/ppo/best_model.zip")` finds the algorithm from the zip itself
and the observation normalisation (``vecnormalize.pkl``) next to it, as `hislo-train`
and rl-baselines3-zoo save them, so `hislo-eval --policy model.zip` evaluates a trained
agent exactly like a scripted one. Actions are the deterministic ones (the mean of the
Gaussian policy), so evaluation is reproducible.
"""

from __future__ import annotations

import json
import pickle
import warnings
import zipfile
from pathlib import Path

import numpy as np
from hislo_env.agents.scripted import Limits

from hislo_env import ENV_ID

# Policy-class module inside the zip's "data" -> algorithm class.
_ALGORITHMS = {
    "stable_baselines3.ppo": "PPO",
    "stable_baselines3.sac": "SAC",
    "stable_baselines3.td3": "TD3",
    "stable_baselines3.common.policies": None,  # shared policies: ask the sidecar
}


def algorithm_of(path: str | Path) -> str:
    """The SB3 algorithm that saved ``path`` (from hislo-train's sidecar, or the zip)."""
    path = Path(path)
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        algo = json.loads(sidecar.read_text()).get("algo")
        if algo:
            return str(algo).upper()
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not a Stable-Baselines3 model zip ({err})") from None
    module = data.get("policy_class", {}).get("__module__", "")
    for prefix, algo in _ALGORITHMS.items():
        if module.startswith(prefix) and algo:
            return algo
    # On-policy algorithms keep n_steps, off-policy ones a replay buffer size.
    if "buffer_size" in data:
        return "SAC"
    if "n_steps" in data:
        return "PPO"
    raise ValueError(f"{path}: cannot tell which algorithm saved it (policy module {module!r}); write a {sidecar.name} with 'algo'")


def find_vecnormalize(path: str | Path) -> Path | None:
    """The VecNormalize statistics saved with the model: a checkpoint's own
    (``<prefix>_vecnormalize_<N>_steps.pkl`` beside ``<prefix>_<N>_steps.zip``), else
    ``vecnormalize.pkl`` beside it (hislo-train), else the zoo's
    ``<env id with / as ->/vecnormalize.pkl`` beside it."""
    path = Path(path)
    folder = path.parent
    prefix, sep, rest = path.stem.rpartition("_")
    candidates = []
    if sep and rest == "steps":
        head, _, steps = prefix.rpartition("_")
        candidates.append(folder / f"{head}_vecnormalize_{steps}_steps.pkl")
    candidates += [folder / "vecnormalize.pkl", folder / ENV_ID.replace("/", "-") / "vecnormalize.pkl"]
    return next((c for c in candidates if c.is_file()), None)


class LearnedPolicy:
    """Deterministic actions of a saved SB3 model, with its saved observation scaling."""

    def __init__(self, model, obs_rms=None, clip_obs: float = 10.0, epsilon: float = 1e-8, name: str = "learned"):
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon
        self.name = name

    @classmethod
    def load(cls, path: str | Path, device: str = "cpu") -> LearnedPolicy:
        import stable_baselines3 as sb3

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"--policy {path}: no such model file")
        algo = algorithm_of(path)
        with warnings.catch_warnings():
            # A model trained with n-step returns saved its NStepReplayBuffer class; SB3
            # warns at load that n_steps is "ignored", which only matters for training.
            warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored")
            model = getattr(sb3, algo).load(path, device=device)
        obs_rms, clip, eps = None, 10.0, 1e-8
        norm_path = find_vecnormalize(path)
        sidecar = path.with_suffix(".json")
        expects = sidecar.is_file() and bool(json.loads(sidecar.read_text()).get("normalize", False))
        if norm_path is None and expects:
            raise FileNotFoundError(f"{path} was trained with VecNormalize but its statistics (vecnormalize.pkl) are missing")
        if norm_path is not None:
            with open(norm_path, "rb") as fh:
                vec_norm = pickle.load(fh)
            if getattr(vec_norm, "norm_obs", False):
                obs_rms, clip, eps = vec_norm.obs_rms, float(vec_norm.clip_obs), float(vec_norm.epsilon)
        return cls(model, obs_rms, clip, eps, name=str(path))

    def reset(self) -> None:
        """Stateless (MLP policies)."""

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return np.asarray(obs, dtype=np.float32)
        scaled = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)

    def act(self, obs: np.ndarray, limits: Limits) -> np.ndarray:
        action, _ = self.model.predict(self.normalize(np.asarray(obs)), deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)

    def params(self) -> dict[str, str]:
        return {"model": self.name}
