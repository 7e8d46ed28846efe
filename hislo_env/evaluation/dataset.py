"""Offline-RL datasets of GentleDump episodes in Minari's format (what ``hislo-dataset``
writes): every policy's episodes collected through the one rollout loop into Minari's
episode buffers, with the versions of the code and the physics in the description."""

from __future__ import annotations

import json
import sys

import numpy as np


def _episode(env, actor, seed: int, record_infos: bool) -> tuple[list, list, list, list, list, dict]:
    """One episode's observations (reset included), actions, rewards, flags and numeric infos."""
    from hislo_env.evaluation.rollout import Step, rollout

    observations, actions, rewards, terminations, truncations, infos = [], [], [], [], [], {}

    def first(obs, info) -> None:
        observations.append(obs)
        infos.update({key: [value] for key, value in _numeric(info).items()} if record_infos else {})

    def record(step: Step) -> None:
        observations.append(step.next_obs)
        actions.append(np.asarray(step.action, dtype=np.float32))
        rewards.append(step.reward)
        terminations.append(bool(step.terminated))
        truncations.append(bool(step.truncated))
        for key, value in _numeric(step.next_info).items() if record_infos else ():
            infos[key].append(value)

    rollout(env, actor, seed, on_reset=first, on_step=record)
    return observations, actions, rewards, terminations, truncations, infos


def _numeric(info: dict) -> dict:
    """Minari wants every step's info to have the same keys and array-like values: the
    numeric entries as 1-D arrays (``phase`` is a string and is left out; Minari's arrow
    storage cannot decode 0-D arrays)."""
    return {
        k: np.atleast_1d(np.asarray(v, dtype=np.float64))
        for k, v in info.items()
        if isinstance(v, (bool, int, float, np.ndarray, np.number))
    }


def build_dataset(
    dataset_id: str,
    policies: list[str],
    episodes: int,
    seed: int,
    overrides: dict,
    record_infos: bool,
    data_format: str = "arrow",
    trust_pickle: bool = False,
    progress: bool = True,
    author: str = "hislo_env",
    author_email: str | None = None,
    code_permalink: str | None = None,
):
    """Collect the episodes and write the dataset; returns the Minari dataset."""
    import gymnasium as gym
    from minari.data_collector.episode_buffer import EpisodeBuffer
    from tqdm import tqdm

    target = check_target(dataset_id, data_format)

    from hislo_env import ENV_ID
    from hislo_env import __version__ as hislo_version
    from hislo_env.agents.specs import actor_from_spec
    from hislo_env.envs.contract import ActionLimits
    from hislo_env.evaluation.results import provenance

    actors = [
        (spec, actor_from_spec(spec, trust_pickle)) for spec in policies
    ]  # every policy checked before any episode
    env = gym.make(ENV_ID, config=dict(overrides))
    limits = ActionLimits.of(env)
    for _, actor in actors:
        if hasattr(actor, "check_limits"):
            actor.check_limits(limits)
    # Episodes are collected into Minari's EpisodeBuffer directly: its DataCollector
    # needs jax (minari[create], ~600 MB) only to append steps to the buffer.
    buffers = []
    bar = tqdm(
        total=episodes * len(actors), unit="episode", desc=dataset_id, disable=not progress, file=sys.stderr
    )
    for _, actor in actors:
        for k in range(episodes):
            observations, actions, rewards, terminations, truncations, infos = _episode(
                env, actor, seed + k, record_infos
            )
            buffers.append(
                EpisodeBuffer(
                    id=len(buffers),
                    seed=seed + k,
                    observations=observations,
                    actions=actions,
                    rewards=rewards,
                    terminations=terminations,
                    truncations=truncations,
                    infos=infos,
                )
            )
            bar.update()
    bar.close()
    prov = provenance()["provenance"]
    description = (
        f"GentleDump-v2 episodes (hislo_env {hislo_version}, MuJoCo {prov.get('mujoco')}): "
        f"{episodes} episodes each of "
        + ", ".join(spec for spec, _ in actors)
        + (
            f", in this order, on seeds {seed}-{seed + episodes - 1}. "
            f"Env config overrides: {json.dumps(overrides)}."
        )
    )
    try:
        return _create(
            target,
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
    finally:
        env.close()


def check_target(dataset_id: str, data_format: str):
    """Refuse, before any episode runs, what Minari would refuse only after them: an id
    that is not namespace/name-vN, an id that exists already, a storage format whose
    library is missing. Returns the dataset's folder."""
    import re

    from minari.storage import get_dataset_path

    if not re.fullmatch(r"(?:[A-Za-z0-9_.-]+/)*[A-Za-z0-9_.-]+-v\d+", dataset_id):
        raise ValueError(
            f"--id {dataset_id!r}: a Minari dataset id is [namespace/]name-vN (e.g. hislo/scripted-v0)"
        )
    target = get_dataset_path(dataset_id)
    if target.exists():
        raise ValueError(
            f"--id {dataset_id!r}: a dataset with this id exists already ({target}); choose another"
        )
    if data_format == "hdf5":
        try:
            import h5py  # noqa: F401
        except ImportError:
            raise ValueError(
                "--data-format hdf5 needs h5py: pip install 'minari[hdf5]' (or use arrow)"
            ) from None
    elif data_format != "arrow":
        raise ValueError(f"--data-format {data_format!r}: expected 'arrow' or 'hdf5'")
    return target


def _create(target, **minari_args):
    """Minari's writing step (``minari.create_dataset_from_buffers``); a dataset it leaves
    half written is removed (a retry would otherwise be refused for an id that exists)."""
    import shutil

    import minari

    try:
        return minari.create_dataset_from_buffers(**minari_args)
    except BaseException:
        if target.exists():
            shutil.rmtree(target)
        raise
