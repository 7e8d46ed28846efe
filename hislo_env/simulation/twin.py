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
throughout. The twin is only used where no constraint can arise, so that no solver runs
(its arithmetic over the scene's sparse Jacobian would not be the twin's): the truck has
no geom pair that can collide, no equality, friction loss or tendon limit (checked when
the twin is built), and a step is left to the scene whenever a limited joint (the seat's
travel stops) is within `GUARD_M` plus twice its travel in one step of a stop. A twin step
with a constraint all the same is counted (`constrained`) and warned about, once.

What is copied:
- into the twin (`enter`): the state (qpos, qvel, act, warm start, time) and the truck's
  model constants that `hislo_env.model.runtime.RuntimeModel` writes at run time (the
  payload's mass and inertia and what MuJoCo derives from them: `TRUCK_CONSTANTS`);
- back into the scene (`leave`): the state, the sensor data, and the kinematic quantities
  of the truck's bodies, geoms and sites that the simulation reads between steps (the dump
  body's pose and velocity). The scene's next step computes everything else afresh.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from hislo_env.model.runtime import TRUCK_CONSTANTS, check_truck_prefix

__all__ = ["GUARD_M", "TRUCK_CONSTANTS", "QuietTwin", "twin_spec"]

GUARD_M = 0.01  # a limited joint this close to a stop (m or rad, plus 2 steps' travel): the scene steps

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
        self._no_constraints(t)
        limited = np.flatnonzero(t.jnt_limited)
        # (qpos address, dof address, low, high, guard) of each limited joint, as Python scalars:
        # checked before every twin step.
        self._stops = [
            (
                int(t.jnt_qposadr[j]),
                int(t.jnt_dofadr[j]),
                float(t.jnt_range[j, 0]),
                float(t.jnt_range[j, 1]),
                GUARD_M + float(t.jnt_margin[j]),
            )
            for j in limited
        ]
        self._dt2 = 2.0 * float(t.opt.timestep)
        self.active = False  # whether the twin holds the current state
        self._copies_of = None  # (scene data, its `_copies`)
        self.steps = 0  # physics steps the twin has taken since the last reset
        self.guarded = 0  # quiet steps left to the scene because a joint was near a stop
        self.constrained = 0  # twin steps that met a constraint all the same (should stay 0)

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
        check_truck_prefix(m, t)
        if t.nsensordata != m.nsensordata or t.nu:
            raise ValueError("the truck twin does not have the scene's sensors, or has actuators")
        if not (np.array_equal(m.sensor_type, t.sensor_type) and np.array_equal(m.sensor_adr, t.sensor_adr)):
            raise ValueError("the truck twin's sensors are not the scene's")

    @staticmethod
    def _no_constraints(t: mujoco.MjModel) -> None:
        """The truck alone has no constraint but its joints' limits."""
        for i in range(t.ngeom):
            for j in range(i + 1, t.ngeom):
                if (t.geom_contype[i] & t.geom_conaffinity[j]) or (t.geom_contype[j] & t.geom_conaffinity[i]):
                    raise ValueError(
                        "the truck twin has geoms that can collide: the twin would need a solver"
                    )
        if t.npair or t.neq or np.any(t.dof_frictionloss > 0) or (t.ntendon and np.any(t.tendon_limited)):
            raise ValueError("the truck twin has constraints other than joint limits")
        if np.any(
            t.jnt_limited & ~np.isin(t.jnt_type, (mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE))
        ):
            raise ValueError("the truck twin has a limited ball or free joint")

    def reset(self) -> None:
        self.active = False
        self.steps = 0
        self.guarded = 0
        self.constrained = 0

    def can_step(self, data: mujoco.MjData, material_active: bool) -> bool:
        """Whether the scene's next step is the truck's alone: no lump in the physics, no
        tree but the truck's awake, and every limited joint clear of its stops (read from
        the twin's state while it holds it)."""
        if material_active or int(data.ntree_awake) != 1:
            return False
        d = self.data if self.active else data
        qpos, qvel = d.qpos, d.qvel
        for qadr, dadr, low, high, guard in self._stops:
            q, room = float(qpos[qadr]), guard + self._dt2 * abs(float(qvel[dadr]))
            if q - low < room or high - q < room:
                self.guarded += 1
                return False
        return True

    def enter(self, data: mujoco.MjData) -> None:
        """Take the scene's state (and the truck's current constants)."""
        into, back = self._copies(data)
        for dst, src in into:
            dst[...] = src
        self.data.time = data.time
        self.active = True

    def step(self) -> np.ndarray:
        """One physics step of the twin (`can_step` said so); its sensor data."""
        d = self.data
        mujoco.mj_step(self.model, d)
        if d.nefc:
            # The same physics (the twin is the scene's truck), but its solver's rounding is
            # not the scene's: said once and counted, rather than ending a training run.
            self.constrained += 1
            if self.constrained == 1:
                warnings.warn(
                    f"the truck twin met {d.nefc} constraint rows at t = {d.time:.4f} s although "
                    "can_step found none possible: this episode now differs from stepping the whole "
                    "scene by rounding (sim.use_twin = False steps the scene throughout)",
                    RuntimeWarning,
                    stacklevel=2,
                )
        self.steps += 1
        return d.sensordata

    def _copies(self, data: mujoco.MjData) -> tuple[list, list]:
        """(destination, source) array pairs of `enter` (the truck's constants and state
        into the twin) and of `leave` (state and kinematics back to the scene, but the
        geoms' and sites' by index), as views of the two models' and datas' arrays, made
        once per scene data: MuJoCo never moves an array of an MjModel or MjData."""
        if self._copies_of is not None and self._copies_of[0] is data:
            return self._copies_of[1]
        m, t, d = self.scene_model, self.model, self.data
        nq, nv, nb, na = self.nq, self.nv, self.nbody, self.na
        into = [(getattr(t, name), getattr(m, name)[: getattr(t, name).shape[0]]) for name in TRUCK_CONSTANTS]
        into += [
            (d.qpos, data.qpos[:nq]),
            (d.qvel, data.qvel[:nv]),
            (d.qacc_warmstart, data.qacc_warmstart[:nv]),
        ]
        back = [(data.qpos[:nq], d.qpos)]
        if na:
            into.append((d.act, data.act[:na]))
            back.append((data.act[:na], d.act))
        back += [(getattr(data, name)[:nv], getattr(d, name)) for name in _DOF_DATA]
        back += [(getattr(data, name)[:nb], getattr(d, name)) for name in _BODY_DATA]
        self._copies_of = (data, (into, back))
        return into, back

    def leave(self, data: mujoco.MjData) -> None:
        """Hand the state back to the scene, with what the last twin step computed."""
        d = self.data
        data.time = d.time
        for dst, src in self._copies(data)[1]:
            dst[...] = src
        data.geom_xpos[self.geoms] = d.geom_xpos
        data.geom_xmat[self.geoms] = d.geom_xmat
        data.site_xpos[self.sites] = d.site_xpos
        data.site_xmat[self.sites] = d.site_xmat
        data.sensordata[:] = d.sensordata
        for i in range(len(d.warning)):  # MuJoCo's warnings of the twin's steps count as the scene's
            data.warning[i].number += d.warning[i].number
            d.warning[i].number = 0
        self.active = False
