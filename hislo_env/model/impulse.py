"""An instantaneous impulse on the truck: the velocity jump dq = M^-1 J^T p.

One function for the two places that need it: material absorbed into the payload hands
its momentum relative to the body to the body (`simulation.material`), and the
dissertation's impulse case strikes the body (`reference.truck_sim`).
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco
import numpy as np


def velocity_jump(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body_id: int,
    impulses: Iterable[tuple[np.ndarray, np.ndarray]],
) -> np.ndarray:
    """The joint-velocity change (nv,) of impulses (N s, world frame) applied at world
    points attached to body ``body_id``: M^-1 sum_k J_k^T p_k. Uses the mass matrix
    and kinematics of the last `mj_forward`: call it first."""
    jacp = np.zeros((3, model.nv))
    total = np.zeros(model.nv)
    for impulse, point in impulses:
        mujoco.mj_jac(model, data, jacp, None, np.asarray(point, dtype=float), body_id)
        total += jacp.T @ np.asarray(impulse, dtype=float)
    dv = np.zeros(model.nv)
    mujoco.mj_solveM(model, data, dv.reshape(1, -1), total.reshape(1, -1))
    return dv
