"""Static equilibrium of a MuJoCo model, and spring preloads that make a pose static.

The truck is a linear spring network about its design pose, so Newton's method on the
generalised force balance converges in one or two iterations:

    r(q) = qfrc_passive + qfrc_applied + qfrc_constraint - qfrc_bias   (at qvel = 0)

``qfrc_bias`` at rest is gravity. The Jacobian dr/dq is taken by finite differences in
the tangent space (``mj_integratePos``), so free joints with quaternions are handled.
"""

from __future__ import annotations

import mujoco
import numpy as np


class EquilibriumError(RuntimeError):
    """Newton's method did not reach a static pose."""


def static_residual(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray) -> np.ndarray:
    """Net generalised force (N or N m per DOF) on the model held at rest at ``qpos``."""
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    return data.qfrc_passive + data.qfrc_applied + data.qfrc_constraint - data.qfrc_bias


def _perturbed(model: mujoco.MjModel, qpos: np.ndarray, dq: np.ndarray) -> np.ndarray:
    out = qpos.copy()
    mujoco.mj_integratePos(model, out, dq, 1.0)
    return out


def solve(
    model: mujoco.MjModel,
    qpos_start: np.ndarray,
    free_dofs: np.ndarray | None = None,
    force_tol_n: float = 1e-3,
    max_iter: int = 30,
    eps: float = 1e-6,
) -> np.ndarray:
    """The pose where the DOFs in ``free_dofs`` (all by default) are in static balance;
    the other DOFs stay where ``qpos_start`` puts them."""
    data = mujoco.MjData(model)
    free = np.arange(model.nv) if free_dofs is None else np.asarray(free_dofs)
    q = np.array(qpos_start, dtype=float)
    for _ in range(max_iter):
        r = static_residual(model, data, q)
        if np.max(np.abs(r[free])) < force_tol_n:
            return q
        jac = np.zeros((model.nv, free.size))
        for col, dof in enumerate(free):
            dq = np.zeros(model.nv)
            dq[dof] = eps
            jac[:, col] = (static_residual(model, data, _perturbed(model, q, dq)) - r) / eps
        step = np.linalg.solve(jac[free, :], -r[free])
        dq = np.zeros(model.nv)
        dq[free] = step
        q = _perturbed(model, q, dq)
    residual = np.max(np.abs(static_residual(model, data, q)[free]))
    raise EquilibriumError(f"no static equilibrium after {max_iter} Newton steps (residual {residual:.3g} N)")


def preload(
    model: mujoco.MjModel, qpos_design: np.ndarray, joints: list[str], force_tol_n: float = 1e-3
) -> np.ndarray:
    """Set the spring references of ``joints`` so that they carry their static load at
    their design positions, let every other DOF settle, and return that static pose.

    This is what charging the struts and adjusting the seat to the operator does: the
    preloaded joints end at their design position, the rest deflect under their loads.
    Modifies ``model.qpos_spring`` in place.
    """
    ids = [model.joint(j).id for j in joints]
    for jid in ids:
        if int(model.jnt_type[jid]) not in (
            int(mujoco.mjtJoint.mjJNT_SLIDE),
            int(mujoco.mjtJoint.mjJNT_HINGE),
        ):
            raise ValueError(f"preload joint {model.joint(jid).name!r} must be a slide or hinge")
        if model.jnt_stiffness[jid] <= 0:
            raise ValueError(f"preload joint {model.joint(jid).name!r} has no stiffness")
    locked = np.array([model.jnt_dofadr[j] for j in ids])
    free = np.setdiff1d(np.arange(model.nv), locked)
    q = solve(model, qpos_design, free, force_tol_n)
    r = static_residual(model, mujoco.MjData(model), q)
    for jid, dof in zip(ids, locked, strict=True):
        # passive = -k (q - ref): shifting ref by -r/k cancels the residual load.
        model.qpos_spring[model.jnt_qposadr[jid]] -= r[dof] / model.jnt_stiffness[jid]
    remaining = np.max(np.abs(static_residual(model, mujoco.MjData(model), q)))
    if remaining > 10 * force_tol_n:
        raise EquilibriumError(f"preload left a residual of {remaining:.3g} N")
    return q
