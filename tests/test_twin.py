"""The truck twin (`hislo_env.simulation.twin`): stepping the truck alone while nothing else
in the scene moves gives the scene's episodes bit for bit."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import hislo_env
from hislo_env.agents.scripted import make_policy
from hislo_env.model.runtime import numeric_arrays
from hislo_env.simulation.twin import GUARD_M, TRUCK_CONSTANTS

ONE_PASS = {"n_passes": 1}


def _episode(use_twin: bool, policy: str, seed: int, config: dict | None = None, options=None, **params):
    env = gym.make(hislo_env.ENV_ID, **(config or {}))
    sim = env.unwrapped.sim
    sim.use_twin = use_twin
    pol = make_policy(policy, **params) if policy != "random" else None
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed, options=options)
    sim = env.unwrapped.sim  # a condition set has its own scene
    sim.use_twin = use_twin
    trace, done = [obs], False
    while not done:
        a = pol.act(obs, env.unwrapped.action_limits) if pol else rng.uniform(-1, 1, 2).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        done = term or trunc
        trace += [
            obs,
            np.array([r]),
            np.array([v for v in info.values() if np.isscalar(v) and not isinstance(v, str)], dtype=float),
        ]
        # and what the simulation reads of the scene's data between steps (the truck's part)
        d, nb, nv = sim.data, sim.twin.nbody, sim.twin.nv
        trace += [d.qpos.copy(), d.qvel.copy(), d.qacc[:nv].copy(), d.sensordata.copy(), np.array([d.time])]
        trace += [
            d.xpos[:nb].copy(),
            d.xmat[:nb].copy(),
            d.cvel[:nb].copy(),
            d.site_xpos[sim.twin.sites].copy(),
        ]
    return trace, sim.twin.steps, sim


def _identical(a, b) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize(
    ("policy", "seed", "config", "params"),
    [
        ("impulse", 1, None, {}),
        ("random", 5, ONE_PASS, {}),
        ("lower-then-release", 3, ONE_PASS, {"height_m": 2.5, "rate_fraction": 0.5}),
    ],
)
def test_episodes_with_the_twin_are_the_scenes_bit_for_bit(policy, seed, config, params):
    scene, n_scene, _ = _episode(False, policy, seed, config, **params)
    twin, n_twin, sim = _episode(True, policy, seed, config, **params)
    assert n_scene == 0 and n_twin > 1000  # the twin took the quiet steps...
    assert _identical(scene, twin)  # ... and every observation, reward and info value is the same


def test_the_same_under_other_conditions_with_material_already_in_the_truck():
    options = {
        "conditions": {"ground": "soft", "initial_payload_kg": 40e3, "suspension_stiffness_scale": 1.1}
    }
    scene, _, _ = _episode(False, "constant", 2, ONE_PASS, options, rate_fraction=1.0, height_m=3.0)
    twin, n_twin, sim = _episode(True, "constant", 2, ONE_PASS, options, rate_fraction=1.0, height_m=3.0)
    assert n_twin > 1000 and _identical(scene, twin)
    assert sim.conditions is not None and sim.material.masses()["mass_body_kg"] > 40e3


def test_steps_near_the_seats_stops_are_left_to_the_scene():
    """The seat driven into its travel stop: near it the scene steps (a constraint would
    run the solver, whose arithmetic over the scene's sparse Jacobian is not the twin's),
    and the episode stays the scene's."""
    runs = []
    for use_twin in (False, True):
        env = gym.make(hislo_env.ENV_ID, **ONE_PASS)
        sim = env.unwrapped.sim
        sim.use_twin = use_twin
        obs, _ = env.reset(seed=4)
        seat = sim.model.joint("seat_z")
        sim.data.qpos[sim.model.jnt_qposadr[seat.id]] = 0.045
        sim.data.qvel[sim.model.jnt_dofadr[seat.id]] = 0.8  # into the +0.05 m stop
        trace = [obs]
        for _ in range(3):
            obs, r, *_ = env.step(np.array([-1.0, 1.0], dtype=np.float32))  # door shut: nothing lands
            trace += [obs, np.array([r])]
        runs.append((trace, sim.twin.guarded, sim.twin.steps))
    (a, _, _), (b, guarded, steps) = runs
    assert guarded >= 1 and steps > 0
    assert _identical(a, b)


def test_the_guard_and_the_twin_refuse_a_constraint():
    env = gym.make(hislo_env.ENV_ID, **ONE_PASS)
    sim = env.unwrapped.sim
    env.reset(seed=0)
    d, twin = sim.data, sim.twin
    assert twin.can_step(d, False) and not twin.can_step(d, True)  # at rest; a lump in the physics
    seat = sim.model.joint("seat_z")
    qadr, dadr = sim.model.jnt_qposadr[seat.id], sim.model.jnt_dofadr[seat.id]
    d.qpos[qadr] = 0.05 - 0.5 * GUARD_M  # within the guard band of the stop
    assert not twin.can_step(d, False) and twin.guarded == 1
    d.qpos[qadr], d.qvel[dadr] = 0.05 - 2.0 * GUARD_M, 10.0  # clear of it, but moving fast towards it
    assert not twin.can_step(d, False)
    d.qpos[qadr], d.qvel[dadr] = 0.06, 0.0  # beyond the stop: stepped regardless, the twin refuses
    twin.enter(d)
    with pytest.warns(RuntimeWarning, match="constraint"):
        twin.step()
    assert twin.constrained == 1


def test_run_time_writes_to_the_truck_are_the_ones_the_twin_copies():
    """After an episode (a payload written many times), every array of the truck's bodies,
    joints, dofs and tendons that differs from the compiled model is in TRUCK_CONSTANTS:
    a new run-time write to the truck would otherwise be missed by the twin."""
    _, _, sim = _episode(True, "impulse", 1, ONE_PASS)
    m, t, compiled = sim.model, sim.twin.model, sim.scene.runtime.compiled
    changed = set()
    for name, arr in numeric_arrays(m):
        for n_scene, n_twin in ((m.nbody, t.nbody), (m.nv, t.nv), (m.njnt, t.njnt), (m.ntendon, t.ntendon)):
            if n_scene and arr.shape[0] == n_scene:
                if not np.array_equal(arr[:n_twin], compiled[name][:n_twin]):
                    changed.add(name)
                break
    assert "body_mass" in changed  # the payload was written
    assert changed <= set(TRUCK_CONSTANTS), sorted(changed - set(TRUCK_CONSTANTS))


def test_the_twin_is_the_scenes_truck():
    env = gym.make(hislo_env.ENV_ID, **ONE_PASS)
    sim = env.unwrapped.sim
    m, t = sim.model, sim.twin.model
    assert (t.nq, t.nv, t.nsensordata) == (sim.truck.model.nq, sim.truck.model.nv, m.nsensordata)
    assert t.opt.timestep == m.opt.timestep and t.opt.integrator == m.opt.integrator
    for i in range(t.nbody):
        assert mujoco.mj_id2name(t, mujoco.mjtObj.mjOBJ_BODY, i) == mujoco.mj_id2name(
            m, mujoco.mjtObj.mjOBJ_BODY, i
        )
    assert np.array_equal(m.geom_bodyid[sim.twin.geoms], t.geom_bodyid)
    assert np.array_equal(m.geom_friction[sim.twin.geoms], t.geom_friction)


@pytest.mark.parametrize(("policy", "seed", "config"), [("impulse", 1, None), ("random", 5, ONE_PASS)])
def test_trees_of_collidable_geoms_only_give_the_same_episodes(monkeypatch, policy, seed, config):
    """The collision trees kept around the collidable geoms only (the pile's empty columns
    left out, `RuntimeModel._refit_tree`) give, bit for bit, the episodes of trees around
    every geom as `mj_setConst` makes them: the midphase skips only what no contact comes
    from. And the skipping is there: at reset, with the pile empty, most of the dump body's
    tree is parked."""
    from hislo_env.model import runtime

    pruned, _, sim = _episode(True, policy, seed, config)
    m, body = sim.model, sim.scene.body_id
    adr, num = int(m.body_bvhadr[body]), int(m.body_bvhnum[body])
    sim.reset(np.random.default_rng(0))
    parked = np.all(m.bvh_aabb[adr : adr + num, :3] == runtime.PARKED_NODE_M, axis=1)
    assert parked.sum() > num / 2
    monkeypatch.setattr(runtime, "COLLIDABLE_TREES", False)
    full, _, sim = _episode(True, policy, seed, config)
    sim.reset(np.random.default_rng(0))
    m = sim.model
    assert not np.any(np.all(m.bvh_aabb[adr : adr + num, :3] == runtime.PARKED_NODE_M, axis=1))
    assert _identical(pruned, full)
