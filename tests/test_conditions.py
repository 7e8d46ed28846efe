"""Domain randomisation (hislo_env.config.conditions): the default env is untouched, the
draws are seeded and inside their ranges, explicit conditions reach the physics (masses,
stiffnesses, the initial payload's static pose against first principles, the ledger),
and bad input is refused naming the field and the value."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import hislo_env  # noqa: F401  (registers the envs)
from hislo_env.config import conditions as cl
from hislo_env.config import loader
from hislo_env.config.loader import ConfigError
from hislo_env.evaluation.physics_checks import setconst_difference

G = 9.81
STRUTS = ("rear_strut", "front_left_strut", "front_right_strut")


@pytest.fixture(scope="module")
def spec():
    return cl.randomization_spec("default")


@pytest.fixture(scope="module")
def env():
    e = gym.make("hislo/GentleDump-v2", config={"n_passes": 1})
    yield e
    e.close()


def _play(env, seed, n, options=None, action=(0.6, 0.2)):
    obs, info = env.reset(seed=seed, options=options)
    out = [obs]
    for _ in range(n):
        obs, r, te, tr, info = env.step(np.array(action))
        out += [obs, np.array([r])]
    return np.concatenate(out), info


def test_default_env_has_no_conditions(env):
    obs, info = env.reset(seed=0)
    assert env.unwrapped.conditions is None
    assert not [k for k in info if k.startswith("condition_") or k == "mass_initial_kg"]


def test_nominal_conditions_give_the_default_episode(env):
    """Explicit conditions equal to the configured values recompile the same scene: the
    episode is the default one bit for bit (only the info gains the condition entries)."""
    default, _ = _play(env, 5, 12)
    nominal = cl.resolve(cl.Conditions(), env.unwrapped.cfg)
    again, info = _play(env, 5, 12, options={"conditions": nominal.model_dump()})
    assert env.unwrapped.sim is not env.unwrapped._base_sim
    assert np.array_equal(default, again)
    assert info["mass_initial_kg"] == 0.0


def test_same_seed_same_conditions_and_episode(spec):
    runs = []
    for _ in range(2):
        e = gym.make("hislo/GentleDump-v2", config={"n_passes": 1}, randomize="default")
        obs, info = e.reset(seed=7)
        conds = {k: v for k, v in info.items() if k.startswith("condition_")}
        trace, _ = _play(e, 7, 10)
        runs.append((conds, trace))
        e.close()
    assert runs[0][0] == runs[1][0] and len(runs[0][0]) == len(cl.NAMES) + 1
    assert np.array_equal(runs[0][1], runs[1][1])


def test_draws_cover_their_ranges(spec):
    draws = [cl.draw(spec, np.random.default_rng(s)) for s in range(300)]
    for name in cl.NAMES:
        rng = getattr(spec, name)
        values = [getattr(d, name) for d in draws]
        if name == "ground":
            assert set(values) == set(rng.choices)
            continue
        lo, hi = rng.low, rng.high
        assert all(lo <= v <= hi for v in values), name
        # uniform over the range: 300 draws reach within 3 % of both ends
        assert min(values) < lo + 0.03 * (hi - lo) and max(values) > hi - 0.03 * (hi - lo), name


def test_env_draws_differ_between_seeds_and_stay_in_range(spec):
    e = gym.make("hislo/GentleDump-v2", randomize=spec)
    seen = []
    for seed in range(4):
        _, info = e.reset(seed=seed)
        seen.append(info["condition_initial_payload_kg"])
        for name in cl.NAMES:
            r = getattr(spec, name)
            v = info[f"condition_{name}"]
            assert v in r.choices if name == "ground" else r.low <= v <= r.high
        assert info["mass_body_kg"] == pytest.approx(info["condition_initial_payload_kg"], rel=1e-12)
    e.close()
    assert len(set(seen)) == 4


def _truck_joint(sim, name):
    m = sim.truck.model
    j = m.joint(name).id
    return float(m.jnt_stiffness[j]), int(m.jnt_qposadr[j])


def test_explicit_conditions_reach_the_model(env):
    cond = {
        "particle_density_kg_per_m3": 2300.0,
        "bulk_density_kg_per_m3": 1900.0,
        "median_diameter_m": 1.0,
        "initial_payload_kg": 40e3,
        "ground": "soft",
        "suspension_stiffness_scale": 0.9,
        "tire_stiffness_scale": 1.1,
        "seat_stiffness_n_per_m": 8000.0,
    }
    _, info = env.reset(seed=1, options={"conditions": cond})
    sim = env.unwrapped.sim
    base = env.unwrapped._base_sim
    assert sim.material_cfg.particle_density_kg_per_m3 == 2300.0
    assert sim.sizer.material.median_diameter_m == 1.0
    assert sim.truck.setup.ground.name == loader.load("ground", "soft").name
    for name in STRUTS:
        assert _truck_joint(sim, name)[0] == pytest.approx(0.9 * _truck_joint(base, name)[0], rel=1e-12)
    assert _truck_joint(sim, "seat_z")[0] == 8000.0
    m = sim.model
    payload = sim.scene.runtime.payload_body
    assert m.body_mass[payload] == 40e3
    # the truck's tree weighs the empty truck (compiled alone, with the soft ground's soil) plus the payload
    empty = sim.truck.model.body_mass.sum()
    assert m.body_mass[m.body_treeid == 0].sum() == pytest.approx(empty + 40e3, rel=1e-12)
    assert m.body_subtreemass[0] == pytest.approx(m.body_mass.sum(), rel=1e-12)
    # the pile holds the payload's bulk volume
    volume = sim.pile.heights_m.sum() * sim.pile.grid.cell_area_m2
    assert volume * 1900.0 == pytest.approx(40e3, rel=1e-12)
    assert info["mass_body_kg"] == info["mass_initial_kg"] == 40e3
    assert info["mass_total_kg"] == pytest.approx(info["mass_dug_kg"] + 40e3, rel=1e-15)
    # every run-time write (payload, pile) as mj_setConst would derive it
    worst, where = setconst_difference(m)
    assert worst < 1e-12, where


def _static(env, payload_kg, **extra):
    env.reset(seed=2, options={"conditions": {"initial_payload_kg": payload_kg, **extra}})
    sim = env.unwrapped.sim
    q = sim.data.qpos
    return sim, {name: float(q[_truck_joint(sim, name)[1]]) for name in STRUTS}


@pytest.mark.parametrize("scale", [1.0, 0.85])
def test_initial_payload_static_pose_first_principles(env, scale):
    """The struts carry the payload's weight: sum k dq = m g (the strut forces' change
    between the empty and the loaded static pose), so softer struts compress in inverse
    proportion; the truck starts at rest (a step with the door shut moves nothing)."""
    payload = 50e3
    sim0, empty = _static(env, 0.0, suspension_stiffness_scale=scale)
    sim, loaded = _static(env, payload, suspension_stiffness_scale=scale)
    force = sum(_truck_joint(sim, n)[0] * (loaded[n] - empty[n]) for n in STRUTS)
    assert force == pytest.approx(payload * -sim.model.opt.gravity[2], rel=2e-3)
    floor = sim.data.site("body_floor_center").xpos[2]
    assert floor < sim.floor_z_m - 0.01  # lower than the empty truck's design floor
    if scale != 1.0:
        _, loaded1 = _static(env, payload)
        _, empty1 = _static(env, 0.0)
        ratio = sum(loaded[n] - empty[n] for n in STRUTS) / sum(loaded1[n] - empty1[n] for n in STRUTS)
        assert ratio == pytest.approx(1.0 / scale, rel=2e-2)
    _static(env, payload, suspension_stiffness_scale=scale)
    _, _, _, _, info = env.step(np.array([-1.0, 1.0]))  # rate 0: nothing leaves the door
    truck_nv = env.unwrapped.sim.truck.model.nv
    assert np.max(np.abs(env.unwrapped.sim.data.qvel[:truck_nv])) < 1e-4
    assert info["seat_vdv"][-1] < 1e-3


def test_mass_ledger_with_initial_payload():
    e = gym.make("hislo/GentleDump-v2", config={"n_passes": 1})
    obs, info = e.reset(seed=3, options={"conditions": {"initial_payload_kg": 30e3}})
    done = False
    while not done:
        obs, r, te, tr, info = e.step(np.array([1.0, 1.0]))
        parts = sum(
            info[k] for k in ("mass_dipper_kg", "mass_airborne_kg", "mass_body_kg", "mass_spilled_kg")
        )
        assert parts == pytest.approx(info["mass_dug_kg"] + info["mass_initial_kg"], rel=1e-9)
        done = te or tr
    assert info["mass_body_kg"] + info["mass_spilled_kg"] == pytest.approx(130e3, rel=1e-9)
    e.close()


@pytest.mark.parametrize(
    "spec, words",
    [
        (
            {"particle_density_kg_per_m3": {"low": 2100.0, "high": 2000.0}},
            ["particle_density_kg_per_m3", "2100"],
        ),
        (
            {"particle_density_kg_per_m3": {"low": 100.0, "high": 2000.0}},
            ["particle_density_kg_per_m3", "100.0"],
        ),
        ({"lump_colour": {"low": 0.0, "high": 1.0}}, ["lump_colour", "unknown"]),
        ({"ground": {"choices": ["mud"]}}, ["ground", "mud"]),
        ({"seat_stiffness_n_per_m": {"low": -1.0, "high": 1.0}}, ["seat_stiffness_n_per_m", "-1.0"]),
    ],
)
def test_bad_spec_is_named(spec, words):
    with pytest.raises(ConfigError) as exc:
        gym.make("hislo/GentleDump-v2", randomize=spec)
    assert all(w in str(exc.value) for w in words), str(exc.value)


@pytest.mark.parametrize(
    "cond, words",
    [
        ({"particle_density_kg_per_m3": 9000.0}, ["particle_density_kg_per_m3", "9000"]),
        ({"bulk_density_kg_per_m3": 2200.0}, ["bulk_density_kg_per_m3", "2200"]),
        ({"payload_kg": 1.0}, ["payload_kg", "unknown"]),
        ({"initial_payload_kg": 170e3}, ["initial_payload_kg", "170000", "rated payload"]),
        ({"ground": "marsh"}, ["ground", "marsh"]),
        ({"median_diameter_m": 2.0}, ["median_diameter_m", "2.0"]),
        ({"suspension_stiffness_scale": 10.0}, ["suspension_stiffness_scale", "10.0"]),
    ],
)
def test_bad_conditions_are_named(env, cond, words):
    with pytest.raises(ConfigError) as exc:
        env.reset(seed=0, options={"conditions": cond})
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_shipped_files_load_with_sources():
    spec, sources = loader.load_with_sources("randomize", "default")
    assert set(sources) == set(cl.NAMES)
    sets = cl.condition_sets("heldout")
    assert "soft_dense_50t" in sets
    env_cfg = loader.env_config(None)
    for cond in sets.values():
        cl.resolve(cond, env_cfg)  # every held-out set is valid for the default env


def test_scene_cache_is_bounded(env):
    for k in range(env.unwrapped.SCENE_CACHE + 2):
        env.reset(seed=0, options={"conditions": {"seat_damping_ns_per_m": 600.0 + k}})
    assert len(env.unwrapped._sims) == env.unwrapped.SCENE_CACHE
    assert mujoco.mj_name2id(env.unwrapped.sim.model, mujoco.mjtObj.mjOBJ_BODY, "payload") >= 0


# ---------------------------------------------------------------------- fast tier
FAST_SPEC = {
    "particle_density_kg_per_m3": {"low": 2000.0, "high": 2100.0},
    "bulk_density_kg_per_m3": {"low": 1600.0, "high": 1800.0},
    "median_diameter_m": {"low": 0.75, "high": 1.05},
    "initial_payload_kg": {"low": 0.0, "high": 50000.0},
}


def _fast_episode(env, seed, options=None):
    obs, info = env.reset(seed=seed, options=options)
    trace, infos = [obs], [info]
    done = False
    while not done:
        obs, r, te, tr, info = env.step(np.array([1.0, 1.0]))
        trace += [obs, np.array([r])]
        infos.append(info)
        done = te or tr
    return np.concatenate(trace), infos


def test_fast_tier_randomises_material_and_initial_payload():
    e = gym.make("hislo/GentleDumpFast-v2", randomize=FAST_SPEC)
    a, infos = _fast_episode(e, 11)
    b, _ = _fast_episode(e, 11)
    assert np.array_equal(a, b)
    first = infos[0]
    for name, r in FAST_SPEC.items():
        assert r["low"] <= first[f"condition_{name}"] <= r["high"]
    payload = first["condition_initial_payload_kg"]
    assert first["mass_body_kg"] == first["mass_initial_kg"] == payload
    sim = e.unwrapped.sim.batch
    for info in infos:
        parts = sum(
            info[k] for k in ("mass_dipper_kg", "mass_airborne_kg", "mass_body_kg", "mass_spilled_kg")
        )
        assert parts == pytest.approx(info["mass_dug_kg"] + info["mass_initial_kg"], rel=1e-9)
    # at rest in its static pose: the seat sits lower than with an empty body
    e.reset(seed=0, options={"conditions": {"initial_payload_kg": 50e3, "bulk_density_kg_per_m3": 1650.0}})
    assert sim.heap_m3[0] == pytest.approx(50e3 / 1650.0, rel=1e-12)
    loaded = float(sim.stroke_m[0])
    e.reset(seed=0, options={"conditions": {"initial_payload_kg": 0.0}})
    assert loaded != float(sim.stroke_m[0])
    e.close()


def test_fast_batch_env_k_plays_single_env_seed_plus_k():
    from hislo_env.envs.gentle_dump_fast import GentleDumpFastVectorEnv

    vec = GentleDumpFastVectorEnv(3, randomize=FAST_SPEC)
    _, vinfo = vec.reset(seed=20)
    single = gym.make("hislo/GentleDumpFast-v2", randomize=FAST_SPEC)
    for k in range(3):
        _, info = single.reset(seed=20 + k)
        for name in FAST_SPEC:
            assert vinfo[f"condition_{name}"][k] == info[f"condition_{name}"]
        assert vinfo["mass_body_kg"][k] == info["mass_body_kg"]


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"randomize": "default"}, ["ground", "suspension_stiffness_scale", "linearised"]),
        ({"randomize": {"tire_stiffness_scale": {"low": 0.9, "high": 1.1}}}, ["tire_stiffness_scale"]),
    ],
)
def test_fast_tier_refuses_what_it_cannot_randomise(kwargs, words):
    with pytest.raises(ConfigError) as exc:
        gym.make("hislo/GentleDumpFast-v2", **kwargs)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_fast_tier_refuses_explicit_truck_conditions():
    e = gym.make("hislo/GentleDumpFast-v2")
    with pytest.raises(ConfigError, match="ground"):
        e.reset(seed=0, options={"conditions": {"ground": "soft"}})
    e.close()


def test_randomised_env_passes_gymnasium_checker_and_pickles():
    import pickle

    from gymnasium.utils.env_checker import check_env

    e = gym.make("hislo/GentleDump-v2", config={"n_passes": 1}, randomize="default")
    check_env(e.unwrapped, skip_render_check=True)
    copy = pickle.loads(pickle.dumps(e.unwrapped))
    a, info_a = e.unwrapped.reset(seed=5)
    b, info_b = copy.reset(seed=5)
    assert np.array_equal(a, b) and info_a["condition_ground"] == info_b["condition_ground"]
    e.close()
