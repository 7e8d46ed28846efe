"""`hislo-dataset`: offline-RL datasets of GentleDump episodes in Minari's format.

    hislo-dataset --id hislo/gentle-dump-scripted-v0 --policy impulse \\
        --policy constant:rate_fraction=0.25,height_m=1.8 --policy agents/trained/sac_gentle_dump.zip \\
        --episodes 20 --seed 0
    python -c "import minari; ds = minari.load_dataset('hislo/gentle-dump-scripted-v0'); env = ds.recover_environment()"

Every ``--policy`` (a scripted policy ``NAME[:K=V,...]`` or a trained model ``.zip``)
plays ``--episodes`` episodes on seeds ``--seed``, ``--seed + 1``, ... (the same seeds
for every policy, so the dataset pairs them). The episodes go into Minari's
EpisodeBuffer on ``gym.make("hislo/GentleDump-v1", config=...)``, so the dataset
records the env spec (entry point and config) and ``recover_environment()`` rebuilds
the same env; replaying an episode's actions from its seed gives the same episode. With
``--record-infos`` the numeric info of every step is kept (seat VDV and a_w, masses, bed
force, reward terms, ...). The dataset's metadata says which policies made it, in which
order (``--episodes`` each), and the versions of hislo_env and MuJoCo (the physics is
that of the pinned MuJoCo version).

Datasets are written to Minari's folder (``MINARI_DATASETS_PATH``, by default
``~/.minari/datasets``), or under ``--root``. Needs the datasets extra
(``pip install -e ".[datasets]"``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np


def _numeric(info: dict) -> dict:
    """Minari wants every step's info to have the same keys and array-like values: the
    numeric entries as 1-D arrays (``phase`` is a string and is left out; Minari's arrow
    storage cannot decode 0-D arrays)."""
    return {k: np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in info.items() if isinstance(v, (bool, int, float, np.ndarray, np.number))}


def build_dataset(dataset_id: str, policies: list[str], episodes: int, seed: int, overrides: dict, record_infos: bool,
                  data_format: str = "arrow", trust_pickle: bool = False, progress: bool = True, author: str = "hislo_env",
                  author_email: str | None = None, code_permalink: str | None = None):  # fmt: skip
    """Collect the episodes and write the dataset; returns the Minari dataset."""
    import gymnasium as gym
    import minari
    from minari.data_collector.episode_buffer import EpisodeBuffer
    from tqdm import tqdm

    from hislo_env import ENV_ID
    from hislo_env import __version__ as hislo_version
    from hislo_env.agents.scripted import Limits
    from hislo_env.cli.common import actor_from_spec
    from hislo_env.evaluation.results import provenance

    actors = [(spec, actor_from_spec(spec, trust_pickle)) for spec in policies]  # every policy checked before any episode
    env = gym.make(ENV_ID, config=dict(overrides))
    limits = Limits.of(env)
    for _, actor in actors:
        if hasattr(actor, "check_limits"):
            actor.check_limits(limits)
    # Episodes are collected into Minari's EpisodeBuffer directly: its DataCollector
    # needs jax (minari[create], ~600 MB) only to append steps to the buffer.
    buffers = []
    bar = tqdm(total=episodes * len(actors), unit="episode", desc=dataset_id, disable=not progress, file=sys.stderr)
    for _, actor in actors:
        for k in range(episodes):
            actor.reset()
            obs, info = env.reset(seed=seed + k)
            observations, actions, rewards, terminations, truncations = [obs], [], [], [], []
            infos = {key: [value] for key, value in _numeric(info).items()} if record_infos else {}
            done = False
            while not done:
                action = actor.act(obs, limits)
                obs, reward, terminated, truncated, info = env.step(action)
                observations.append(obs)
                actions.append(np.asarray(action, dtype=np.float32))
                rewards.append(float(reward))
                terminations.append(bool(terminated))
                truncations.append(bool(truncated))
                for key, value in (_numeric(info).items() if record_infos else ()):
                    infos[key].append(value)
                done = terminated or truncated
            buffers.append(EpisodeBuffer(id=len(buffers), seed=seed + k, observations=observations, actions=actions,
                                         rewards=rewards, terminations=terminations, truncations=truncations,
                                         infos=infos))  # fmt: skip
            bar.update()
    bar.close()
    prov = provenance()["provenance"]
    description = (f"GentleDump-v1 episodes (hislo_env {hislo_version}, MuJoCo {prov.get('mujoco')}): "
                   f"{episodes} episodes each of " + ", ".join(spec for spec, _ in actors) +
                   f", in this order, on seeds {seed}-{seed + episodes - 1}. Env config overrides: {json.dumps(overrides)}.")  # fmt: skip
    dataset = minari.create_dataset_from_buffers(
        dataset_id=dataset_id,
        buffer=buffers,
        env=env,
        eval_env=env.spec,
        data_format=data_format,
        algorithm_name="; ".join(spec for spec, _ in actors),
        author=author,
        author_email=author_email,
        code_permalink=code_permalink,
        description=description,
        requirements=[f"hislo_env=={hislo_version}", f"mujoco=={prov.get('mujoco')}"],
    )
    env.close()
    return dataset


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-dataset", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--id", required=True, help="Minari dataset id, namespace/name-vN (e.g. hislo/gentle-dump-scripted-v0)")
    ap.add_argument("--policy", action="append", required=True, metavar="NAME[:K=V,...]|MODEL.zip")
    ap.add_argument("--episodes", type=int, default=10, help="episodes per policy")
    ap.add_argument("--seed", type=int, default=0, help="seed of each policy's first episode")
    ap.add_argument("--config", help="YAML file of GentleDump settings to override")
    ap.add_argument("--record-infos", action="store_true", help="keep every step's numeric info")
    ap.add_argument("--data-format", choices=("arrow", "hdf5"), default="arrow")
    ap.add_argument("--root", type=Path, help="write under this folder instead of Minari's (sets MINARI_DATASETS_PATH)")
    ap.add_argument("--trust-pickle", action="store_true", help="see hislo-eval --help")
    ap.add_argument("--author", default="hislo_env", help="dataset author (Minari metadata)")
    ap.add_argument("--author-email", help="contact for the dataset (Minari recommends one)")
    ap.add_argument("--code-permalink", help="link to the versioned code that made the dataset (Minari recommends one)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    from hislo_env.cli.eval import load_overrides
    from hislo_env.config.loader import ConfigError

    try:
        if args.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
        if args.seed < 0:
            raise ValueError(f"--seed must be >= 0, got {args.seed}")
        try:
            import minari  # noqa: F401
        except ImportError:
            raise ValueError("needs Minari: pip install -e '.[datasets]'") from None
        if args.root is not None:
            os.environ["MINARI_DATASETS_PATH"] = str(args.root.resolve())
        overrides = load_overrides(args.config)
        dataset = build_dataset(args.id, args.policy, args.episodes, args.seed, overrides, args.record_infos,
                                args.data_format, args.trust_pickle, progress=not args.quiet, author=args.author,
                                author_email=args.author_email, code_permalink=args.code_permalink)  # fmt: skip
    except (ValueError, ConfigError, FileNotFoundError) as err:
        print(f"hislo-dataset: {err}", file=sys.stderr)
        return 2
    print(f"dataset {args.id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps; "
          f"load with minari.load_dataset({args.id!r})")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
