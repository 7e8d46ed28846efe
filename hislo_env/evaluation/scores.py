"""The benchmark's normalised score: per held-out seed 0 = the dissertation's impulse
dumping, 100 = the oracle of that seed (`hislo_env.evaluation.oracle`, refined on the full
env), averaged over the seeds, like the normalised scores of D4RL and Atari.

    score(seed) = 100 (R - R_impulse(seed)) / (R_oracle(seed) - R_impulse(seed))

Where the oracle gains little over impulse on a seed (on the full env the gap is a few
tenths of a return unit, the size of the return's seed-to-seed scatter from spillage), that
seed's score is large in either direction and the mean over seeds is noisy; the score of
the means, 100 (mean R - mean R_impulse) / (mean R_oracle - mean R_impulse), is reported
beside it (``of_means``) as the steadier figure.

The two reference returns of every seed are shipped in ``hislo_env/reference/
score_reference_v2.json`` (written by ``python bench/normalised_scores.py
--write-reference`` from ``hislo-oracle --json``), so that ``hislo-eval`` and
``hislo-compare`` score a policy without re-running the oracle. A score is given only for
what the reference was measured on: the same env id and the default configuration (any
override changes the episodes) and the seeds it holds; otherwise the reason is given.
"""

from __future__ import annotations

import importlib.resources
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hislo_env.evaluation.oracle import normalised_score

REFERENCE_FILE = "score_reference_v2.json"
SCHEMA = "hislo-score-reference/1"


@dataclass(frozen=True)
class ScoreReference:
    """Per seed, the impulse and the oracle return on ``env_id`` with the default config."""

    env_id: str
    impulse: dict[int, float]
    oracle: dict[int, float]
    source: str
    mujoco: str

    def __post_init__(self) -> None:
        if set(self.impulse) != set(self.oracle):
            raise ValueError("score reference: impulse and oracle must cover the same seeds")

    @property
    def seeds(self) -> list[int]:
        return sorted(self.impulse)

    def to_json(self) -> dict[str, Any]:
        return {
            "format": SCHEMA,
            "env_id": self.env_id,
            "source": self.source,
            "mujoco": self.mujoco,
            "seeds": {str(s): {"impulse": self.impulse[s], "oracle": self.oracle[s]} for s in self.seeds},
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ScoreReference:
        if data.get("format") != SCHEMA:
            raise ValueError(f"score reference: format must be {SCHEMA!r}, got {data.get('format')!r}")
        seeds = data["seeds"]
        return cls(
            env_id=data["env_id"],
            impulse={int(s): float(v["impulse"]) for s, v in seeds.items()},
            oracle={int(s): float(v["oracle"]) for s, v in seeds.items()},
            source=data["source"],
            mujoco=data["mujoco"],
        )


def load_reference(path: str | Path | None = None) -> ScoreReference:
    """The shipped reference (or the file at ``path``)."""
    if path is None:
        text = (importlib.resources.files("hislo_env.reference") / REFERENCE_FILE).read_text()
    else:
        text = Path(path).read_text()
    return ScoreReference.from_json(json.loads(text))


def reference_from_oracle(oracle_result: dict[str, Any], env_id: str, source: str) -> ScoreReference:
    """The reference of a ``hislo-oracle --json`` file (return objective, full env verified)."""
    if oracle_result.get("objective", "return") != "return":
        raise ValueError(
            f"score reference: the oracle must maximise the return, this one ran "
            f"--objective {oracle_result['objective']}"
        )
    rows = [r for r in oracle_result["results"] if "full" in r and "impulse_full" in r]
    if not rows:
        raise ValueError("score reference: the oracle file has no full-env results (ran with --no-verify?)")
    return ScoreReference(
        env_id=env_id,
        impulse={int(r["seed"]): float(r["impulse_full"]["return"]) for r in rows},
        oracle={int(r["seed"]): float(r["full"]["return"]) for r in rows},
        source=source,
        mujoco=oracle_result.get("mujoco", "unknown"),
    )


def score(
    returns_by_seed: dict[int, float],
    env_id: str | None,
    config: dict[str, Any] | None,
    reference: ScoreReference | None = None,
) -> dict[str, Any]:
    """The normalised score of episodes (seed -> return) on ``env_id`` with ``config`` (the
    resolved env config as a dict, None for the default): mean and spread over the seeds
    the reference holds, each seed's score, and the seeds left out; or
    ``{"available": False, "reason": ...}`` when the reference does not apply."""
    from hislo_env.envs.gentle_dump import default_config

    ref = reference or load_reference()
    if env_id != ref.env_id:
        return {"available": False, "reason": f"the reference is for {ref.env_id}, not {env_id}"}
    if config is not None and config != default_config():
        return {"available": False, "reason": "the config differs from the default one the reference used"}
    seeds = [s for s in sorted(returns_by_seed) if s in ref.impulse]
    if not seeds:
        return {
            "available": False,
            "reason": f"no episode on the reference's seeds {ref.seeds[0]}-{ref.seeds[-1]}",
        }
    per_seed = normalised_score(
        np.array([returns_by_seed[s] for s in seeds]),
        np.array([ref.impulse[s] for s in seeds]),
        np.array([ref.oracle[s] for s in seeds]),
    )
    ok = np.isfinite(per_seed)
    values = per_seed[ok]
    kept = [s for s, good in zip(seeds, ok, strict=True) if good]
    r, i, o = (np.array([d[s] for s in kept]) for d in (returns_by_seed, ref.impulse, ref.oracle))
    of_means = 100.0 * (r.mean() - i.mean()) / (o.mean() - i.mean()) if kept else float("nan")
    return {
        "available": True,
        "mean": float(values.mean()) if values.size else float("nan"),
        "of_means": float(of_means),
        "std": float(values.std(ddof=1)) if values.size > 1 else 0.0,
        "n": int(values.size),
        "per_seed": {
            str(s): (float(v) if np.isfinite(v) else None) for s, v in zip(seeds, per_seed, strict=True)
        },
        "above_oracle": int(np.sum(values > 100.0)),
        "seeds_without_gap": [s for s, good in zip(seeds, ok, strict=True) if not good],
        "seeds_not_in_reference": [s for s in sorted(returns_by_seed) if s not in ref.impulse],
        "reference": ref.source,
    }
