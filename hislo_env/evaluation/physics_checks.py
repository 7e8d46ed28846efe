"""Physical invariants of the loading scene, checked against first principles.

Each check runs the real scene (the truck, the lump pool, the material model and the
env's own bed-force sensor) on the installed MuJoCo and compares one measured quantity
with what Newton says it must be:

- free fall: a lump of any size accelerates at g (to 1e-6) and follows the parabola;
- rebound: a lump dropped on rigid ground with a damping-free contact comes back to its
  drop height (a conservative contact law loses nothing; what is lost is the
  integrator's);
- pass momentum: over a whole pass into the body with full contact, the impulse the
  material puts into the body (the bed-force signal, integrated) equals the momentum the
  lumps carried when they entered the physics, plus their weight times the time they
  spent in it, minus the momentum they still carry;
- momentum by mass: a small and a large lump dropped at the same speed put impulses into
  the body in proportion to their masses;
- absorption: absorbing lumps that rest on the body into its payload leaves the truck in
  equilibrium (its accelerations do not jump);
- derived constants: every run-time write leaves the model as `mj_setConst` would (the
  collision trees refitted included); the trees contain their geoms; a lump rests on a
  pile column raised at run time.

`bench/physics_checks.py` prints them as a table; the default test suite asserts them.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from hislo_env.config import loader
from hislo_env.model.runtime import FLAT_EPS, PARKED_NODE_M, collidable, numeric_arrays
from hislo_env.simulation.loading import LoadingSim
from hislo_env.simulation.material import sphere_diameter_m, sphere_mass_kg

# A place over the ground plane, far from the truck, for the checks that need open space (m).
OPEN_GROUND_XY_M = (-40.0, 40.0)
# Arrays that a run-time write leaves as compiled on purpose (hislo_env.model.runtime):
# the offsets of cameras and lights from the centre of mass, which only tracking cameras read.
CONSERVATIVE_ARRAYS = frozenset({"cam_poscom0", "light_poscom0"})


@dataclass(frozen=True)
class CheckResult:
    name: str
    quantity: str
    measured: float
    expected: float
    tolerance: float  # on the error
    why: str  # what the tolerance allows for
    relative: bool = True  # error |measured - expected| / |expected|, else |measured - expected|

    @property
    def error(self) -> float:
        diff = abs(self.measured - self.expected)
        return diff / max(abs(self.expected), 1e-300) if self.relative else diff

    @property
    def passed(self) -> bool:
        return bool(np.isfinite(self.measured) and self.error <= self.tolerance)

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "quantity": self.quantity,
            "measured": self.measured,
            "expected": self.expected,
            "error": self.error,
            "relative": self.relative,
            "tolerance": self.tolerance,
            "passed": self.passed,
            "why": self.why,
        }


def make_sim(**overrides) -> LoadingSim:
    """The default GentleDump scene, with config fields replaced by ``overrides``."""
    cfg = loader.load("env", "gentle_dump")
    return LoadingSim(cfg.model_copy(update=overrides))


def _lump_mass_kg(sim: LoadingSim, diameter_m: float) -> tuple[float, float]:
    density = sim.material_cfg.particle_density_kg_per_m3
    mass = float(sphere_mass_kg(diameter_m, density))
    return mass, sphere_diameter_m(mass, density) / 2


def _emit(sim: LoadingSim, position_m, velocity_mps, mass_kg: float, radius_m: float) -> int:
    slot = sim.material.free_slots[0]
    if not sim.material.emit(
        np.asarray(position_m, float), np.asarray(velocity_mps, float), mass_kg, radius_m, 0
    ):
        raise RuntimeError("the lump pool is exhausted")
    return slot


def _lump_state(sim: LoadingSim, slot: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration (world, m, m/s, m/s^2) of a lump's centre."""
    sc, d = sim.scene, sim.data
    q, v = int(sc.lump_qpos[slot]), int(sc.lump_dof[slot])
    return d.qpos[q : q + 3].copy(), d.qvel[v : v + 3].copy(), d.qacc[v : v + 3].copy()


# ---------------------------------------------------------------- free fall
def free_fall(
    sim: LoadingSim | None = None, diameters_m=(0.5, 0.9, 1.2, 1.5), duration_s: float = 0.5
) -> list[CheckResult]:
    """Lumps of several sizes, released at rest in open space, fall at g."""
    sim = sim or make_sim()
    g = float(-sim.model.opt.gravity[2])
    results = []
    for diameter in diameters_m:
        sim.reset(np.random.default_rng(0))
        mass, radius = _lump_mass_kg(sim, diameter)
        slot = _emit(sim, (*OPEN_GROUND_XY_M, 20.0), (0.0, 0.0, 0.0), mass, radius)
        z0 = _lump_state(sim, slot)[0][2]
        n = int(round(duration_s / sim.dt))
        for _ in range(n):
            mujoco.mj_step(sim.model, sim.data)
        z, _, acc = _lump_state(sim, slot)
        z = z[2]
        t = n * sim.dt
        results.append(
            CheckResult(
                f"free fall, {diameter:.2f} m lump ({mass:,.0f} kg)",
                "vertical acceleration (m/s^2)",
                float(-acc[2]),
                g,
                1e-6,
                "nothing but gravity acts; MuJoCo computes the acceleration to machine precision",
            )
        )
        results.append(
            CheckResult(
                f"free fall, {diameter:.2f} m lump",
                f"drop in {t:.2f} s (m)",
                float(z0 - z),
                0.5 * g * t * t,
                1e-6,
                "RK4 integrates a constant acceleration exactly",
            )
        )
    return results


# ------------------------------------------------------------------ rebound
def rebound(
    sim: LoadingSim | None = None, drop_m: float = 2.0, diameter_m: float = 0.9, damping_ratio: float = 0.0
) -> CheckResult:
    """A lump dropped on rigid ground whose contact is a pure spring returns to its drop height.

    The ground's contact is set to MuJoCo's direct form (stiffness k, damping b) with a
    constant impedance d = 0.99, so that the penetration obeys
    r'' = -k r - b r' - (1 - d) g: with b = 0 a conservative contact law (a spring under
    a constant force), and the rebound height measures the energy the integrator loses;
    the contact period 2 pi / sqrt(k) = 63 ms spans 30 time steps. ``damping_ratio`` > 0
    sets b = 2 zeta sqrt(k) (the check then fails: the lump loses energy, as it should)."""
    sim = sim or make_sim()
    m = sim.model
    ground = m.geom("ground").id
    stiffness, impedance = 1.0e4, 0.99
    damping = 2.0 * damping_ratio * np.sqrt(stiffness)
    sim.reset(np.random.default_rng(0))
    m.geom_solref[ground] = (-stiffness, -damping)
    m.geom_solimp[ground, :3] = (impedance, impedance, 0.001)
    try:
        mass, radius = _lump_mass_kg(sim, diameter_m)
        slot = _emit(sim, (*OPEN_GROUND_XY_M, radius + drop_m), (0.0, 0.0, 0.0), mass, radius)
        touched, peak = False, 0.0
        for _ in range(int(round(3.0 / sim.dt))):
            mujoco.mj_step(m, sim.data)
            z, v, _ = _lump_state(sim, slot)
            touched = touched or z[2] < radius
            if touched and z[2] > radius:
                peak = max(peak, float(z[2] - radius))
                if v[2] < 0:
                    break
    finally:
        sim.reset(np.random.default_rng(0))  # restores the ground's contact parameters
    label = "damping off" if damping_ratio == 0 else f"{damping_ratio:.0%} of critical damping"
    return CheckResult(
        f"rebound, {diameter_m:.2f} m lump, {label}",
        "rebound height (m)",
        peak,
        drop_m,
        5e-3,
        "a conservative contact returns all energy; "
        "the contact switches on and off between time steps (O(dt) of the 30-step contact)",
    )


# ------------------------------------------------------------ pass momentum
def pass_momentum(seed: int = 3, pass_mass_kg: float = 30e3, rate_fraction: float = 0.5) -> CheckResult:
    """Impulse of one pass on the body, from the bed-force signal, against the material's momentum.

    Full contact (no absorption), one pass of ``pass_mass_kg`` (30 t: some 40 lumps,
    within the pool, so the door never waits for a body) released at half the maximum
    rate from the lowest door height, simulated until the truck has settled. Lumps
    enter the physics (`MaterialModel.emit`) with a known momentum; between then and the
    end, the net force of material on the body is the rate of change of the material's
    downward momentum plus its weight. Lump-lump contacts are internal; a lump that
    spills touches the ground instead, so the check requires none to spill."""
    sim = make_sim(absorb_settled=False, n_passes=1)
    sim.shovel = sim.shovel.model_copy(update={"pass_mass_kg": pass_mass_kg})
    sim.meter.record = True
    sim.reset(np.random.default_rng(seed))
    g = float(-sim.model.opt.gravity[2])
    entered = {"p": 0.0, "m": 0.0, "mt": 0.0}
    emit = sim.material.emit

    def counted_emit(position_m, velocity_mps, mass_kg, radius_m, pass_index):
        ok = emit(position_m, velocity_mps, mass_kg, radius_m, pass_index)
        if ok:
            entered["p"] += mass_kg * -float(velocity_mps[2])
            entered["m"] += mass_kg
            entered["mt"] += mass_kg * float(sim.data.time)
        return ok

    sim.material.emit = counted_emit
    for _ in range(5000):
        step = sim.step(
            rate_kg_per_s=rate_fraction * sim.shovel.max_release_rate_kg_per_s,
            height_m=sim.dipper.min_height_m,
        )
        if step.terminated:
            break
    else:
        raise RuntimeError("pass momentum check: the pass did not end within 500 s")
    if sim.material.ledger.spilled_kg > 0.0:
        raise RuntimeError(
            f"pass momentum check: {sim.material.ledger.spilled_kg:.0f} kg spilled; choose another seed"
        )
    h = sim.meter.history.arrays()
    t_end = float(sim.data.time)
    impulse = float(np.sum(h["bed_force_n"]) * sim.dt)
    slots = np.fromiter(sim.material.active, dtype=int)
    masses = np.array([sim.material.active[int(s)].mass_kg for s in slots])
    v_end = sim.data.qvel[sim.scene.lump_dof[slots] + 2]
    expected = entered["p"] + g * (t_end * entered["m"] - entered["mt"]) - float(np.sum(masses * -v_end))
    return CheckResult(
        f"pass momentum, {entered['m'] / 1e3:.0f} t in {len(slots)} lumps, {t_end:.1f} s",
        "impulse on the body (N s)",
        impulse,
        expected,
        0.01,
        "the sensor samples the contact force at the start of each step while RK4 weights four stages; "
        "over impacts of 8-30 ms this left Riemann sum differs by well under 1 %",
    )


# ---------------------------------------------------------- momentum by mass
def impact_impulse(sim: LoadingSim, diameter_m: float, speed_mps: float) -> tuple[float, float]:
    """(mass kg, impulse N s) of a lump hitting the rigid ground at ``speed_mps``: the
    normal contact impulse over the impact, the lump's weight over it taken out."""
    sim.reset(np.random.default_rng(0))
    m, d = sim.model, sim.data
    mass, radius = _lump_mass_kg(sim, diameter_m)
    slot = _emit(sim, (*OPEN_GROUND_XY_M, radius + 0.01), (0.0, 0.0, -speed_mps), mass, radius)
    geom, ground = int(sim.scene.lump_geom[slot]), m.geom("ground").id
    g = float(-m.opt.gravity[2])
    impulse, steps, wrench = 0.0, 0, np.zeros(6)
    for _ in range(int(round(1.0 / sim.dt))):
        mujoco.mj_step(m, d)
        force = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if {int(c.geom[0]), int(c.geom[1])} == {geom, ground}:
                mujoco.mj_contactForce(m, d, i, wrench)
                force += wrench[0] * abs(c.frame[2])  # normal force, the frame's first axis is the normal
        if force == 0.0 and steps:
            break
        if force > 0.0 or steps:
            impulse += force * sim.dt
            steps += 1
    return mass, impulse - mass * g * steps * sim.dt


def momentum_by_mass(
    sim: LoadingSim | None = None, small_m: float = 0.5, large_m: float = 1.5, speed_mps: float = 6.0
) -> CheckResult:
    """A 0.5 m and a 1.5 m lump hitting rigid ground at the same speed: impulse ratio = mass ratio."""
    sim = sim or make_sim()
    m_small, j_small = impact_impulse(sim, small_m, speed_mps)
    m_large, j_large = impact_impulse(sim, large_m, speed_mps)
    sim.reset(np.random.default_rng(0))
    return CheckResult(
        f"momentum by mass, {m_small:,.0f} kg and {m_large:,.0f} kg at {speed_mps:g} m/s",
        "impulse ratio / mass ratio",
        (j_large / j_small) / (m_large / m_small),
        1.0,
        1e-6,
        "MuJoCo's contact law is defined per unit of effective mass, "
        "so both impacts are the same motion scaled by mass",
    )


# ---------------------------------------------------------------- absorption
def absorption_equilibrium(n_lumps: int = 6, diameter_m: float = 0.9) -> CheckResult:
    """Lumps at rest on the body floor, then absorbed into the payload: the truck's
    accelerations before and after, relative to g."""
    sim = make_sim(absorb_settled=False)
    sim.reset(np.random.default_rng(0))
    mass, radius = _lump_mass_kg(sim, diameter_m)
    floor = float(sim.data.site("body_floor_center").xpos[2])
    x0, y0 = sim.data.site("body_floor_center").xpos[:2]
    for k in range(n_lumps):
        _emit(
            sim,
            (x0 - 2.5 + 2.0 * (k % 3), y0 - 1.2 + 2.4 * (k // 3), floor + radius + 0.01),
            (0, 0, 0),
            mass,
            radius,
        )
    for _ in range(int(round(12.0 / sim.dt))):
        mujoco.mj_step(sim.model, sim.data)
    mujoco.mj_forward(sim.model, sim.data)
    nv = sim.truck.model.nv
    before = sim.data.qacc[:nv].copy()
    slots = np.fromiter(sim.material.active, dtype=int)
    pos = sim.material.positions(slots)
    sim.material._absorb(
        slots, pos, sim.material.to_truck_frame(pos), sim.material._velocity_relative_to_body(slots, pos)
    )
    mujoco.mj_forward(sim.model, sim.data)
    after = sim.data.qacc[:nv].copy()
    g = float(-sim.model.opt.gravity[2])
    jump = float(np.max(np.abs(after - before)) / g)
    return CheckResult(
        f"absorption of {n_lumps} x {mass:,.0f} kg resting lumps",
        "largest jump of a truck joint acceleration / g",
        jump,
        0.0,
        1e-3,
        "the resting lumps' contact forces balance their weight to the solver's tolerance; "
        "the payload carries the same weight at the same place",
        relative=False,
    )


# ---------------------------------------------------------- derived constants
def setconst_difference(model: mujoco.MjModel) -> tuple[float, str]:
    """Largest relative difference between ``model``'s numeric arrays (and statistics)
    and those of a copy on which `mj_setConst` ran, and where it is."""
    reference = copy.deepcopy(model)
    mujoco.mj_setConst(reference, mujoco.MjData(reference))
    worst, where = 0.0, "none"
    for name, arr in numeric_arrays(model):
        if name in CONSERVATIVE_ARRAYS:
            continue
        ref = getattr(reference, name).astype(float)
        if name == "bvh_aabb":
            ref = _collidable_trees(model, ref)
        # Relative to each value, with a floor at 1e-9 of the array's largest (values
        # that are zero up to rounding carry no relative precision).
        floor = 1e-9 * max(float(np.max(np.abs(ref))), 1e-300)
        err = float(np.max(np.abs(arr.astype(float) - ref) / np.maximum(np.abs(ref), floor)))
        if err > worst:
            worst, where = err, name
    for stat in ("meanmass", "meaninertia"):
        err = abs(getattr(model.stat, stat) - getattr(reference.stat, stat)) / abs(
            getattr(reference.stat, stat)
        )
        if err > worst:
            worst, where = err, f"stat.{stat}"
    return worst, where


def _leaf_corners(m: mujoco.MjModel, body: int) -> dict[int, np.ndarray]:
    """The 8 corners of each leaf's geom box (node -> (8, 3)) in ``body``'s inertial frame."""
    ipos, qinv = m.body_ipos[body], np.zeros(4)
    mujoco.mju_negQuat(qinv, m.body_iquat[body])
    adr, num = int(m.body_bvhadr[body]), int(m.body_bvhnum[body])
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    corners = {}
    for node in range(num):
        g = int(m.bvh_nodeid[adr + node])
        if g < 0:
            continue
        local = []
        for c in m.geom_aabb[g, :3] + signs * m.geom_aabb[g, 3:]:
            in_body, out = np.zeros(3), np.zeros(3)
            mujoco.mju_rotVecQuat(in_body, c, m.geom_quat[g])
            mujoco.mju_rotVecQuat(out, in_body + m.geom_pos[g] - ipos, qinv)
            local.append(out)
        corners[node] = np.array(local)
    return corners


def _subtree_leaves(m: mujoco.MjModel, adr: int, node: int) -> tuple[list[int], list[int]]:
    """The leaves under ``node`` of the tree at ``adr``, and those whose geom can collide."""
    stack, leaves = [node], []
    while stack:
        k = stack.pop()
        if m.bvh_nodeid[adr + k] >= 0:
            leaves.append(k)
        stack.extend(int(c) for c in m.bvh_child[adr + k] if c >= 0)
    live = collidable(m, m.bvh_nodeid[adr + np.array(leaves, dtype=int)])
    return leaves, [k for k, ok in zip(leaves, live.tolist(), strict=True) if ok]


def _collidable_trees(m: mujoco.MjModel, setconst_boxes: np.ndarray) -> np.ndarray:
    """The tree boxes `RuntimeModel` keeps (`RuntimeModel._refit_tree`), from
    `mj_setConst`'s (``setconst_boxes``, nbvh x 6): a node whose geoms can all collide
    as `mj_setConst` makes it; a node holding one that collides with nothing (contype and
    conaffinity 0) the smallest box around its collidable geoms' boxes, computed here from
    the geoms' corners, or ``PARKED_NODE_M`` if it holds none; a tree of one geom as
    `mj_setConst` makes it."""
    out = setconst_boxes.copy()
    for body in range(m.nbody):
        adr, num = int(m.body_bvhadr[body]), int(m.body_bvhnum[body])
        if adr < 0 or num == 1:
            continue
        corners = None
        for node in range(num):
            leaves, live = _subtree_leaves(m, adr, node)
            if len(live) == len(leaves):
                continue
            if not live:
                # a point, inflated along each axis as MuJoCo's compiler does a flat node
                lo, hi = PARKED_NODE_M - FLAT_EPS, PARKED_NODE_M + FLAT_EPS
                out[adr + node, :3], out[adr + node, 3:] = (hi + lo) / 2, (hi - lo) / 2
                continue
            corners = corners if corners is not None else _leaf_corners(m, body)
            pts = np.concatenate([corners[k] for k in live])
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            out[adr + node, :3], out[adr + node, 3:] = (hi + lo) / 2, (hi - lo) / 2
    return out


def derived_constants(sim: LoadingSim | None = None, n_lumps: int = 8, seed: int = 0) -> CheckResult:
    """Lumps of random sizes, a payload and pile columns written at run time, then every
    numeric array of the model against a copy on which `mj_setConst` ran (the trees' boxes
    against `mj_setConst`'s where their geoms can all collide, else against the box of their
    collidable geoms: `_collidable_trees`)."""
    sim = sim or make_sim()
    rng = np.random.default_rng(seed)
    sim.reset(rng)
    for k in range(n_lumps):
        mass, radius = sim.sizer.draw(rng, 1e9)
        _emit(sim, (OPEN_GROUND_XY_M[0] - 3.0 * k, OPEN_GROUND_XY_M[1], 10.0), (0, 0, 0), mass, radius)
    sim.material._park(sim.scene.n_lumps - 1)
    sim.truck.write_payload(sim.scene.runtime, sim.truck.layout.payload(80e3))
    sim.pile.pending_m3[2:8, 1:4] = rng.uniform(0.5, 3.0, size=(6, 3))
    sim.pile.grow(np.zeros((0, 3)), np.zeros(0))
    worst, where = setconst_difference(sim.model)
    sim.reset(np.random.default_rng(0))
    return CheckResult(
        "run-time writes vs mj_setConst",
        f"largest relative difference of any array (worst: {where})",
        worst,
        0.0,
        1e-12,
        "floating-point order only (the collision trees included, around their collidable geoms; "
        "that they contain them is collision_tree's check)",
        relative=False,
    )


def collision_tree(sim: LoadingSim | None = None, seed: int = 1) -> CheckResult:
    """The bounding-volume trees of the dump body and of a lump contain their collidable
    geoms after the pile has grown, the lump was emitted and a payload was written: the
    largest distance (m) by which such a geom's current bounding box sticks out of any tree
    node above it, in its body's inertial frame (the dump body's must not have moved). That
    the trees are also as tight as `mj_setConst` makes them (around the collidable geoms)
    is `derived_constants`'s check."""
    sim = sim or make_sim()
    rng = np.random.default_rng(seed)
    sim.reset(rng)
    m = sim.model
    b = sim.scene.body_id
    compiled = sim.scene.runtime.compiled
    mass, radius = sim.sizer.draw(rng, 1e9)
    slot = _emit(sim, (*OPEN_GROUND_XY_M, 10.0), (0.0, 0.0, 0.0), mass, radius)
    sim.truck.write_payload(sim.scene.runtime, sim.truck.layout.payload(150e3))
    sim.pile.pending_m3[:, :] = rng.uniform(0.0, 2.0, size=sim.pile.pending_m3.shape)
    sim.pile.grow(np.zeros((0, 3)), np.zeros(0))
    moved = float(
        np.max(np.abs(m.body_ipos[b] - compiled["body_ipos"][b]))
        + np.max(np.abs(m.body_iquat[b] - compiled["body_iquat"][b]))
    )
    worst = max(moved, _tree_excess_m(m, b), _tree_excess_m(m, int(sim.scene.lump_body[slot])))
    sim.reset(np.random.default_rng(0))
    return CheckResult(
        "collision trees after pile growth, a lump and a payload",
        "largest excess of a geom beyond a tree node above it (m)",
        max(worst, 0.0),
        0.0,
        1e-9,
        "the trees are refitted to the geoms' current boxes; the dump body's inertial frame stays put",
        relative=False,
    )


def _tree_excess_m(m: mujoco.MjModel, body: int) -> float:
    """Largest distance by which a corner of a collidable geom's bounding box lies outside
    a node of ``body``'s tree that holds the geom, in the body's inertial frame (geoms
    that collide with nothing are left out of the trees: `RuntimeModel._refit_tree`)."""
    adr, num = int(m.body_bvhadr[body]), int(m.body_bvhnum[body])
    corners = _leaf_corners(m, body)  # leaf node -> its geom's box corners
    worst = -np.inf
    for node in range(num):
        box = m.bvh_aabb[adr + node]
        live = _subtree_leaves(m, adr, node)[1]
        if live:
            pts = np.concatenate([corners[k] for k in live])
            worst = max(worst, float(np.max(np.abs(pts - box[:3]) - box[3:])))
    return worst


def pile_contact(
    sim: LoadingSim | None = None, height_m: float = 0.8, diameter_m: float = 0.9
) -> CheckResult:
    """A lump set down on one pile column raised at run time rests on its top: the
    column's bounds, position and collision bits written at run time make it collide
    where it now is. Measured: the lump's bottom above the floor after 1 s (m)."""
    sim = sim or make_sim()
    sim.reset(np.random.default_rng(0))
    pile = sim.pile
    i, j = pile.grid.shape[0] // 2, pile.grid.shape[1] // 2
    pile.heights_m[i, j] = height_m
    pile._write(np.ones(pile.grid.shape, dtype=bool))
    mujoco.mj_forward(sim.model, sim.data)
    geom = int(pile._geoms[i, j])
    top = (
        sim.data.geom_xpos[geom] + sim.data.geom_xmat[geom].reshape(3, 3)[:, 2] * sim.model.geom_size[geom, 2]
    )
    mass, radius = _lump_mass_kg(sim, diameter_m)
    slot = _emit(sim, top + (0.0, 0.0, radius + 0.02), (0.0, 0.0, 0.0), mass, radius)
    for _ in range(int(round(1.0 / sim.dt))):
        mujoco.mj_step(sim.model, sim.data)
    lump_geom = int(sim.scene.lump_geom[slot])
    touching = any(
        {int(c.geom[0]), int(c.geom[1])} == {lump_geom, geom} for c in sim.data.contact[: sim.data.ncon]
    )
    bottom = (
        float(sim.material.to_truck_frame(_lump_state(sim, slot)[0])[0, 2]) - radius - pile.grid.floor_z_m
    )
    sim.reset(np.random.default_rng(0))
    return CheckResult(
        f"lump resting on a pile column raised to {height_m:g} m",
        "lump bottom above the floor (m)",
        bottom if touching else float("nan"),
        height_m,
        0.01,
        "a resting lump sinks (1 - d) g / (d k), under 1 mm, "
        "into the 30 ms pile contact; NaN if it does not touch that column",
    )


def run_all() -> list[CheckResult]:
    """Every check, on one scene where they can share it."""
    sim = make_sim()
    results = free_fall(sim)
    results.append(rebound(sim))
    results.append(momentum_by_mass(sim))
    results.append(pass_momentum())
    results.append(absorption_equilibrium())
    results.append(derived_constants(sim))
    results.append(collision_tree(sim))
    results.append(pile_contact(sim))
    return results
