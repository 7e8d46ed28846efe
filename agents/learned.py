"""A trained Stable-Baselines3 agent behind the scripted-policy interface.

`LearnedPolicy.load("runs/ppo/best_model.zip")` finds the algorithm from the zip itself
and the observation normalisation (``vecnormalize.json``) next to it, as `hislo-train`
saves them, without unpickling anything (`hislo_env.agents.sb3_files`), so
`hislo-eval --policy model.zip` evaluates a trained agent exactly like a scripted one.
Actions are the deterministic ones (the mean of the Gaussian policy), so evaluation is
reproducible.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from hislo_env import ENV_ID, FAST_ENV_ID
from hislo_env.envs.contract import ActionLimits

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
        try:
            algo = json.loads(sidecar.read_text()).get("algo")
        except (json.JSONDecodeError, AttributeError) as err:
            raise ValueError(f"{sidecar}: not a model sidecar ({err})") from None
        if algo:
            if str(algo).upper() not in ("PPO", "SAC", "TD3"):
                raise ValueError(f"{sidecar}: algo = {algo!r}: expected ppo, sac or td3")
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
    raise ValueError(
        f"{path}: cannot tell which algorithm saved it (policy module {module!r}); "
        f"write a {sidecar.name} with 'algo'"
    )


ENV_IDS = (ENV_ID, FAST_ENV_ID)


def find_vecnormalize(path: str | Path) -> Path | None:
    """The VecNormalize statistics saved with the model: a checkpoint's own
    (``<prefix>_vecnormalize_<N>_steps.json`` beside ``<prefix>_<N>_steps.zip``), else
    ``vecnormalize.json`` beside it (hislo-train), else the zoo's
    ``<env id with / as ->/vecnormalize.json`` beside it; for each name the JSON file
    (data) first, then the ``.pkl`` (a pickle, read only when trusted)."""
    path = Path(path)
    folder = path.parent
    prefix, sep, rest = path.stem.rpartition("_")
    stems = []
    if sep and rest == "steps":
        head, _, steps = prefix.rpartition("_")
        stems.append(folder / f"{head}_vecnormalize_{steps}_steps")
    # rl-zoo names the folder after the env it trained on: the full env's or the fast tier's id.
    stems += [folder / "vecnormalize"] + [folder / env.replace("/", "-") / "vecnormalize" for env in ENV_IDS]
    candidates = [stem.with_suffix(ext) for stem in stems for ext in (".json", ".pkl")]
    return next((c for c in candidates if c.is_file()), None)


class LearnedPolicy:
    """Deterministic actions of a saved SB3 model, with its saved observation scaling."""

    def __init__(
        self, model, obs_rms=None, clip_obs: float = 10.0, epsilon: float = 1e-8, name: str = "learned"
    ):
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon
        self.name = name
        # A preference-conditioned model (hislo-train --preference) observes the time price
        # as one more entry: `with_time_cost` sets the price the policy is told.
        self.preference: tuple[float, float] | None = None
        self.time_cost_per_s: float | None = None

    def with_time_cost(self, time_cost_per_s: float) -> LearnedPolicy:
        """Tell a preference-conditioned model the time price (per second over the truck)."""
        if self.preference is None:
            raise ValueError(f"{self.name} is not preference-conditioned: it takes no time_cost_per_s")
        low, high = self.preference
        if not low <= time_cost_per_s <= high:
            raise ValueError(
                f"time_cost_per_s must lie in the model's range [{low}, {high}], got {time_cost_per_s}"
            )
        self.time_cost_per_s = float(time_cost_per_s)
        return self

    @classmethod
    def load(
        cls, path: str | Path, device: str = "cpu", trust_pickle: bool = False, normalize: bool | None = None
    ) -> LearnedPolicy:
        """See `_load`; a preference-conditioned model gets its price range from ``model.json``."""
        policy = cls._load(path, device, trust_pickle, normalize)
        sidecar = Path(path).with_suffix(".json")
        if sidecar.is_file():
            pref = json.loads(sidecar.read_text()).get("preference_time_cost_per_s")
            if pref:
                policy.preference = (float(pref[0]), float(pref[1]))
                policy.time_cost_per_s = float(np.sqrt(pref[0] * pref[1]))
        return policy

    @classmethod
    def _load(
        cls, path: str | Path, device: str = "cpu", trust_pickle: bool = False, normalize: bool | None = None
    ) -> LearnedPolicy:
        """Load a model and its observation normalisation, without unpickling anything
        unless ``trust_pickle`` (see `hislo_env.agents.sb3_files`).

        ``normalize``: None (default) takes what the model's ``model.json`` says and
        refuses a model whose statistics are missing; a model without a sidecar and
        without statistics is refused too (nothing tells whether it was trained on
        normalised observations), unless ``normalize=False`` says it was not."""
        from hislo_env.agents import sb3_files

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"--policy {path}: no such model file")
        algo = algorithm_of(path)
        sidecar_path = path.with_suffix(".json")
        if not sidecar_path.is_file() and path.stem.endswith("_steps"):
            sidecar_path = path.with_name("checkpoints.json")  # hislo-train's checkpoints share one
        sidecar = json.loads(sidecar_path.read_text()) if sidecar_path.is_file() else None
        try:
            model = sb3_files.load_model(
                path, algo, device=device, sidecar=sidecar, trust_pickle=trust_pickle
            )
        except sb3_files.UnsafeModelError as err:
            raise sb3_files.UnsafeModelError(
                f"{err}; SB3 model files can run code when unpickled: pass --trust-pickle "
                "(trust_pickle=True) only for a file from a trusted source"
            ) from None
        expects = bool(sidecar.get("normalize", False)) if sidecar is not None else None
        if normalize is False:
            return cls(model, name=str(path))
        norm_path = find_vecnormalize(path)
        if norm_path is None:
            if expects or normalize:
                raise FileNotFoundError(
                    f"{path} was trained with VecNormalize but its statistics "
                    f"(vecnormalize.json) are missing beside it: refusing to run it unnormalised"
                )
            if expects is None:
                raise ValueError(
                    f"{path}: no {sidecar_path.name} and no vecnormalize.json or .pkl beside it "
                    f"(nor in {' or '.join(e.replace('/', '-') + '/' for e in ENV_IDS)} there), so "
                    "nothing says whether it was trained on normalised observations. If it was, put "
                    "its statistics beside it as vecnormalize.json (python -m "
                    "hislo_env.agents.sb3_files converts a .pkl); only if it was not, pass "
                    "--no-normalize (normalize=False): a normalised model run on raw observations "
                    "acts wrongly without any error"
                )
            return cls(model, name=str(path))
        if norm_path.suffix == ".json":
            stats = sb3_files.load_normalization(norm_path)
            if not stats["norm_obs"]:
                return cls(model, name=str(path))
            return cls(
                model,
                SimpleNamespace(**stats["obs_rms"]),
                stats["clip_obs"],
                stats["epsilon"],
                name=str(path),
            )
        if not trust_pickle:
            raise sb3_files.UnsafeModelError(
                f"{norm_path}: the normalisation statistics are a pickle, which can run code when loaded; "
                "pass --trust-pickle (trust_pickle=True) for a file from a trusted source, or convert "
                "it once with `python -m hislo_env.agents.sb3_files PKL` (writes vecnormalize.json)"
            )
        with open(norm_path, "rb") as fh:
            vec_norm = pickle.load(fh)  # noqa: S301 - explicit opt-in above
        if not getattr(vec_norm, "norm_obs", False):
            return cls(model, name=str(path))
        return cls(model, vec_norm.obs_rms, float(vec_norm.clip_obs), float(vec_norm.epsilon), name=str(path))

    def reset(self) -> None:
        """Stateless (MLP policies)."""

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return np.asarray(obs, dtype=np.float32)
        scaled = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)

    def act(self, obs: np.ndarray, limits: ActionLimits) -> np.ndarray:
        obs = np.asarray(obs)
        if self.preference is not None:
            from hislo_env.envs.preference import price_feature

            obs = np.append(obs, price_feature(self.time_cost_per_s, *self.preference)).astype(np.float32)
        action, _ = self.model.predict(self.normalize(obs), deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)

    def params(self) -> dict[str, str]:
        out = {"model": self.name}
        if self.preference is not None:
            out["time_cost_per_s"] = f"{self.time_cost_per_s:g}"
        return out
