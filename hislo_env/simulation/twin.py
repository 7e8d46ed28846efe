"""Stepping the truck alone while nothing else in the scene moves: the same floats, at the
truck's own cost.

Between and after the passes the loading scene has no lump in the physics: every lump of
the pool is parked and asleep (MuJoCo sleeping), and the pile columns have nothing to touch.
MuJoCo still carries them: the scene's step costs about 1.8 times the truck's alone (the
pool's 360 dofs in the RK4 stages, the 185 geoms of the dump body in the kinematics), and
two thirds of an impulse episode's physics steps are such steps.

`QuietTwin` holds the scene's own truck, compiled from the scene's spec without the lump
pool, the dipper and the pile columns, so with the same bodies, joints, dofs, sensors,
options and contact parameters, in the same order. With only the truck's tree awake and no
constraint, a scene step computes, for the truck's dofs, exactly the twin's arithmetic (the
sleeping trees are skipped, their dofs come after the truck's, and a sleeping tree keeps
its state): stepping the twin instead and copying its state back gives the scene's floats
bit for bit. `tests/test_twin.py` checks it on whole episodes against stepping the scene
throughout. A step on which the twin meets a constraint (the seat's travel limit; it is
never reached in the benchmark's episodes) is done again on the scene, so the twin is only
ever used where the arithmetic is the same.

What is copied:
- into the twin (`enter`): the state (qpos, qvel, act, warm start, time) and the truck's
  model constants that `hislo_env.model.runtime.RuntimeModel` writes at run time (the
  payload's mass and inertia and what MuJoCo derives from them: `TRUCK_CONSTANTS`);
- back into the scene (`leave`): the state, the sensor data, and the kinematic quantities
  of the truck's bodies, geoms and sites that the simulation reads between steps (the dump
  body's pose and velocity). The scene's next step computes everything else afresh.
"""

from __future__ import annotations

import mujoco
import numpy as np

# The truck's model constants that change at run time (`RuntimeModel.set_payload` writes
# them; `tests/test_twin.py` checks that it writes no other truck-tree array).
TRUCK_CONSTANTS = (
    "body_mass",
    "body_ipos",
    "body_iquat",
    "body_inertia",
    "body_sameframe",
    "body_subtreemass",
    "body_invweight0",
    "dof_M0",
    "dof_invweight0",
    "tendon_invweight0",
)
_BODY_DATA = (
    "xpos",
    "xquat",
    "xmat",
    "xipos",
    "ximat",
    "subtree_com",
    "cinert",
    "cvel",
    "cacc",
    "cfrc_int",
    "cfrc_ext",
)
_DOF_DATA = (
    "qvel",
    "qacc",
    "qacc_warmstart",
    "cdof",
    "cdof_dot",
    "qfrc_bias",
    "qfrc_passive",
    "qfrc_constraint",
)


def twin_spec(scene) -> mujoco.MjSpec:
    """The loading scene's spec without its lump pool, dipper and pile columns."""
    spec = scene.spec.copy()
    for name in scene.lump_names:
        spec.delete(spec.body(name))
    spec.delete(spec.body("dipper"))
    for name in scene.pile_geom_names:
        spec.delete(spec.geom(name))
    return spec


class QuietTwin:
    """The truck of a `LoadingScene`, stepped in its place while only the truck is awake."""

    def __init__(self, scene):
        self.scene_model = m = scene.model
        self.model = t = twin_spec(scene).compile()
        self.data = mujoco.MjData(t)
        self._check(m, t)
        self.nq, self.nv, self.nbody, self.na = t.nq, t.nv, t.nbody, t.na
        # A body's geoms and sites in the scene are its twin's followed by those the scene
        # added (the pile columns on the dump body): the scene index of each twin geom, site.
        self.geoms = self._prefix_map(t.geom_bodyid, m.geom_bodyid)
        self.sites = self._prefix_map(t.site_bodyid, m.site_bodyid)
        if not (
            np.array_equal(m.geom_type[self.geoms], t.geom_type)
            and np.array_equal(m.geom_size[self.geoms], t.geom_size)
            and np.array_equal(m.site_pos[self.sites], t.site_pos)
        ):
            raise ValueError("the truck twin's geoms or sites are not the scene's")
        self.active = False  # whether the twin holds the current state
        self.steps = 0  # physics steps the twin has taken since the last reset
        self.redone = 0  # twin steps that met a constraint and were done again on the scene

    @staticmethod
    def _prefix_map(t_body: np.ndarray, m_body: np.ndarray) -> np.ndarray:
        """Scene index of each twin element (geom or site, by its body id)."""
        out = np.empty(len(t_body), dtype=int)
        for b in np.unique(t_body):
            t_ids, m_ids = np.flatnonzero(t_body == b), np.flatnonzero(m_body == b)
            if len(m_ids) < len(t_ids):
                raise ValueError(f"body {b} of the truck twin has more geoms or sites than the scene's")
            out[t_ids] = m_ids[: len(t_ids)]
        return out

    @staticmethod
    def _check(m: mujoco.MjModel, t: mujoco.MjModel) -> None:
        """The twin's bodies, joints, dofs and sensors are the scene's first ones."""
        for kind, n in ((mujoco.mjtObj.mjOBJ_BODY, t.nbody), (mujoco.mjtObj.mjOBJ_JOINT, t.njnt)):
            for i in range(n):
                if mujoco.mj_id2name(m, kind, i) != mujoco.mj_id2name(t, kind, i):
                    raise ValueError(f"the truck twin's {kind.name} {i} is not the scene's")
        if int(m.tree_dofnum[0]) != t.nv or t.nsensordata != m.nsensordata or t.nu or t.neq:
            raise ValueError("the truck twin does not have the scene's truck dofs and sensors")
        if not (np.array_equal(m.sensor_type, t.sensor_type) and np.array_equal(m.sensor_adr, t.sensor_adr)):
            raise ValueError("the truck twin's sensors are not the scene's")

    def reset(self) -> None:
        self.active = False
        self.steps = 0
        self.redone = 0

    def can_step(self, data: mujoco.MjData, material_active: bool) -> bool:
        """Whether the scene's next step is the truck's alone: no lump in the physics and
        no tree but the truck's awake."""
        return not material_active and int(data.ntree_awake) == 1

    def enter(self, data: mujoco.MjData) -> None:
        """Take the scene's state (and the truck's current constants)."""
        m, t, d = self.scene_model, self.model, self.data
        for name in TRUCK_CONSTANTS:
            dst = getattr(t, name)
            dst[...] = getattr(m, name)[: dst.shape[0]]
        d.time = data.time
        d.qpos[:] = data.qpos[: self.nq]
        d.qvel[:] = data.qvel[: self.nv]
        d.qacc_warmstart[:] = data.qacc_warmstart[: self.nv]
        if self.na:
            d.act[:] = data.act[: self.na]
        self.active = True

    def step(self, data: mujoco.MjData) -> np.ndarray | None:
        """One physics step of the twin; its sensor data, or None if the step met a
        constraint (the state is then handed back to the scene before the step, which
        the caller takes on the scene)."""
        d = self.data
        qpos, qvel, warm, time = d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), d.time
        mujoco.mj_step(self.model, d)
        if d.nefc:
            d.qpos[:], d.qvel[:], d.qacc_warmstart[:], d.time = qpos, qvel, warm, time
            self.redone += 1
            self.leave(data, state_only=True)
            return None
        self.steps += 1
        return d.sensordata

    def leave(self, data: mujoco.MjData, state_only: bool = False) -> None:
        """Hand the state back to the scene, with what the last twin step computed."""
        d = self.data
        data.time = d.time
        data.qpos[: self.nq] = d.qpos
        if self.na:
            data.act[: self.na] = d.act
        nb, nv = self.nbody, self.nv
        for name in _DOF_DATA if not state_only else ("qvel", "qacc_warmstart"):
            getattr(data, name)[:nv] = getattr(d, name)
        if not state_only:
            for name in _BODY_DATA:
                getattr(data, name)[:nb] = getattr(d, name)
            data.geom_xpos[self.geoms] = d.geom_xpos
            data.geom_xmat[self.geoms] = d.geom_xmat
            data.site_xpos[self.sites] = d.site_xpos
            data.site_xmat[self.sites] = d.site_xmat
            data.sensordata[:] = d.sensordata
            for i in range(len(d.warning)):  # MuJoCo's warnings of the twin's steps count as the scene's
                data.warning[i].number += d.warning[i].number
                d.warning[i].number = 0
        self.active = False
