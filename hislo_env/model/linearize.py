"""Natural frequencies of a MuJoCo model, linearised with `mjd_transitionFD`.

`mjd_transitionFD` gives the discrete transition matrix A of one integrator step about
the current state. Its eigenvalues mu map to continuous eigenvalues
lambda = log(mu) / dt; for an oscillatory mode |lambda| is the undamped natural
frequency and -Re(lambda) / |lambda| the damping ratio. The integrator's own error on
a mode grows like (omega dt), so the linearisation runs with its own, much smaller
step (``timestep_s``) and MuJoCo's implicitfast integrator (mjd_transitionFD does not
support RK4), independent of the simulation's settings.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class LinearMode:
    frequency_hz: float  # undamped natural frequency |lambda| / 2 pi
    damping_ratio: float
    dominant_dof: str  # name of the joint (and axis) with most kinetic energy


def dof_names(model: mujoco.MjModel) -> list[str]:
    """A readable name per DOF: the joint name, with the axis for free joints."""
    names = []
    for j in range(model.njnt):
        name = model.joint(j).name or f"joint{j}"
        kind = int(model.jnt_type[j])
        if kind == int(mujoco.mjtJoint.mjJNT_FREE):
            names += [f"{name}:{a}" for a in ("x", "y", "z", "rx", "ry", "rz")]
        elif kind == int(mujoco.mjtJoint.mjJNT_BALL):
            names += [f"{name}:{a}" for a in ("rx", "ry", "rz")]
        else:
            names.append(name)
    return names


def linear_modes(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    timestep_s: float = 1e-5,
    undamped: bool = False,
    eps: float = 1e-7,
) -> list[LinearMode]:
    """Modes of the model linearised about ``qpos`` at rest, sorted by frequency.

    With ``undamped`` all joint and tendon damping is removed first, so the frequencies
    are those of the undamped free vibration problem. Only oscillatory modes (complex
    eigenvalue pairs) are returned; overdamped motions have real eigenvalues and no
    natural frequency.
    """
    lin = _copy_model(model)
    lin.opt.timestep = timestep_s
    lin.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if undamped:
        lin.dof_damping[:] = 0.0
        lin.tendon_damping[:] = 0.0
    data = mujoco.MjData(lin)
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(lin, data)
    nv = lin.nv
    A = np.zeros((2 * nv + lin.na, 2 * nv + lin.na))
    mujoco.mjd_transitionFD(lin, data, eps, True, A, None, None, None)
    mu, vecs = np.linalg.eig(A[: 2 * nv, : 2 * nv])
    lam = np.log(mu.astype(complex)) / timestep_s
    names = dof_names(lin)
    inertia = _dof_inertia(lin, data)
    modes: list[LinearMode] = []
    for i in np.flatnonzero(lam.imag > 1e-9 * np.maximum(1.0, np.abs(lam))):
        omega = abs(lam[i])
        shape = np.abs(vecs[:nv, i]) ** 2 * inertia
        modes.append(
            LinearMode(omega / (2 * np.pi), float(-lam[i].real / omega), names[int(np.argmax(shape))])
        )
    return sorted(modes, key=lambda md: md.frequency_hz)


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    return model.__copy__()


def _dof_inertia(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    return np.diag(dense)
