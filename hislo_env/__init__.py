"""hislo_env: a MuJoCo/Gymnasium simulator of high-impact shovel loading (HISLO).

Data flow, one subpackage per stage (docs/architecture.md has the picture and the
import rules): ``configs`` (YAML parameters) -> ``config`` (typed validation) -> ``model``
(MuJoCo truck and loading scene) -> ``simulation`` (the loading cycle: dipper, lumps,
pile) with ``measurement`` (ISO 2631 at the operator; ``iso2631`` the measures
themselves) -> ``envs`` (the Gymnasium env and its contract) -> ``agents`` (policies on
that contract) -> ``evaluation`` (one rollout loop, metrics, sweeps) -> ``cli``.
``reference`` holds the dissertation's side (its numbers, the 9-DOF model).

Importing the package registers ``hislo/GentleDump-v2`` and its reduced-order tier
``hislo/GentleDumpFast-v2`` with Gymnasium.
"""

import gymnasium

__version__ = "0.5.0"

ENV_ID = "hislo/GentleDump-v2"
FAST_ENV_ID = "hislo/GentleDumpFast-v2"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        # The entry point applies the config's own TimeLimit: the config is the one
        # source of the episode length (a registry limit would override it).
        entry_point="hislo_env.envs.gentle_dump:make_gentle_dump",
        max_episode_steps=None,
    )

if FAST_ENV_ID not in gymnasium.registry:
    # The reduced-order tier, GentleDump-v2's contract (hislo_env.envs.gentle_dump_fast);
    # make_vec(..., vectorization_mode="vector_entry_point") gives the batched env.
    gymnasium.register(
        id=FAST_ENV_ID,
        entry_point="hislo_env.envs.gentle_dump_fast:make_gentle_dump_fast",
        vector_entry_point="hislo_env.envs.gentle_dump_fast:GentleDumpFastVectorEnv",
        max_episode_steps=None,
    )
