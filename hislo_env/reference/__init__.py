"""The dissertation's side of the project, apart from the env pipeline: its published
numbers (`dissertation`), the 9-DOF Lagrangian model (`ninedof`, and `ninedof_mjcf` /
`ninedof_run` for the same model in MuJoCo), the 3D truck alone under the two-pass impulse
case (`truck_sim`, `impulse_case`) and the truck study built on them (`truck_study`).

Nothing in the env pipeline (config -> model -> simulation -> measurement -> envs)
imports this package; evaluation and the CLI use it to compare with the dissertation.
"""
