"""hislo_env: a MuJoCo/Gymnasium simulator of high-impact shovel loading (HISLO).

Data flow, one subpackage per stage:
``configs`` (YAML parameters) -> ``config`` (typed validation) -> ``model`` (MuJoCo
truck and the dissertation's 9-DOF reference) -> ``simulation`` (running the truck)
-> ``iso2631`` (whole-body-vibration measures) -> environments and agents.
"""

__version__ = "0.1.0"
