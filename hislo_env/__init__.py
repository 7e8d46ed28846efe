"""hislo_env: a MuJoCo/Gymnasium simulator of high-impact shovel loading (HISLO).

Data flow, one subpackage per stage:
``configs`` (YAML parameters) -> ``config`` (typed validation) -> ``model`` (MuJoCo
truck, loading scene and the dissertation's 9-DOF reference) -> ``simulation`` (the
truck, the material, the loading cycle) -> ``measurement`` (ISO 2631 at the operator,
with ``iso2631`` the measures themselves) -> ``envs`` (reward, Gymnasium interface) ->
``agents``.

Importing the package registers ``hislo/GentleDump-v1`` with Gymnasium.
"""

import gymnasium

__version__ = "0.2.0"

ENV_ID = "hislo/GentleDump-v1"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        # The entry point applies the config's own TimeLimit: the config is the one
        # source of the episode length (a registry limit would override it).
        entry_point="hislo_env.envs.gentle_dump:make_gentle_dump",
        max_episode_steps=None,
    )
