"""The fast tier (hislo/GentleDumpFast-v2): its linear truck against MuJoCo's, its parts
against their exact counterparts, and its contract against GentleDump-v2's."""

from __future__ import annotations

import json

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import hislo_env
from hislo_env.config import loader
from hislo_env.envs.contract import OBSERVATION_NAMES
from hislo_env.evaluation import fidelity
from hislo_env.iso2631.streaming import BatchSpineDose, BatchWeighting, StreamingSpineDose, StreamingWeighting
from hislo_env.model import linear_truck as lt
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.simulation import fast as fast_sim


@pytest.fixture(scope="module")
def truck_and_lin():
    cfg = loader.env_config()
    truck = TruckModel(TruckSetup.default(cfg.truck, cfg.ground, cfg.operator, cfg.simulation))
    mat = loader.load("material", cfg.material)
    lin = lt.build(
        truck, np.array([0.0, 2000.0, 100e3, 102e3]), mat.bulk_density_kg_per_m3, mat.angle_of_repose_deg
    )
    return truck, lin, mat


def test_linear_truck_reproduces_mujoco_under_a_body_force(truck_and_lin):
    """A 200 kN, 20 ms push and pitching moment on the body of the 100 t truck: every
    site's acceleration from the discrete linear model matches MuJoCo's RK4 steps."""
    truck, lin, mat = truck_and_lin
    k = 2
    truck.set_payload(lt.heap_part(100e3, truck, mat.bulk_density_kg_per_m3, mat.angle_of_repose_deg))
    try:
        m = truck.model
        d = mujoco.MjData(m)
        d.qpos[:] = truck.static_pose()
        mujoco.mj_forward(m, d)
        sites = np.array([m.site(s).id for s in lt.SENSOR_SITES])
        seat = int(m.jnt_qposadr[m.joint(truck.names.seat_joint).id])
        x = np.zeros(lin.nx)
        ref, got = [], []
        for i in range(1500):
            w = np.zeros(6)
            if i < 10:
                w[2], w[4] = -2e5, 3e5
            d.xfrc_applied[truck.body_id] = w
            mujoco.mj_step(m, d)
            ref.append(lt._outputs(m, d, sites, seat)[:18])
            got.append((lin.C[k] @ x + lin.D[k] @ w)[:18])
            x = lin.A[k] @ x + lin.B[k] @ w
    finally:
        truck.set_payload(None)
    ref, got = np.array(ref), np.array(got)
    rms = np.sqrt(np.mean(ref**2, axis=0))
    err = np.sqrt(np.mean((ref - got) ** 2, axis=0))
    assert np.all(err <= 5e-3 * rms), err / rms


def test_payload_grid_step_moves_frequencies_little(truck_and_lin):
    """Between grid payloads 2 t apart the ten lowest natural frequencies move by < 1 %
    (the nearest grid point, which the fast tier uses, is then within 0.5 %)."""
    _, lin, _ = truck_and_lin

    def freqs(A):
        lam = np.log(np.linalg.eigvals(A).astype(complex)) / lin.timestep_s
        return np.sort(np.abs(lam[lam.imag > 1e-6]))[:10]

    for a, b in ((0, 1), (2, 3)):
        assert np.max(np.abs(freqs(lin.A[b]) / freqs(lin.A[a]) - 1)) < 1e-2


def test_static_pose_sinks_with_payload(truck_and_lin):
    _, lin, _ = truck_and_lin
    z = lin.q_static[:, 2]  # chassis z
    assert z[0] == pytest.approx(0.0, abs=1e-9) and np.all(np.diff(z) < 0)


def test_batch_weighting_equals_streaming():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((2000, 4, 3))
    b, bs = BatchWeighting(500.0, 4), BatchSpineDose(500.0, 4)
    one = [StreamingWeighting(500.0) for _ in range(4)]
    sp = [StreamingSpineDose(500.0) for _ in range(4)]
    for a, e in ((0, 1), (1, 50), (50, 51), (51, 800), (800, 2000)):
        b.process(x[a:e])
        bs.process(x[a:e, :, 2])
        for k in range(4):
            one[k].process(x[a:e, k])
            sp[k].process(x[a:e, k, 2])
    np.testing.assert_allclose(b.vdv, [s.vdv for s in one], rtol=1e-12)
    np.testing.assert_allclose(b.aw_total, [s.aw_total for s in one], rtol=1e-12)
    np.testing.assert_allclose(bs.dose_mps2, [s.dose_mps2 for s in sp], rtol=1e-12)


def test_compiled_spine_scan_equals_its_numpy_reference():
    """`_kernels.spine_accumulate` (numba) and `BatchSpineDose.accumulate_numpy` agree on
    chunks of every length (empty and one sample included), strided or not, over subsets of
    the records, with excursions left open across chunks."""
    from hislo_env.iso2631 import _kernels

    if _kernels.spine_accumulate is None:
        pytest.skip("numba is not installed (the numpy form is then the only one)")
    rng = np.random.default_rng(11)
    compiled, reference = BatchSpineDose(500.0, 30), BatchSpineDose(500.0, 30)
    for i in range(600):
        n = int(rng.integers(0, 40))
        records = rng.choice(30, size=int(rng.integers(1, 30)), replace=False)
        x = rng.standard_normal((n, records.size)) + rng.uniform(-1.0, 1.0)
        if i % 2:
            x = np.asfortranarray(x)
        compiled.accumulate(x, records=records)
        reference.accumulate_numpy(x, records=records)
    np.testing.assert_allclose(compiled._closed, reference._closed, rtol=1e-9, atol=0)
    np.testing.assert_allclose(compiled._open, reference._open, rtol=1e-9, atol=0)
    np.testing.assert_allclose(compiled.dose_mps2, reference.dose_mps2, rtol=1e-9, atol=0)


def test_ring_down_equals_stepping(monkeypatch):
    """The closed-form free vibration between passes (and the period's closed form) equals
    stepping the modal recursion sample by sample."""
    env = gym.make(hislo_env.FAST_ENV_ID, n_passes=2)
    a = fidelity.summary(env, "impulse", 5)

    def stepped(self, k, until_s, limit_s, block=500):
        idx = np.array([k])
        while True:
            if not np.isinf(until_s) and self.time_s[k] >= until_s - 1e-9:
                return
            if np.isinf(until_s):
                w = self.recent.shape[1]
                settled = (
                    self.recent_count[k] >= w
                    and np.sqrt(self.recent[k].mean()) < self.cfg.settled_seat_rms_mps2
                )
                if settled or self.time_s[k] >= limit_s - 1e-9:
                    return
            self._advance(idx, None)

    monkeypatch.setattr(fast_sim.FastLoadingSim, "_ring_down", stepped)
    b = fidelity.summary(env, "impulse", 5)
    # The closed form stops sampling a wait once the rest could add < 1e-6 to the sums of
    # fourth powers (fast_sim.SKIP_TOLERANCE): VDV within 2.5e-7; the energy is exact.
    for key in ("seat_vdv_total", "seat_aw_z_mps2", "return", "loading_time_s"):
        assert b[key] == pytest.approx(a[key], rel=1e-6), key
    assert b["seat_aw_z_mps2"] == pytest.approx(a["seat_aw_z_mps2"], rel=1e-10)
    assert b["steps"] == a["steps"]


@pytest.mark.parametrize(
    "env_id, kwargs",
    [
        (hislo_env.ENV_ID, {}),
        (hislo_env.FAST_ENV_ID, {}),
        (hislo_env.FAST_ENV_ID, {"fast": "slope"}),
        (hislo_env.FAST_ENV_ID, {"fast": "placement"}),
        (hislo_env.FAST_ENV_ID, {"fast": "slope_placement"}),
    ],
)
def test_both_tiers_share_the_contract(env_id, kwargs):
    full = gym.make(hislo_env.ENV_ID)
    env = gym.make(env_id, **kwargs)
    assert env.observation_space == full.observation_space
    assert env.action_space == full.action_space
    obs, info0 = env.reset(seed=3)
    _, info_full = full.reset(seed=3)
    assert set(info0) == set(info_full)
    assert obs.shape == (len(OBSERVATION_NAMES),)
    exposure = 0.0
    done = False
    while not done:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert r == pytest.approx(
            info["reward_exposure"] + info["reward_time"] + info["reward_spill"], abs=1e-12
        )
        parts = (
            info["mass_dipper_kg"] + info["mass_airborne_kg"] + info["mass_body_kg"] + info["mass_spilled_kg"]
        )
        assert parts == pytest.approx(info["mass_dug_kg"], rel=1e-9)
        assert set(info) == set(info_full)
        exposure += info["reward_exposure"]
        done = term or trunc
    assert term
    assert info["mass_dug_kg"] == pytest.approx(2 * 100e3, rel=1e-12)
    assert -exposure == pytest.approx(info["seat_vdv"][3], rel=1e-9)  # exposure return = -VDV


@pytest.mark.parametrize("fast", [None, "slope", "placement", "slope_placement"])
def test_fast_tier_is_deterministic_and_batch_equals_single(fast):
    env = gym.make(hislo_env.FAST_ENV_ID, **({"fast": fast} if fast else {}))
    specs = ["impulse", "random", "lower-then-release:height_m=2.0,rate_fraction=0.5"]
    single = [fidelity.summary(env, s, 11) for s in specs]
    again = [fidelity.summary(env, s, 11) for s in specs]
    batch = fidelity.run_fast_batch(specs, [11], fast=fast)
    for a, b, c in zip(single, again, batch, strict=True):
        for key in ("seat_vdv_total", "bed_force_peak_n", "return", "spilled_kg", "steps"):
            assert a[key] == b[key] == pytest.approx(c[key], rel=1e-12), key


def test_vector_env_through_make_vec():
    venv = gym.make_vec(hislo_env.FAST_ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    single = gym.make(hislo_env.FAST_ENV_ID)
    obs, info = venv.reset(seed=20)
    o1, _ = single.reset(seed=21)
    np.testing.assert_array_equal(obs[1], o1)
    assert venv.observation_space.shape == (3, len(OBSERVATION_NAMES))
    a = np.tile(np.array([[1.0, 1.0]], dtype=np.float32), (3, 1))
    ended = np.zeros(3, dtype=bool)
    for _ in range(400):
        obs, r, term, trunc, info = venv.step(a)
        s_obs, s_r, s_term, s_trunc, _ = single.step(a[1]) if not ended[1] else (None, None, None, None, None)
        if not ended[1]:
            np.testing.assert_allclose(obs[1], s_obs, rtol=1e-6)
            assert r[1] == pytest.approx(s_r, rel=1e-9, abs=1e-12)
        ended |= term | trunc
        if ended.all():
            break
    assert ended.all()
    obs, r, term, trunc, info = venv.step(a)  # next-step autoreset
    assert np.all(r == 0.0) and not term.any()
    assert np.all(info["time_s"] == 0.0)


def test_fast_tier_refuses_bad_input():
    env = gym.make(hislo_env.FAST_ENV_ID)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="unknown fast-tier parameter"):
        gym.make(hislo_env.FAST_ENV_ID, fast={"steel_tau": 0.1})
    with pytest.raises(ValueError, match="render_mode"):
        gym.make(hislo_env.FAST_ENV_ID, render_mode="rgb_array")


def test_period_closed_form_equals_the_recursion():
    """One control period in closed form (`_period`) equals the modal recursion
    y_s = Re(C z_s) + D w_s, z_s+1 = lambda z_s + B w_s, step by step."""
    env = gym.make(hislo_env.FAST_ENV_ID)
    sim = env.unwrapped.sim.batch
    rng = np.random.default_rng(0)
    key = 40
    n = sim.z.shape[1]
    z0 = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    z0 = sim.modal.Vinv[key] @ (sim.modal.V[key] @ z0).real  # a real physical state
    w = rng.standard_normal((sim.n_sub, 3)) * 1e5
    y, z_end = sim._period(key, z0[None], w.reshape(1, -1))
    y, z_end = y.reshape(sim.n_sub, -1), z_end[0]
    lam, bm, cmT, dT = sim.modal.lam[key], sim.modal.Bm[key], sim._CmT[key], sim._DT[key]
    z = z0.copy()
    for s in range(sim.n_sub):
        np.testing.assert_allclose(y[s], (z @ cmT).real + w[s] @ dT, rtol=1e-9, atol=1e-9 * np.abs(y).max())
        z = lam * z + bm @ w[s]
    np.testing.assert_allclose(z_end, z, rtol=1e-9, atol=1e-12 * np.abs(z).max())


def test_compiled_period_and_rebase_equal_their_numpy_references(monkeypatch):
    """`_kernels.period` and `_kernels.rebase` (numba) give what their array forms give
    (`FastLoadingSim._period` per basis, `_rebase_numpy`) to 1e-9 of the largest value, for
    envs in several bases, in and out of order, some staying in their basis and some not
    (and the period with some bases compiled, the others through `_period`)."""
    from hislo_env.simulation import _kernels

    if _kernels.period is None:
        pytest.skip("numba is not installed (the numpy forms are then the only ones)")
    sim = fast_sim.FastLoadingSim(loader.env_config(None, {}), loader.load("fast", "default"), 12)
    rng = np.random.default_rng(4)
    n, K = sim.z.shape[1], sim.modal.lam.shape[0]
    keys = np.array([40, 3, 40, 7, 7, 90, 3, 40, 12, 12, 0, K - 1])
    x = rng.standard_normal((keys.size, n))
    z0 = np.einsum("eij,ej->ei", sim.modal.Vinv[keys], x)  # real physical states
    w = rng.standard_normal((keys.size, sim.n_sub * 3)) * 1e5
    idx = np.array([5, 0, 11, 2, 7, 1, 3, 10, 4, 9, 8, 6])  # not in order

    def periods():
        sim.z[idx], sim.basis[idx] = z0, keys
        return sim._periods(idx, w), sim.z[idx].copy()

    y_compiled, z_compiled = periods()
    sim.PERIOD_BLAS_MIN = 2  # the bases with two envs or more through _period, the rest compiled
    y_mixed, z_mixed = periods()
    monkeypatch.setattr(_kernels, "period", None)
    y_numpy, z_numpy = periods()
    for y, z in ((y_compiled, z_compiled), (y_mixed, z_mixed)):
        np.testing.assert_allclose(y, y_numpy, rtol=0, atol=1e-9 * np.abs(y_numpy).max())
        np.testing.assert_allclose(z, z_numpy, rtol=0, atol=1e-9 * np.abs(z_numpy).max())

    new = np.where(np.arange(keys.size) % 3 == 0, np.minimum(keys + 1, K - 1), keys)
    dq = rng.standard_normal((keys.size, sim.modal.lin.nv)) * 1e-3
    sim.z[idx] = z0
    sim._rebase_numpy(idx, keys, new, dq)
    z_numpy = sim.z[idx].copy()
    sim.z[idx], sim.basis[idx] = z0, keys
    monkeypatch.undo()
    # the compiled branch of _rebase, with the same change of basis and static pose
    sim._transposed_bases(np.union1d(keys, new))
    _kernels.rebase(sim.z, idx, keys, new, dq, *sim._VT, *sim._VinvT, sim._VinvT_q)
    np.testing.assert_allclose(sim.z[idx], z_numpy, rtol=0, atol=1e-9 * np.abs(z_numpy).max())


def test_compiled_landing_and_bed_forces_equal_their_numpy_references(monkeypatch):
    """`_kernels.land` and `_kernels.bed_forces` (numba) give what `_land_numpy` and
    `_bed_forces_numpy` give (the same lumps, and the forces and switched-off pulses to 1e-9
    of the largest), step after step of envs dumping at different rates, with lumps in flight,
    landing, in contact and at rest, the envs out of order."""
    from hislo_env.simulation import _kernels

    if _kernels.land is None:
        pytest.skip("numba is not installed (the numpy forms are then the only ones)")
    sim = fast_sim.FastLoadingSim(loader.env_config(None, {}), loader.load("fast", "default"), 6)
    idx = np.array([4, 0, 5, 2, 3])
    rates = np.array([1.0, 0.2, 0.6, 0.9, 0.4]) * sim.shovel.max_release_rate_kg_per_s
    seen = {"lumps": 0, "pulses": 0}
    for _ in range(25):
        got, ref = sim._land(idx), sim._land_numpy(idx)
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)
        rows, slots, t_land, v, h = ref
        env = idx[rows]
        args = (
            idx,
            sim.time_s[idx],
            rows,
            t_land,
            sim.f_m[env, slots],
            sim.f_x[env, slots],
            sim.f_y[env, slots],
        )
        p_on = sim.p_on.copy()
        fm = sim._bed_forces(*args)
        p_on_compiled, sim.p_on[:] = sim.p_on.copy(), p_on
        fm_numpy = sim._bed_forces_numpy(*args)
        np.testing.assert_array_equal(p_on_compiled, sim.p_on)
        np.testing.assert_allclose(fm, fm_numpy, rtol=0, atol=1e-9 * max(np.abs(fm_numpy).max(), 1.0))
        seen["lumps"] += rows.size
        seen["pulses"] += int(p_on[idx].sum())
        sim.step(idx, rates, np.full(idx.size, 3.0))
    assert seen["lumps"] > 20 and seen["pulses"] > 20
    monkeypatch.setattr(_kernels, "land", None)
    monkeypatch.setattr(_kernels, "bed_forces", None)
    sim.step(idx, rates, np.full(idx.size, 3.0))  # the numpy forms in a step


_OUTPUT_STATE = (
    "last_w_rms", "last_seat_rms", "last_cab_rms", "last_seat_acc", "last_bed_n", "last_peak_n",
    "stroke_m", "recent", "recent_count",
)  # fmt: skip


def test_compiled_outputs_equal_their_numpy_reference(monkeypatch):
    """`_kernels.outputs` (numba) makes a control period's read-outs as `_outputs_numpy`
    does (to 1e-12 of each read-out's largest value; the counts and last values exactly),
    for envs out of order with random outputs and forces, the recent window shifted twice."""
    from hislo_env.simulation import _kernels

    if _kernels.outputs is None:
        pytest.skip("numba is not installed (the numpy forms are then the only ones)")
    sim = fast_sim.FastLoadingSim(loader.env_config(None, {}), loader.load("fast", "default"), 7)
    rng = np.random.default_rng(11)
    idx = np.array([6, 0, 3, 5, 1])
    sim.stroke_static_m[:] = rng.uniform(-0.1, 0.1, 7)
    sim.recent[:] = rng.uniform(0.0, 1.0, sim.recent.shape)
    start = {f: getattr(sim, f).copy() for f in _OUTPUT_STATE}
    # the same inputs through both forms
    shape = (idx.size, sim.n_sub)
    inputs = [(rng.standard_normal((*shape, sim.out_idx.size)), rng.uniform(0, 1e6, shape)) for _ in range(2)]
    out = {}
    for form in ("compiled", "numpy"):
        for f, v in start.items():
            getattr(sim, f)[:] = v
        if form == "numpy":
            monkeypatch.setattr(_kernels, "outputs", None)
        Ys = []
        for Y, f_sensor in inputs:
            Y = Y.copy()
            sim._outputs(idx, Y, f_sensor)
            Ys.append(Y)
        out[form] = ({f: getattr(sim, f).copy() for f in _OUTPUT_STATE}, Ys)
    (a, ya), (b, yb) = out["compiled"], out["numpy"]
    for y1, y2 in zip(ya, yb, strict=True):
        np.testing.assert_array_equal(y1, y2)  # the stroke made absolute: one addition each
    for f in _OUTPUT_STATE:
        if f in ("recent_count", "last_seat_acc", "last_bed_n", "last_peak_n", "stroke_m"):
            np.testing.assert_array_equal(a[f], b[f], err_msg=f)
        else:
            np.testing.assert_allclose(a[f], b[f], rtol=0, atol=1e-12 * np.abs(b[f]).max(), err_msg=f)
        untouched = np.setdiff1d(np.arange(7), idx)
        np.testing.assert_array_equal(a[f][untouched], start[f][untouched], err_msg=f)
    assert not np.array_equal(a["recent"], start["recent"])


_LAUNCH_STATE = (
    "rate_kg_per_s", "height_m", "door_kg", "next_lump", "last_launch_s", "dipper_kg", "f_head",
    "f_on", "f_m", "f_r", "f_x", "f_y", "f_z0", "f_vz0", "f_t0", "f_u",
)  # fmt: skip


def test_compiled_plan_and_launch_equal_their_numpy_references(monkeypatch):
    """`_kernels.plan` and `_kernels.launch` (numba) leave the same floats as `_plan_numpy`
    and `_launch_numpy` (bit for bit, the door's mass summed as numpy sums; the launch
    speeds to an ulp, see below), control step
    after control step of envs out of order whose commands change (slewing rates, heights
    up and down, the door cut at the pass's mass), with lumps queueing at the door."""
    from hislo_env.simulation import _kernels

    if _kernels.launch is None:
        pytest.skip("numba is not installed (the numpy forms are then the only ones)")
    sim = fast_sim.FastLoadingSim(loader.env_config(None, {}), loader.load("fast", "default"), 6)
    idx = np.array([4, 0, 5, 2, 3])
    rng = np.random.default_rng(3)
    max_rate = sim.shovel.max_release_rate_kg_per_s
    launched = 0
    for step in range(60):
        rate = rng.uniform(0.0, 1.0, idx.size) * max_rate
        rate[step % idx.size] = max_rate
        height = rng.uniform(0.5, 6.0, idx.size)
        before = {f: getattr(sim, f).copy() for f in _LAUNCH_STATE}
        plan = sim._plan(idx, rate, height)
        sim._launch(idx, plan)
        got = {f: getattr(sim, f).copy() for f in _LAUNCH_STATE}
        for f in _LAUNCH_STATE:
            getattr(sim, f)[...] = before[f]
        plan_ref = sim._plan_numpy(idx, rate, height)
        for key in ("rate", "height", "speed"):
            np.testing.assert_array_equal(plan[key], plan_ref[key], err_msg=key)
        sim._launch_numpy(idx, plan_ref)
        for f in _LAUNCH_STATE:
            if f == "f_vz0":
                # the door's exit speed has a power (rate fraction^0.4), which numpy evaluates
                # with its own vector routines on some CPUs (AVX-512: 1 ulp from libm's pow)
                np.testing.assert_allclose(got[f], sim.f_vz0, rtol=1e-14, atol=0, err_msg=f)
            else:
                np.testing.assert_array_equal(got[f], getattr(sim, f), err_msg=f)
        launched += int((got["next_lump"] - before["next_lump"])[idx].sum())
        # on with the step itself (landings, the truck, the passes' ends)
        for f in _LAUNCH_STATE:
            getattr(sim, f)[...] = before[f]
        if np.any(sim.phase == fast_sim.DONE):
            break
        sim.step(idx, rate, height)
    assert launched > 200
    monkeypatch.setattr(_kernels, "plan", None)
    monkeypatch.setattr(_kernels, "launch", None)
    sim.step(idx, np.full(idx.size, max_rate), np.full(idx.size, 3.0))  # the numpy forms in a step


_LANDING_STATE = (
    "f_on", "p_on", "p_head", "p_t", "p_j", "p_tau", "p_x", "p_y", "spilled_kg", "body_kg", "heap_m3",
    "heap_moment", "torque_fix", "heap_centre", "z", "time_s", "phase",
)  # fmt: skip


def test_compiled_landings_ledger_equals_its_numpy_reference(monkeypatch):
    """`_kernels.start_pulses` and `_kernels.settle` (numba) leave what the numpy lines of
    `_advance` leave, bit for bit: two batches played with the same generators and
    commands, one with the kernels and one without, have the same pulses, ledger, heap and
    truck state after every step, with landings, spills (a spill fraction raised for the
    test) and envs out of order."""
    from hislo_env.simulation import _kernels

    if _kernels.settle is None:
        pytest.skip("numba is not installed (the numpy forms are then the only ones)")
    cfg = loader.env_config(None, {})
    fast = loader.load("fast", "default").model_copy(update={"spill_fraction": 0.1})
    a, b = (fast_sim.FastLoadingSim(cfg, fast, 6) for _ in range(2))
    idx = np.array([4, 0, 5, 2, 3])
    rng = np.random.default_rng(11)
    for _ in range(80):
        rate = rng.uniform(0.2, 1.0, idx.size) * a.shovel.max_release_rate_kg_per_s
        height = rng.uniform(1.0, 5.0, idx.size)
        if np.any(a.phase[idx] == fast_sim.DONE):
            break
        a.step(idx, rate, height)
        with monkeypatch.context() as m:
            m.setattr(_kernels, "start_pulses", None)
            m.setattr(_kernels, "settle", None)
            b.step(idx, rate, height)
        for f in _LANDING_STATE:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert a.spilled_kg[idx].min() > 0 and a.body_kg[idx].min() > 50_000


def _snapshot_of_batch(sim):
    """The one-env sim's `Snapshot` through `batch_snapshot` (the vector env's path)."""
    from hislo_env.envs.gentle_dump_fast import batch_snapshot
    from hislo_env.simulation.snapshot import Snapshot

    s = vars(batch_snapshot(sim.batch, sim._k))
    vectors = ("seat_weighted_rms_mps2", "seat_acc_mps2", "seat_aw_mps2", "seat_vdv")
    values = {
        f: (np.array(v[:, 0], dtype=float) if f in vectors else v) for f, v in s.items() if f != "masses_kg"
    }
    for f, v in values.items():
        if f not in vectors:
            values[f] = str(v[0]) if f == "phase" else (int(v[0]) if f == "pass_index" else float(v[0]))
    return Snapshot(masses_kg={k: float(x[0]) for k, x in s["masses_kg"].items()}, **values)


def test_single_env_snapshot_equals_the_batch_snapshot():
    """The one-env sim's scalar snapshot (the env's path) is the vector env's
    `batch_snapshot` of that env, field for field, at reset and every step of an episode."""
    env = gym.make(hislo_env.FAST_ENV_ID)
    env.reset(seed=7)
    sim = env.unwrapped.sim
    rng = np.random.default_rng(7)
    for _ in range(200):
        a, b = vars(sim.snapshot()), vars(_snapshot_of_batch(sim))
        assert a.keys() == b.keys()
        for f in a:
            if isinstance(a[f], np.ndarray):
                np.testing.assert_array_equal(a[f], b[f], err_msg=f)
            else:
                assert a[f] == b[f] and type(a[f]) is type(b[f]), (f, a[f], b[f])
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if terminated or truncated:
            break
    assert terminated


def test_fast_tier_matches_its_reference_episodes():
    """Every step's observation, reward and info value of three fixed-seed episodes equals
    the stored reference (tests/fast_reference.py, written before the speed work on the
    fast tier) to 1e-9 of each quantity's largest magnitude over the episode."""
    import fast_reference as ref

    stored = ref.load()
    for spec, seed in ref.EPISODES:
        diff = ref.differences(stored[ref.key_of(spec, seed)], ref.play(spec, seed))
        bad = {q: d for q, d in diff.items() if d > ref.RTOL}
        rewrite = "if the physics changed on purpose: python tests/fast_reference.py --write"
        assert not bad, f"{spec}, seed {seed}: {bad} ({rewrite})"


@pytest.mark.parametrize("n_values", [40, 5000])
def test_sum_rows_is_add_at(n_values):
    """The wrench's per-env sums (`fast._sum_rows`, np.add.at or a sparse product) are the
    floats of np.add.at, in both regimes."""
    rng = np.random.default_rng(1)
    rows = rng.integers(0, 300, n_values)
    values = rng.standard_normal((n_values, 50, 3)) * 10.0 ** rng.uniform(-6, 6, (n_values, 1, 1))
    expected = np.zeros((300, 50, 3))
    np.add.at(expected, rows, values)
    np.testing.assert_array_equal(fast_sim._sum_rows(rows, values, 300), expected)


def test_sb3_vec_env():
    from stable_baselines3.common.vec_env import VecMonitor

    from hislo_env.agents.fast_vec import FastVecEnv

    venv = FastVecEnv(3)
    venv.seed(30)
    obs = venv.reset()
    single = gym.make(hislo_env.FAST_ENV_ID)
    o1, _ = single.reset(seed=31)
    np.testing.assert_array_equal(obs[1], o1)
    actions = np.ones((3, 2), dtype=np.float32)
    for _ in range(300):
        venv.step_async(actions)
        obs, rewards, dones, infos = venv.step_wait()
        if dones.any():
            k = int(np.flatnonzero(dones)[0])
            assert "terminal_observation" in infos[k] and infos[k]["TimeLimit.truncated"] is False
            assert venv.observation_space.contains(obs[k])
            break
    else:
        pytest.fail("no episode ended in 300 steps")
    mon = VecMonitor(FastVecEnv(2))
    mon.reset()
    mon.step(np.zeros((2, 2), dtype=np.float32))


def test_oracle_schedule_contains_impulse_and_scores():
    """The oracle's schedule family holds impulse exactly (same episode on the fast tier),
    its search is never worse than its starting points, and the normalised score is 0 at
    impulse and 100 at the oracle."""
    from hislo_env.evaluation import oracle

    n = 2
    imp = fidelity.run_fast_batch(["impulse"], [7])[0]
    sched = fidelity.run_actors_fast([oracle.Schedule(oracle.impulse_u(n), n)], [7])[0]
    assert sched["return"] == pytest.approx(imp["return"], rel=1e-12)
    res = oracle.search(7, n, generations=2, popsize=4)
    assert res["fast"]["return"] >= imp["return"]
    s = oracle.normalised_score(
        np.array([imp["return"], res["fast"]["return"]]),
        np.array([imp["return"]] * 2),
        np.array([res["fast"]["return"]] * 2),
    )
    if res["fast"]["return"] > imp["return"]:
        np.testing.assert_allclose(s, [0.0, 100.0])


def test_vector_env_passes_gymnasiums_vector_checks():
    """Gymnasium's own checks of a vector env's spaces and autoreset (same seed, same
    rollout; spaces as batched)."""
    venv = gym.make_vec(hislo_env.FAST_ENV_ID, num_envs=4, vectorization_mode="vector_entry_point")
    obs1, _ = venv.reset(seed=3)
    assert venv.observation_space.contains(obs1)
    actions = venv.action_space.sample()
    a, *_ = venv.step(actions)
    obs2, _ = venv.reset(seed=3)
    b, *_ = venv.step(actions)
    np.testing.assert_array_equal(obs1, obs2)
    np.testing.assert_array_equal(a, b)


def test_best_schedule_across_seeds_not_below_impulse():
    from hislo_env.evaluation import oracle

    res = oracle.search_across([3, 4], 2, generations=1, popsize=4)
    imp = fidelity.run_fast_batch(["impulse"], [3, 4])
    assert res["fast_mean_return"] >= np.mean([r["return"] for r in imp]) - 1e-12


def test_oracle_search_takes_any_evaluator():
    """`oracle.search` with its own evaluator (the full env's in hislo-oracle --refine-full):
    every candidate goes through it, and the best row it returned is kept."""
    from hislo_env.evaluation import oracle

    calls = []

    def evaluate(actors, seeds):
        calls.append(len(actors))
        # a made-up return: best at height fraction 0.3 in both passes
        return [{"return": -float(np.sum((a.u[:, 0] - 0.3) ** 2))} for a in actors]

    res = oracle.search(1, 2, generations=3, popsize=5, evaluate=evaluate)
    assert calls[0] == 1 and all(c == 5 for c in calls[1:])
    assert res["fast"]["return"] == max(
        -float(np.sum((np.array(res["u"]).reshape(2, 4)[:, 0] - 0.3) ** 2)), -1e9
    )


def test_oracle_vdv_objective_prefers_the_budget():
    """The VDV bar's objective: within the loading-time budget it is minus the seat VDV; any
    schedule over the budget scores below every one inside it (here: a lower VDV that takes
    11 % longer loses to a higher one at +9 %); the search keeps the best feasible row."""
    from hislo_env.evaluation import oracle

    f = oracle.vdv_within(0.10, 40.0)
    inside = {"seat_vdv_total": 2.0, "loading_time_s": 43.6}
    outside = {"seat_vdv_total": 0.5, "loading_time_s": 44.4}
    assert f(inside) == pytest.approx(-2.0)
    assert f(outside) < f(inside)
    assert f({"seat_vdv_total": 2.0, "loading_time_s": 30.0}) == pytest.approx(-2.0)
    with pytest.raises(ValueError, match="budget_fraction"):
        oracle.vdv_within(-0.1, 40.0)
    with pytest.raises(ValueError, match="impulse_time_s"):
        oracle.vdv_within(0.1, 0.0)

    def evaluate(actors, seeds):
        # a made-up episode: a lower door (height fraction u[0]) saves VDV and costs time
        return [
            {
                "return": 0.0,
                "seat_vdv_total": 1.0 + float(a.u[0, 0]),
                "loading_time_s": 40.0 + 10.0 * (1.0 - float(a.u[0, 0])),
            }
            for a in actors
        ]

    res = oracle.search(1, 2, generations=8, popsize=6, evaluate=evaluate, objective=f)
    assert res["fast"]["loading_time_s"] <= 44.0 + 1e-9  # feasible
    assert res["fast"]["seat_vdv_total"] < 1.75  # near the budget's best: u0 = 0.6, VDV 1.6
    assert res["objective"] == pytest.approx(-res["fast"]["seat_vdv_total"])


def test_oracle_rows_keep_seeds_and_refuse_another_objective(tmp_path, capsys):
    """hislo-oracle --rows: each seed is appended when done, a second run with more seeds
    searches only the new one, and a rows file of another objective is refused by name."""
    from hislo_env.cli import oracle as cli

    rows = tmp_path / "rows.jsonl"
    base = ["--generations", "1", "--popsize", "4", "--no-verify", "--rows", str(rows)]
    assert cli.main(["--seeds", "7", *base, "--json", str(tmp_path / "a.json")]) == 0
    assert len(rows.read_text().splitlines()) == 1
    assert cli.main(["--seeds", "7", "8", *base, "--json", str(tmp_path / "b.json")]) == 0
    lines = [json.loads(x) for x in rows.read_text().splitlines()]
    assert [r["seed"] for r in lines] == [7, 8] and lines[0]["search_objective"] == "return"
    assert [r["seed"] for r in json.loads((tmp_path / "b.json").read_text())["results"]] == [7, 8]
    with pytest.raises(SystemExit):
        cli.main(["--seeds", "7", *base, "--objective", "vdv"])
    assert "another rows file" in capsys.readouterr().err


def test_contact_pulse_delivers_its_impulse_and_reads_like_a_sensor():
    """A landing's pulse: its step means add up to the impulse J (momentum balance) and are
    the exact means of the force it reads at any instant; the read value is zero before the
    landing and, at the first step after it, the critically damped contact's
    J (2 - u) exp(-u) / (G tau); a mean over the landing step is diluted below it."""
    dt, tau, j, t_land = 0.002, 0.008, 1.0e4, 0.0013
    ts = np.arange(-5, 30) * dt
    mean, read = fast_sim.contact_pulse(ts, np.full(ts.shape, t_land), np.full(ts.shape, tau), j, dt)
    assert mean.sum() * dt == pytest.approx(j, rel=1e-12)
    assert np.all(read[ts < t_land] == 0.0) and np.all(mean[ts + dt <= t_land] == 0.0)
    u = (dt - t_land) / tau  # the first step start after the landing
    first = int(np.flatnonzero(ts >= t_land)[0])
    assert read[first] == pytest.approx(j * (2 - u) * np.exp(-u) / (fast_sim._G_END * tau), rel=1e-12)
    from scipy.integrate import quad

    def force(t):
        return float(fast_sim.contact_pulse(np.array([t]), t_land, tau, j, dt)[1][0])

    for k in range(ts.size):
        exact, _ = quad(force, ts[k], ts[k] + dt, points=[t_land, t_land + 2 * tau], epsabs=1e-6 * j)
        assert mean[k] == pytest.approx(exact / dt, rel=1e-9, abs=1e-6 * j / dt)
    assert read.max() > 1.2 * mean.max()


@pytest.mark.parametrize("config", ["default", "logistic_spill", "slope", "placement", "slope_placement"])
def test_fast_tier_contacts_are_the_full_envs(config):
    """The fast tier's pulses are the full env's critically damped lump contacts: the same
    time constants as the material's MuJoCo contacts on steel and on material."""
    fast = loader.load("fast", config)
    mat = loader.load("material", loader.env_config().material)
    assert fast.steel_timeconst_s == mat.on_steel.timeconst_s
    assert fast.material_timeconst_s == mat.on_material.timeconst_s
    assert mat.on_steel.damping_ratio == mat.on_material.damping_ratio == 1.0


def test_fit_fast_loss_is_the_weighted_relative_error():
    from hislo_env.cli import fit_fast

    full = [
        dict(
            policy="p",
            seed=s,
            seat_vdv_total=2.0,
            seat_aw_z_mps2=0.3,
            loading_time_s=40.0,
            bed_force_peak_n=4e6,
            spilled_kg=1000.0,
        )
        for s in (1, 2)
    ]
    assert fit_fast.loss(full, full) == 0.0
    off = [dict(r, seat_vdv_total=2.2, bed_force_peak_n=5e6) for r in full]
    assert fit_fast.loss(full, off) == pytest.approx(0.1**2 + 0.25 * 0.25**2)
    # the seat's VDV z, when weighted, enters as one more relative error
    full_z = [dict(r, seat_vdv_z=1.5) for r in full]
    off_z = [dict(r, seat_vdv_z=1.8) for r in off]
    assert fit_fast.loss(full_z, off_z) == pytest.approx(0.1**2 + 0.25 * 0.25**2)
    assert fit_fast.loss(full_z, off_z, vdv_z_weight=1.0) == pytest.approx(0.1**2 + 0.25 * 0.25**2 + 0.2**2)
    with pytest.raises(SystemExit):
        fit_fast.main(["--fit", "no_such_parameter"])


def test_fit_fast_loss_only_prints_the_start_s_loss(capsys):
    from hislo_env.cli import fit_fast

    assert fit_fast.main(["--start", "slope", "--seeds", "100", "--loss-only", "--vdv-z-weight", "1"]) == 0
    out = capsys.readouterr().out
    assert "loss of slope on seeds 100 (seat VDV z weight 1): " in out
    assert float(out.strip().rsplit(" ", 1)[-1]) > 0.0
