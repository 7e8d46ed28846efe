"""The one door through which the simulation changes a compiled MuJoCo model.

MuJoCo derives constants from masses, inertias and geom sizes when it compiles a model
(`mj_setConst`): subtree masses; ``dof_M0``, the composite-rigid-body diagonal that *is*
the mass matrix of a "simple" body (a lone free sphere: ``body_simple`` = 1, its rows of
``qM`` are copied from ``dof_M0`` and never rebuilt from ``body_mass``); the reference
inverse weights that scale constraint softness; ``stat.meaninertia``, which scales the
solver's termination tolerance; the geoms' bounding spheres and boxes that the
broadphase and midphase test; the bodies' collision bits (the OR of their geoms').
Writing ``body_mass`` alone leaves all of these stale: a 500 kg lump in a pool compiled
for 3,622 kg fell at 1.35 m/s^2. `mj_setConst` itself costs 2.6 ms on the loading
scene, too much for every lump, so `RuntimeModel` writes the derived values itself:

- a lump (a lone free sphere, a tree of its own) in closed form: mass, 2/5 m r^2, the
  radius and its bounds, ``dof_M0`` = (m, m, m, I, I, I), inverse weights 1/m and 1/I;
- the payload (a massless body welded to the dump body, see below) by `mj_setConst` on
  a twin of the truck model, 0.06 ms: the truck is tree 0 of the scene, its bodies,
  joints, dofs and tendons come first and the lumps share none of its mass matrix, so
  the truck's slices of every derived array are the twin's;
- the pile columns' sizes, positions and bounds (massless boxes);
- the bounding-volume trees of the bodies whose geoms changed (a lump's tree of one node,
  the dump body's of 369), refitted to the geoms' current boxes as `mj_setConst` does,
  the tree's shape as compiled: MuJoCo's midphase, which tests a lump against the dump
  body by descending the tree, then stops at the columns far below it instead of
  descending into columns compiled at their full height. One departure from
  `mj_setConst`, which changes no contact (`RuntimeModel._refit_tree` says why): the
  boxes hold only the geoms that can collide, so the midphase skips the pile's empty
  columns;
- the statistics that sum over the whole model (the world's subtree mass,
  ``stat.meanmass`` and ``stat.meaninertia``) after each of these.

`hislo_env.evaluation.physics_checks.derived_constants` (run by the test suite and
``bench/physics_checks.py``) holds every write against `mj_setConst` on a copy of the
model, array by array, the trees included (a node holding a geom that collides with
nothing against the box of its collidable geoms, computed there; and each node
contains its collidable geoms).
Deliberately left as compiled: the viewer's statistics (``stat.extent``, ``center``,
``meansize``) and the offsets of cameras and lights from the centre of mass, which no
physics reads (the cameras are fixed).

Why the payload is a body of its own: MuJoCo keeps a body's bounding-volume hierarchy in
that body's inertial frame, fixed at compile time (`mj_setConst` of MuJoCo >= 4.1
refits it; earlier versions never do). Moving the dump body's own inertial frame as
material settles (0.6 m and 3 degrees with a full payload) would move its collision tree
with it. The payload body has no geoms and no tree, so its inertial frame can move
freely while the dump body's, and so the frame of its collision tree, stay where they
were compiled.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

PAYLOAD_BODY = "payload"


def numeric_arrays(model: mujoco.MjModel):
    """(name, array) of every numeric parameter array of ``model``."""
    for name in dir(model):
        if name.startswith("_"):
            continue
        arr = getattr(model, name, None)
        if isinstance(arr, np.ndarray) and arr.dtype != object and arr.size:
            yield name, arr


# The truck's model arrays that `RuntimeModel.set_payload` writes (the payload body's mass,
# frame and inertia, and the constants of the truck's tree derived from them): what a copy
# of the truck must take over to stay the scene's truck (`hislo_env.simulation.twin`).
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


def check_truck_prefix(model: mujoco.MjModel, truck: mujoco.MjModel) -> None:
    """``truck``'s bodies, joints and tendons are ``model``'s first ones, and ``model``'s
    first tree (the payload body's included) is exactly the truck's bodies and dofs."""
    for kind, n in (
        (mujoco.mjtObj.mjOBJ_BODY, truck.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, truck.njnt),
        (mujoco.mjtObj.mjOBJ_TENDON, truck.ntendon),
    ):
        for i in range(n):
            if mujoco.mj_id2name(model, kind, i) != mujoco.mj_id2name(truck, kind, i):
                raise ValueError(
                    f"the scene's {kind.name} {i} is not the truck's: the truck must come first in the scene"
                )
    if int(model.body_treeid[model.body(PAYLOAD_BODY).id]) != 0:
        raise ValueError("the payload body must belong to the truck's tree (tree 0)")
    if int(model.tree_bodynum[0]) != truck.nbody - 1 or int(model.tree_dofnum[0]) != truck.nv:
        raise ValueError("the scene's first tree is not exactly the truck's bodies and dofs")


def sphere_inertia_kg_m2(mass_kg: float, radius_m: float) -> float:
    """Moment of inertia of a solid sphere about any axis through its centre."""
    return 0.4 * mass_kg * radius_m**2


class RuntimeModel:
    """Writes run-time changes into ``model`` with everything MuJoCo derives from them.

    ``truck_model`` is the compiled truck alone whose bodies, joints, dofs and tendons
    are the first ones of ``model`` (the loading scene is built by adding to the truck's
    spec); pass ``None`` when ``model`` is the truck itself."""

    def __init__(self, model: mujoco.MjModel, truck_model: mujoco.MjModel | None = None):
        self.model = model
        self._twin = None if truck_model is None else copy.deepcopy(truck_model)
        target = self._twin if self._twin is not None else model
        self._scratch = mujoco.MjData(target)
        self.payload_body = int(model.body(PAYLOAD_BODY).id)
        if self._twin is not None:
            self._check_prefix(self._twin)
            t = self._twin
            self._slices = (t.nbody, t.njnt, t.nv, t.ntendon)
            self._check_twin_constants()
        self._trees: dict[int, _BodyTree] = {}
        # Every tree of several geoms around its collidable geoms from the start, in the
        # arrays that `restore` puts back too.
        self._refit_trees()
        self._pristine = {name: arr.copy() for name, arr in numeric_arrays(model)}
        self.compiled = self._pristine  # read-only view for checks: the arrays as compiled (trees refitted)
        self._pristine_stat = (float(model.stat.meanmass), float(model.stat.meaninertia))
        self._twin_pristine = (
            None if self._twin is None else {n: a.copy() for n, a in numeric_arrays(self._twin)}
        )

    def _check_prefix(self, twin: mujoco.MjModel) -> None:
        check_truck_prefix(self.model, twin)
        if twin.nu or twin.neq:
            # Their derived constants (actuator_acc0, eq_data) would need copying too.
            raise ValueError(
                "the truck has actuators or equality constraints: RuntimeModel does not refresh them"
            )

    def _check_twin_constants(self) -> None:
        """The scene's truck slices of the derived arrays are the twin's as compiled."""
        m, t = self.model, self._twin
        nbody, _, nv, ntendon = self._slices
        for name, sl in (
            ("dof_M0", slice(0, nv)),
            ("body_subtreemass", slice(1, nbody)),
            ("body_invweight0", slice(1, nbody)),
            ("tendon_invweight0", slice(0, ntendon)),
        ):
            if not np.allclose(getattr(m, name)[sl], getattr(t, name)[sl], rtol=1e-12, atol=0.0):
                raise ValueError(
                    f"the scene's {name} differs from the truck's: the scene changed the truck's masses"
                )

    # ------------------------------------------------------------------ reset
    def restore(self) -> None:
        """Every parameter as compiled (an episode must not depend on the ones before it)."""
        for name, arr in numeric_arrays(self.model):
            arr[...] = self._pristine[name]
        self.model.stat.meanmass, self.model.stat.meaninertia = self._pristine_stat
        if self._twin is not None:
            for name, arr in numeric_arrays(self._twin):
                arr[...] = self._twin_pristine[name]

    def _refit_trees(self) -> None:
        """Every tree of several geoms around its collidable geoms (`_refit_tree`), not
        only those of bodies whose geoms are written later."""
        for body in np.flatnonzero(self.model.body_bvhnum > 1):
            self._refit_tree(int(body))

    # ------------------------------------------------------------------ lumps
    def set_sphere(self, body: int, geom: int, mass_kg: float, radius_m: float) -> None:
        """Size and mass of a lone free sphere (a simple body with one free joint and one
        geom, inertial frame at its centre), and every constant derived from them."""
        m = self.model
        if int(m.body_simple[body]) != 1 or int(m.body_dofnum[body]) != 6 or int(m.body_geomnum[body]) != 1:
            raise ValueError(f"body {body} is not a lone free sphere")
        inertia = sphere_inertia_kg_m2(mass_kg, radius_m)
        dof = int(m.body_dofadr[body])
        m.body_mass[body] = mass_kg
        m.body_inertia[body] = inertia
        m.body_subtreemass[body] = mass_kg
        m.dof_M0[dof : dof + 3] = mass_kg + m.dof_armature[dof : dof + 3]
        m.dof_M0[dof + 3 : dof + 6] = inertia + m.dof_armature[dof + 3 : dof + 6]
        # The inverse of the (diagonal) mass matrix at qpos0, armature included.
        m.body_invweight0[body] = (1.0 / m.dof_M0[dof], 1.0 / m.dof_M0[dof + 3])
        m.dof_invweight0[dof : dof + 6] = 1.0 / m.dof_M0[dof : dof + 6]
        # A rotational dof's length scale (for sleeping) is its body's size: the radius.
        m.dof_length[dof + 3 : dof + 6] = radius_m
        m.geom_size[geom, 0] = radius_m
        m.geom_rbound[geom] = radius_m
        m.geom_aabb[geom] = (0.0, 0.0, 0.0, radius_m, radius_m, radius_m)
        self._refit_tree(body)
        self._refresh_totals()

    # ---------------------------------------------------------------- payload
    def set_payload(
        self, mass_kg: float, com_m: np.ndarray, iquat: np.ndarray, moments_kg_m2: np.ndarray
    ) -> None:
        """The payload body's mass, centre of mass and principal inertia (in the dump
        body's frame), and every constant of the truck's tree derived from them."""
        b = self.payload_body
        frame = _sameframe(com_m, iquat)
        for model in (self.model, self._twin) if self._twin is not None else (self.model,):
            model.body_mass[b] = mass_kg
            model.body_ipos[b] = com_m
            model.body_iquat[b] = iquat
            model.body_inertia[b] = moments_kg_m2
            # Kinematics puts the centre of mass at the body origin of a body compiled
            # with its inertial frame there (body_sameframe), whatever body_ipos says.
            model.body_sameframe[b] = frame
        if self._twin is None:
            mujoco.mj_setConst(self.model, self._scratch)
            self._refit_trees()  # mj_setConst (MuJoCo >= 4.1) refits the trees around every geom
            return
        t, m = self._twin, self.model
        mujoco.mj_setConst(t, self._scratch)
        nbody, njnt, nv, ntendon = self._slices
        m.body_subtreemass[1:nbody] = t.body_subtreemass[1:nbody]
        m.body_invweight0[1:nbody] = t.body_invweight0[1:nbody]
        m.dof_M0[:nv] = t.dof_M0
        m.dof_invweight0[:nv] = t.dof_invweight0
        m.tendon_invweight0[:ntendon] = t.tendon_invweight0
        self._refresh_totals()

    # ------------------------------------------------------------------- pile
    def set_boxes(self, geoms: np.ndarray, half_sizes_m: np.ndarray, positions_m: np.ndarray) -> None:
        """Half sizes and positions (in their body's frame) of massless box geoms, with
        their bounding boxes and spheres."""
        m = self.model
        m.geom_size[geoms] = half_sizes_m
        m.geom_pos[geoms] = positions_m
        m.geom_aabb[geoms, :3] = 0.0
        m.geom_aabb[geoms, 3:] = half_sizes_m
        m.geom_rbound[geoms] = np.linalg.norm(half_sizes_m, axis=-1)
        for body in np.unique(m.geom_bodyid[geoms]):
            self._refit_tree(int(body))

    # ---------------------------------------------------------- collision tree
    def _refit_tree(self, body: int) -> None:
        """Refit a body's bounding-volume tree to its geoms' current bounding boxes, as
        `mj_setConst` does (the tree as compiled: nodes, children, leaves; each node the
        smallest box around its geoms' boxes in the body's inertial frame), but around its
        *collidable* geoms only (`collidable`); a node with none is a point far below
        (``PARKED_NODE_M``). A tree of one geom (a lump's) is left whole: there is nothing
        in it to skip (a body whose geoms collide with nothing never reaches the midphase),
        and a lump's collision bits change at every launch.

        Why, and why it changes no contact: MuJoCo's midphase (``mj_collideTree``)
        descends from a node to its children only if the node's box overlaps the other
        body's, and tests a leaf's own geom box before the pair's collision bits; a geom
        that collides with nothing reaches no narrowphase wherever it is. Leaving it out
        of its ancestors' boxes only stops the descent into subtrees that hold no other
        geom, and every collidable geom stays inside every box above it, so the midphase
        hands the narrowphase the same pairs, and their contacts are sorted after it. An
        empty pile is all of the dump body's 180 columns switched off (5 of its 185 geoms
        can collide): the midphase then skips them instead of testing each lump against
        every column near it, 4 times a step (RK4). Measured: 0.9 % of MuJoCo's
        instructions in an impulse episode (docs/environment.md, Performance)."""
        if int(self.model.body_bvhadr[body]) < 0:
            return
        tree = self._trees.get(body)
        if tree is None:
            tree = self._trees[body] = _BodyTree(self.model, body)
        tree.refit(self.model)

    # -------------------------------------------------------------- collision
    def set_collision(
        self,
        geoms: np.ndarray | int,
        contype: np.ndarray | int,
        conaffinity: np.ndarray | int,
        refit: bool = True,
    ) -> None:
        """Collision bits of geoms, and of their bodies (the broadphase filters bodies
        by the OR of their geoms' bits), and the collision trees of bodies of several geoms
        where a geom became collidable or stopped being so (``refit=False``: the caller
        refits them next, by `set_boxes`)."""
        m = self.model
        geoms = np.atleast_1d(geoms)
        was = collidable(m, geoms) if refit else None
        m.geom_contype[geoms] = contype
        m.geom_conaffinity[geoms] = conaffinity
        for body in np.unique(m.geom_bodyid[geoms]):
            sl = slice(int(m.body_geomadr[body]), int(m.body_geomadr[body] + m.body_geomnum[body]))
            m.body_contype[body] = np.bitwise_or.reduce(m.geom_contype[sl])
            m.body_conaffinity[body] = np.bitwise_or.reduce(m.geom_conaffinity[sl])
        # The trees hold only collidable geoms: refit those where that changed.
        if refit:
            for body in np.unique(m.geom_bodyid[geoms[was != collidable(m, geoms)]]):
                if m.body_bvhnum[body] > 1:
                    self._refit_tree(int(body))

    def set_gravcomp(self, body: int, factor: float) -> None:
        """Gravity compensation of a body (parked lumps float). MuJoCo applies it only if
        some body had it at compile time (``flg_gravcomp``, which it does not refresh at
        run time): the lump pool is compiled with it on."""
        if not self.model.flg_gravcomp and factor > 0:
            raise ValueError("the model was compiled without gravity compensation: MuJoCo would ignore it")
        self.model.body_gravcomp[body] = factor

    # ----------------------------------------------------------------- totals
    def _refresh_totals(self) -> None:
        m = self.model
        m.body_subtreemass[0] = float(np.sum(m.body_mass))
        m.stat.meanmass = float(np.mean(m.body_mass[1:]))
        # mj_setConst: the mean diagonal of the mass matrix at qpos0, which is dof_M0.
        m.stat.meaninertia = float(np.mean(m.dof_M0))


def _sameframe(ipos: np.ndarray, iquat: np.ndarray, eps: float = 1e-6) -> int:
    """How a body's inertial frame relates to the body frame, as MuJoCo's compiler and
    `mj_setConst` classify it (their tolerance is 1e-6)."""
    aligned = bool(np.all(np.abs(np.abs(iquat) - (1.0, 0.0, 0.0, 0.0)) < eps))
    if aligned and bool(np.all(np.abs(ipos) < eps)):
        return int(mujoco.mjtSameFrame.mjSAMEFRAME_BODY)
    return int(mujoco.mjtSameFrame.mjSAMEFRAME_BODYROT if aligned else mujoco.mjtSameFrame.mjSAMEFRAME_NONE)


# MuJoCo's compiler inflates a tree node that is flat along an axis by this (mjEPS).
FLAT_EPS = 1e-14

# The trees hold only collidable geoms (`RuntimeModel._refit_tree`). False: every geom,
# as `mj_setConst` makes them (the same contacts; tests/test_twin.py plays an episode
# both ways).
COLLIDABLE_TREES = True

# Where a tree node that holds no collidable geom is put (a point, in its body's inertial
# frame): a million metres below the body, where no other body's box can reach it.
PARKED_NODE_M = np.array([0.0, 0.0, -1.0e6])


def collidable(m: mujoco.MjModel, geoms: np.ndarray) -> np.ndarray:
    """Geoms that can collide with something: MuJoCo pairs two geoms only if the contype
    of one shares a bit with the conaffinity of the other, so a geom with both zero
    never collides (the pile's empty columns, the parked lumps, visual geoms). MuJoCo's
    compiler leaves the same geoms out of the trees it builds (tests/test_physics_invariants.py
    holds the two rules equal)."""
    return (m.geom_contype[geoms] != 0) | (m.geom_conaffinity[geoms] != 0)


class _BodyTree:
    """The compiled shape of one body's bounding-volume tree, to refit its boxes."""

    def __init__(self, model: mujoco.MjModel, body: int):
        adr, num = int(model.body_bvhadr[body]), int(model.body_bvhnum[body])
        self.body, self.adr, self.num = body, adr, num
        nodeid = model.bvh_nodeid[adr : adr + num]
        child = model.bvh_child[adr : adr + num]
        depth = model.bvh_depth[adr : adr + num]
        self.leaves = np.flatnonzero(nodeid >= 0)
        self.leaf_geoms = nodeid[self.leaves].copy()
        # Inner nodes by depth, deepest first: their children are done before them.
        self.levels = []
        for d in range(int(depth.max()), -1, -1):
            nodes = np.flatnonzero((depth == d) & (nodeid < 0))
            if nodes.size:
                kids = child[nodes]
                if np.any(kids < 0):
                    raise ValueError(f"an inner node of body {body}'s tree has one child")
                self.levels.append((nodes, kids[:, 0].copy(), kids[:, 1].copy()))
        self._quats = None

    def _frames(self, m: mujoco.MjModel) -> None:
        """The rotations from the geoms' frames to the body's inertial frame (no run-time
        write turns a geom or an inertial frame, but a changed one is picked up)."""
        quats = np.concatenate((m.body_iquat[self.body][None], m.geom_quat[self.leaf_geoms]))
        if self._quats is not None and np.array_equal(quats, self._quats):
            return
        self._quats = quats
        rot = _rotations(quats)
        self._rot_i, self._rot_g = rot[0], rot[1:]
        self._abs_rot = np.abs(np.einsum("ki,nkj->nij", self._rot_i, self._rot_g))

    def refit(self, m: mujoco.MjModel) -> None:
        self._frames(m)
        b, g = self.body, self.leaf_geoms
        aabb = m.geom_aabb[g]
        # Each geom's box: centre and half sizes in the body's inertial frame.
        centre = (m.geom_pos[g] + (self._rot_g @ aabb[:, :3, None])[:, :, 0] - m.body_ipos[b]) @ self._rot_i
        half = (self._abs_rot @ aabb[:, 3:, None])[:, :, 0]
        # Lower corners and negated upper corners: a node's box is the minimum of its children's.
        corners = np.empty((self.num, 6))
        corners[self.leaves, :3] = centre - half
        corners[self.leaves, 3:] = -(centre + half)
        # Geoms that collide with nothing are left out of the boxes (an empty box: lower
        # corner +inf, upper -inf), see `RuntimeModel._refit_tree`.
        if COLLIDABLE_TREES and self.leaves.size > 1:
            corners[self.leaves[~collidable(m, g)]] = np.inf
        for nodes, c0, c1 in self.levels:
            corners[nodes] = np.minimum(corners[c0], corners[c1])
        lo, hi = corners[:, :3], -corners[:, 3:]
        empty = np.isinf(lo[:, 0])
        lo[empty] = PARKED_NODE_M
        hi[empty] = PARKED_NODE_M
        flat = np.abs(hi - lo) < FLAT_EPS
        lo[flat] -= FLAT_EPS
        hi[flat] += FLAT_EPS
        box = m.bvh_aabb[self.adr : self.adr + self.num]
        box[:, :3] = (hi + lo) / 2
        box[:, 3:] = (hi - lo) / 2


def _rotations(quats: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of unit quaternions (n, 4: w, x, y, z)."""
    out = np.zeros((len(quats), 9))
    for k, q in enumerate(quats):
        mujoco.mju_quat2Mat(out[k], q)
    return out.reshape(-1, 3, 3)
