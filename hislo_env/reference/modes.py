"""Natural frequencies side by side, from the dissertation's tables to the 3D model (what
``hislo-modes`` prints): the dissertation's 9-DOF roots, the project's 9-DOF model with
the dissertation's and with the project's parameters, its MuJoCo build, and the 3D truck
empty and loaded, linearised at its static pose."""

from __future__ import annotations

import numpy as np

from hislo_env.config import loader
from hislo_env.model.linearize import linear_modes
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.reference import dissertation as diss
from hislo_env.reference import ninedof as nd
from hislo_env.reference import ninedof_mjcf

N_3D_MODES = 14  # 3D truck modes listed


def _ninedof_columns(p: nd.NineDofParams) -> dict:
    M, _, _ = nd.matrices(p)
    md = nd.modes(p)
    model = ninedof_mjcf.build(p)
    mj = np.array([m.frequency_hz for m in linear_modes(model, model.qpos0, undamped=True)])
    return {
        "frequencies_hz": md.frequencies_hz.tolist(),
        "dominant": md.dominant_coordinate(M),
        "mujoco_frequencies_hz": mj.tolist(),
        "mujoco_max_relative_difference": float(np.max(np.abs(mj / md.frequencies_hz - 1.0))),
    }


_CHASSIS_MOTION = {"x": "fore-aft", "y": "lateral", "z": "bounce", "rx": "roll", "ry": "pitch", "rz": "yaw"}


def describe_dof(dof: str) -> str:
    """Readable name of a DOF: the chassis free joint's axes become truck motions."""
    joint, _, axis = dof.partition(":")
    return f"truck {_CHASSIS_MOTION[axis]}" if joint == "chassis_free" else dof


def _truck_modes(truck: TruckModel, qpos: np.ndarray) -> list[dict]:
    undamped = linear_modes(truck.model, qpos, undamped=True)[:N_3D_MODES]
    return [{"frequency_hz": m.frequency_hz, "dominant_dof": describe_dof(m.dominant_dof)} for m in undamped]


def compute(setup: TruckSetup) -> dict:
    """Every column of the table, as plain data."""
    printed_cfg = loader.load("ninedof", "dissertation_printed")
    printed = nd.from_printed(printed_cfg)
    project = nd.from_truck(setup.truck, setup.ground, setup.operator)
    roots = diss.a5_roots()
    a3_eig = np.sort(np.linalg.eigvals(diss.a3_matrix()).real)
    truck = TruckModel(setup)
    empty = _truck_modes(truck, truck.empty_qpos)
    truck.set_payload(truck.layout.payload(setup.truck.masses.rated_payload_kg))
    loaded_q = truck.static_pose()
    loaded = _truck_modes(truck, loaded_q)
    return {
        "dissertation_A6_hz": list(diss.A6_FREQUENCIES_HZ),
        "dissertation_tableA1_adams_9dof_hz": list(diss.TABLE_A1_ADAMS_9DOF_HZ),
        "dissertation_tableA2_adams_38dof_hz": list(diss.TABLE_A2_ADAMS_38DOF_HZ),
        "A5_roots_lambda": roots.tolist(),
        "A5_roots_hz": diss.frequency_from_lambda_hz(roots).tolist(),
        "A5_negative_roots": [float(r) for r in roots if r < 0],
        "A3_characteristic_coefficients": diss.a3_characteristic_coefficients().tolist(),
        "A3_eigen_lambda": a3_eig.tolist(),
        "A3_eigen_hz": diss.frequency_from_lambda_hz(a3_eig).tolist(),
        "ninedof_dissertation_parameters": _ninedof_columns(printed),
        "ninedof_project_parameters": _ninedof_columns(project),
        "mujoco_3d_empty": empty,
        "mujoco_3d_loaded": loaded,
        "loaded_payload_kg": setup.truck.masses.rated_payload_kg,
        "configs": {"truck": setup.truck.name, "ground": setup.ground.name, "operator": setup.operator.name},
    }
