"""Physical invariants of the material and the payload (hislo_env.evaluation.physics_checks),
and proof that each check fails on the physics it is there to catch."""

import copy
from contextlib import contextmanager

import mujoco
import numpy as np
import pytest

from hislo_env.evaluation import physics_checks as pc
from hislo_env.model.runtime import numeric_arrays


@pytest.fixture(scope="module")
def sim():
    return pc.make_sim()


def _assert(result: pc.CheckResult) -> None:
    assert result.passed, (
        f"{result.name}: {result.quantity} = {result.measured:.6g}, expected "
        f"{result.expected:.6g} (error {result.error:.2e} > {result.tolerance:g})"
    )


def test_every_lump_size_falls_at_g(sim):
    results = pc.free_fall(sim)
    assert len(results) == 8
    for r in results:
        _assert(r)


def break_lump_inertia(runtime):
    """The bug of issue 10: a lump's mass written, its dof_M0 left as compiled for the
    largest lump. Returns the function that undoes it."""
    original = runtime.set_sphere

    def stale_set_sphere(body, geom, mass_kg, radius_m):
        dof = int(runtime.model.body_dofadr[body])
        stale = runtime.model.dof_M0[dof : dof + 6].copy()
        original(body, geom, mass_kg, radius_m)
        runtime.model.dof_M0[dof : dof + 6] = stale

    runtime.set_sphere = stale_set_sphere
    return lambda: setattr(runtime, "set_sphere", original)


@contextmanager
def stale_lump_inertia(runtime):
    undo = break_lump_inertia(runtime)
    try:
        yield
    finally:
        undo()


def test_free_fall_check_catches_a_lump_with_the_inertia_of_the_largest(sim):
    with stale_lump_inertia(sim.scene.runtime):
        small = pc.free_fall(sim, diameters_m=(0.5,))[0]
    sim.reset(np.random.default_rng(0))
    assert not small.passed
    assert small.measured == pytest.approx(
        9.81 * 134.2 / 3622.6, rel=0.02
    )  # gravity on m, inertia of 3,622 kg


def test_momentum_checks_catch_the_stale_inertia(sim):
    with stale_lump_inertia(sim.scene.runtime):
        assert not pc.momentum_by_mass(sim).passed
    sim.reset(np.random.default_rng(0))
    original = pc.make_sim

    def stale_make_sim(**overrides):
        made = original(**overrides)
        break_lump_inertia(made.scene.runtime)
        return made

    pc.make_sim = stale_make_sim
    try:
        assert not pc.pass_momentum().passed
    finally:
        pc.make_sim = original


def test_damping_free_contact_returns_the_drop_height(sim):
    _assert(pc.rebound(sim))


def test_rebound_check_sees_contact_damping(sim):
    """30 % of critical damping: a linear spring-dashpot would rebound to
    exp(-2 pi 0.3 / sqrt(0.91)) = 14 %."""
    damped = pc.rebound(sim, damping_ratio=0.3)
    assert not damped.passed
    assert 0.05 < damped.measured / damped.expected < 0.3


def test_impacts_transfer_momentum_in_proportion_to_mass(sim):
    _assert(pc.momentum_by_mass(sim))


def test_pass_impulse_on_the_body_equals_the_material_momentum():
    _assert(pc.pass_momentum())


def test_absorbing_resting_lumps_keeps_the_truck_in_equilibrium():
    _assert(pc.absorption_equilibrium())


def test_run_time_writes_match_mj_setconst(sim):
    _assert(pc.derived_constants(sim))


def test_constants_check_catches_a_stale_write(sim):
    """Writing a lump's mass the old way (body_mass and inertia only) is seen."""
    sim.reset(np.random.default_rng(0))
    slot = sim.material.free_slots[0]
    body = int(sim.scene.lump_body[slot])
    sim.model.body_mass[body] = 500.0
    sim.model.body_inertia[body] = 0.4 * 500.0 * 0.25
    reference = copy.deepcopy(sim.model)
    mujoco.mj_setConst(reference, mujoco.MjData(reference))
    stale = [
        name
        for name, arr in numeric_arrays(sim.model)
        if name not in pc.CONSERVATIVE_ARRAYS and not np.allclose(arr, getattr(reference, name))
    ]
    sim.reset(np.random.default_rng(0))
    assert {"dof_M0", "body_invweight0", "dof_invweight0", "body_subtreemass"} <= set(stale)


def test_constants_check_catches_a_stale_collision_tree(sim):
    """Pile columns and lumps written without refitting the collision trees (the dump
    body's left as compiled, at full column height) are seen."""
    runtime = sim.scene.runtime
    runtime._refit_tree = lambda body: None
    try:
        result = pc.derived_constants(sim)
    finally:
        del runtime._refit_tree
        sim.reset(np.random.default_rng(0))
    assert not result.passed and "bvh_aabb" in result.quantity


def test_collision_trees_stay_valid(sim):
    _assert(pc.collision_tree(sim))


def test_lump_rests_on_a_pile_column_raised_at_run_time(sim):
    _assert(pc.pile_contact(sim))


def test_pile_contact_check_catches_stale_bounds(sim):
    """A column whose bounding sphere was left at a tiny compiled size is never tested
    for contact: the lump falls past it to the floor."""
    runtime = sim.scene.runtime
    original = runtime.set_boxes

    def stale_bounds(geoms, half_sizes_m, positions_m):
        original(geoms, half_sizes_m, positions_m)
        sim.model.geom_rbound[geoms] = 1e-3

    runtime.set_boxes = stale_bounds
    try:
        result = pc.pile_contact(sim)
    finally:
        runtime.set_boxes = original
        sim.reset(np.random.default_rng(0))
    assert not result.passed


def test_payload_moves_the_centre_of_mass_of_the_truck(sim):
    """The payload body's inertial frame is where the payload is (body_sameframe kept in step):
    the truck's centre of mass moves by payload x offset / total mass."""
    sim.reset(np.random.default_rng(0))
    mujoco.mj_forward(sim.model, sim.data)
    chassis = sim.model.body("chassis").id
    empty_com = sim.data.subtree_com[chassis].copy()
    empty_mass = float(sim.model.body_subtreemass[chassis])
    payload = sim.truck.layout.payload(100e3)
    sim.truck.write_payload(sim.scene.runtime, payload)
    mujoco.mj_forward(sim.model, sim.data)
    payload_world = sim.data.xipos[sim.model.body("payload").id].copy()
    expected = (empty_mass * empty_com + 100e3 * payload_world) / (empty_mass + 100e3)
    got = sim.data.subtree_com[chassis].copy()
    body_origin = sim.data.xpos[sim.scene.body_id].copy()
    sim.reset(np.random.default_rng(0))
    assert np.linalg.norm(payload_world - body_origin) > 1.0  # the payload sits well away from the pivot
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_reset_restores_every_parameter(sim):
    sim.reset(np.random.default_rng(0))
    compiled = {name: arr.copy() for name, arr in numeric_arrays(sim.model)}
    stats = (sim.model.stat.meanmass, sim.model.stat.meaninertia)
    pc.derived_constants(sim)  # writes lumps, payload and pile, then resets
    sim.reset(np.random.default_rng(0))
    for name, arr in numeric_arrays(sim.model):
        assert np.array_equal(arr, compiled[name]), name
    assert (sim.model.stat.meanmass, sim.model.stat.meaninertia) == stats


_FOUR_GEOMS = """
<mujoco>
  <worldbody>
    <body name="box">
      <freejoint/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <geom name="off" type="box" size=".1 .1 .1" pos="-1 0 0" contype="0" conaffinity="0"/>
      <geom name="affinity" type="box" size=".1 .1 .1" pos="0 0 0" contype="0" conaffinity="1"/>
      <geom name="type" type="box" size=".1 .1 .1" pos="1 0 0" contype="1" conaffinity="0"/>
      <geom name="both" type="box" size=".1 .1 .1" pos="2 0 0"/>
      <body name="payload"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_collidable_geoms_are_the_ones_mujocos_compiler_puts_in_its_trees():
    """`runtime.collidable` is MuJoCo's own rule: its compiler builds a body's tree from the
    geoms with a nonzero contype or conaffinity (3 of 4 here, so 5 nodes), and the run-time
    refit keeps that rule when a geom is switched off (its node parked, the rest tight)
    or on again, which `derived_constants`'s comparison then holds."""
    from hislo_env.model.runtime import PARKED_NODE_M, RuntimeModel, collidable

    m = mujoco.MjModel.from_xml_string(_FOUR_GEOMS)
    b = m.body("box").id
    geoms = np.arange(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])
    assert collidable(m, geoms).tolist() == [False, True, True, True]
    assert m.body_bvhnum[b] == 2 * 3 - 1  # the compiler left "off" out
    adr, num = int(m.body_bvhadr[b]), int(m.body_bvhnum[b])
    in_tree = {int(g) for g in m.bvh_nodeid[adr : adr + num] if g >= 0}
    assert in_tree == {int(g) for g in geoms[collidable(m, geoms)]}
    runtime = RuntimeModel(m)
    assert pc.setconst_difference(m)[0] < 1e-12
    g_both = m.geom("both").id
    runtime.set_collision(g_both, 0, 0)  # switched off: out of the boxes
    assert pc.setconst_difference(m)[0] < 1e-12
    leaf = adr + int(np.flatnonzero(m.bvh_nodeid[adr : adr + num] == g_both)[0])
    np.testing.assert_array_equal(m.bvh_aabb[leaf, :3], PARKED_NODE_M)
    assert m.bvh_aabb[adr, 0] + m.bvh_aabb[adr, 3] < 1.2  # the root now ends at x = 1.1
    runtime.set_collision(g_both, 1, 1)  # and on again
    assert pc.setconst_difference(m)[0] < 1e-12
    runtime.set_collision(g_both, 0, 0, refit=False)  # the caller's refit left out: seen
    assert pc.setconst_difference(m)[0] > 1e-3
