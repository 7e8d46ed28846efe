"""The 3D truck: static equilibrium at ride height, plausible sag under the rated load,
warning-free under random loads, exact impulses, a faithful MJCF export."""

import mujoco
import numpy as np
import pytest

from hislo_env.model import equilibrium
from hislo_env.model.linearize import linear_modes
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.reference.truck_sim import TruckSim


@pytest.fixture(scope="module")
def setup():
    return TruckSetup.default()


@pytest.fixture()
def truck(setup):
    return TruckModel(setup)


def _warnings(data: mujoco.MjData) -> int:
    return int(sum(w.number for w in data.warning))


def test_empty_truck_starts_at_rest_at_ride_height(truck):
    data = mujoco.MjData(truck.model)
    assert np.max(np.abs(equilibrium.static_residual(truck.model, data, truck.empty_qpos))) < 1e-2
    sim = TruckSim(truck)
    rec = sim.run(2.0)
    for site, acc in rec.acc_mps2.items():
        assert np.max(np.abs(acc)) < 1e-6, site
    # Struts and seat sit exactly at their design positions (that is what the preload is for).
    for joint in truck.names.preloaded_joints:
        adr = truck.model.jnt_qposadr[truck.model.joint(joint).id]
        assert abs(sim.data.qpos[adr] - truck.design_qpos[adr]) < 1e-6, joint
    assert _warnings(sim.data) == 0


def test_axle_split_matches_the_spec(truck, setup):
    lay = truck.layout
    assert lay.front_axle_share() == pytest.approx(setup.truck.masses.empty_front_axle_share, abs=1e-9)
    payload = lay.payload(setup.truck.masses.rated_payload_kg)
    assert lay.front_axle_share(payload) == pytest.approx(
        setup.truck.masses.loaded_front_axle_share, abs=1e-9
    )
    # The model's empty mass is within 2 % of the spec's (GMW - payload).
    spec_empty = setup.truck.masses.gross_machine_mass_kg - setup.truck.masses.rated_payload_kg
    assert abs(lay.empty_mass_kg / spec_empty - 1) < 0.02


def test_static_tire_loads_follow_axle_loads(truck, setup):
    sag = truck.sag(truck.empty_qpos, truck.design_qpos)
    k_t = setup.truck.tire.vertical_stiffness_n_per_m
    total = sum(sag.tire_deflection_m.values()) * k_t
    assert total == pytest.approx(truck.layout.empty_mass_kg * 9.81, rel=2e-3)
    front = sum(v for k, v in sag.tire_deflection_m.items() if k.startswith("front")) * k_t
    assert front / total == pytest.approx(setup.truck.masses.empty_front_axle_share, abs=0.01)


def test_loaded_truck_settles_with_plausible_sag(truck, setup):
    truck.set_payload(truck.layout.payload(setup.truck.masses.rated_payload_kg))
    q = truck.static_pose()
    sag_total = truck.sag(q, truck.design_qpos)
    sag = truck.sag(q, truck.empty_qpos)
    rear_tire = np.mean([v for k, v in sag_total.tire_deflection_m.items() if k.startswith("rear")])
    assert 0.10 < rear_tire < 0.20  # about 15 % of the 1 m section height at rated load
    assert 0.0 < sag.strut_compression_m["rear_strut"] < setup.truck.suspension.rear_stroke_m
    assert 0.0 < sag.strut_compression_m["front_left_strut"] < setup.truck.suspension.front_stroke_m
    assert 0.05 < sag.site_drop_m["chassis"] < 0.30
    assert sag.site_drop_m["body_floor_center"] > sag.site_drop_m["cab_floor"]  # the load sits behind the cab
    assert abs(sag.seat_compression_m) < setup.truck.seat.travel_m
    sim = TruckSim(truck)
    sim.reset(q)
    rec = sim.run(1.0)
    assert max(np.max(np.abs(a)) for a in rec.acc_mps2.values()) < 1e-5
    assert _warnings(sim.data) == 0


def test_payload_can_be_removed_exactly(truck):
    before = (truck.model.body_mass.copy(), truck.model.body_inertia.copy(), truck.model.body_ipos.copy())
    truck.set_payload(truck.layout.payload(1.0e5))
    payload_body = truck.model.body("payload").id
    assert truck.model.body_mass[payload_body] == pytest.approx(1.0e5)
    assert (
        truck.model.body_mass[truck.body_id] == before[0][truck.body_id]
    )  # the body's own frame never moves
    assert truck.model.body_subtreemass[truck.body_id] == pytest.approx(before[0][truck.body_id] + 1.0e5)
    truck.set_payload(None)
    assert np.array_equal(truck.model.body_mass, before[0])
    assert np.array_equal(truck.model.body_inertia, before[1])
    assert np.array_equal(truck.model.body_ipos, before[2])


def test_impulse_changes_system_momentum_by_the_impulse(truck):
    sim = TruckSim(truck)
    total_mass = float(np.sum(truck.model.body_mass))
    mujoco.mj_forward(truck.model, sim.data)
    p0 = total_mass * sim.data.subtree_linvel[0].copy()
    impulse = np.array([1.0e3, -2.0e3, -5.0e4])
    sim.apply_impulse(impulse, sim.body_point(truck.layout.payload(1.0e5).com_m))
    mujoco.mj_subtreeVel(truck.model, sim.data)
    assert total_mass * sim.data.subtree_linvel[0] - p0 == pytest.approx(impulse, rel=1e-6, abs=1e-6)


def test_sixty_seconds_of_random_loads_raise_no_warning(truck):
    rng = np.random.default_rng(1234)
    sim = TruckSim(truck)
    body = truck.body_id
    g = truck.setup.truck.geometry
    state = {"next": 0.0}

    def random_load(s: TruckSim) -> None:
        if s.time_s >= state["next"]:
            state["next"] += 0.1
            point = s.body_point(
                [rng.uniform(g.body_tail_x_m, g.body_headboard_x_m), rng.uniform(-3, 3), g.body_floor_z_m]
            )
            force = rng.normal(0.0, [5e4, 5e4, 4e5])
            s.data.xfrc_applied[body, :3] = force
            s.data.xfrc_applied[body, 3:] = np.cross(point - s.data.xipos[body], force)

    rec = sim.run(60.0, random_load)
    assert _warnings(sim.data) == 0
    assert all(np.all(np.isfinite(a)) for a in rec.acc_mps2.values())
    assert np.all(np.isfinite(sim.data.qpos))
    assert np.max(np.abs(rec.acc_mps2["seat"][:, 2])) > 0.1  # the loads did excite the truck


def test_exported_mjcf_is_the_same_model(truck, tmp_path):
    xml = truck.to_xml(tmp_path / "truck.xml")
    model = mujoco.MjModel.from_xml_string(xml)
    assert (model.nq, model.nv, model.ntendon, model.nsensor) == (
        truck.model.nq,
        truck.model.nv,
        truck.model.ntendon,
        truck.model.nsensor,
    )
    key = model.key("empty_static").id
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    # MuJoCo writes six significant digits: the keyframe is static to about 1e-4 of the weight.
    weight_n = float(np.sum(model.body_mass)) * 9.81
    assert np.max(np.abs(equilibrium.static_residual(model, data, data.qpos.copy()))) < 1e-3 * weight_n


def test_lowest_modes_are_physical(truck, setup):
    empty = linear_modes(truck.model, truck.empty_qpos, undamped=True)
    f = np.array([m.frequency_hz for m in empty])
    assert len(f) == truck.model.nv
    assert 0.3 < f[0] < 3.0
    bounce_empty = next(m.frequency_hz for m in empty if m.dominant_dof == "chassis_free:z")
    truck.set_payload(truck.layout.payload(setup.truck.masses.rated_payload_kg))
    loaded = linear_modes(truck.model, truck.static_pose(), undamped=True)
    bounce_loaded = next(m.frequency_hz for m in loaded if m.dominant_dof == "chassis_free:z")
    assert 0.7 < bounce_loaded < bounce_empty < 3.0
