"""Run the MuJoCo build of the 9-DOF model under the dissertation's impulse case."""

from __future__ import annotations

import mujoco
import numpy as np

from hislo_env.reference import ninedof as nd
from hislo_env.reference import ninedof_mjcf


def mujoco_response(
    p: nd.NineDofParams, case: nd.ImpulseCase, timestep_s: float = 1e-3, integrator: str = "implicitfast"
) -> nd.Response:
    """Step the MuJoCo 9-DOF model from rest through ``case``, one sample per step.

    An impulse J is applied as the exact velocity jump M^-1 J of the body coordinate
    at the step of its pass; the retained weights are a generalised force on z1.
    Accelerations are MuJoCo's qacc of each step.
    """
    model = ninedof_mjcf.build(p, timestep_s, integrator)
    data = mujoco.MjData(model)
    dofs = ninedof_mjcf.joint_dofs(model)
    body_dof = dofs[nd.BODY]
    n = int(round(case.end_time_s / timestep_s)) + 1
    t = np.arange(n) * timestep_s
    impulse_steps = {int(round(ps.time_s / timestep_s)): ps for ps in case.passes}
    force = case.step_force_n(t)
    z = np.zeros((n, 9))
    v = np.zeros((n, 9))
    a = np.zeros((n, 9))
    for i in range(n):
        if i in impulse_steps:
            data.qvel[body_dof] -= impulse_steps[i].impulse_ns / p.m1_kg
        data.qfrc_applied[body_dof] = force[i]
        mujoco.mj_forward(model, data)
        z[i], v[i], a[i] = data.qpos[dofs], data.qvel[dofs], data.qacc[dofs]
        mujoco.mj_step(model, data)
    return nd.Response(t, z, v, a)
