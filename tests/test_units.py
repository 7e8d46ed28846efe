"""Unit tests of the pieces under the env: the pile, the dipper, the lump sizer and the
material ledger, each on its own (the whole env is tested elsewhere)."""

import numpy as np
import pytest

from hislo_env.config import loader
from hislo_env.envs.contract import ActionLimits
from hislo_env.simulation.dipper import Dipper
from hislo_env.simulation.loading import LoadingSim
from hislo_env.simulation.material import FlyingLump, LumpSizer, sphere_mass_kg
from hislo_env.simulation.pile import LUMP_GAP_M


@pytest.fixture(scope="module")
def sim():
    return LoadingSim(loader.env_config({"n_passes": 1}))


@pytest.fixture()
def pile(sim):
    sim.reset(np.random.default_rng(0))
    return sim.pile


def _centre(pile):
    g = pile.grid
    return float(np.mean(g.x_edges_m)), float(np.mean(g.y_edges_m))


# ------------------------------------------------------------------ pile
def test_pile_growth_conserves_the_added_volume(pile):
    x, y = _centre(pile)
    volume_m3 = 3.0
    assert pile.add(x, y, 0.5, volume_m3) == 0.0  # all of it over the floor
    pile.grow(np.zeros((0, 3)), np.zeros(0))
    in_columns = float(pile.heights_m.sum()) * pile.grid.cell_area_m2
    assert in_columns + float(pile.pending_m3.sum()) == pytest.approx(volume_m3, rel=1e-12)
    assert float(pile.pending_m3.sum()) == 0.0  # nothing held back without a lump above


def test_pile_slumps_to_the_angle_of_repose(pile):
    x, y = _centre(pile)
    pile.add(x, y, 0.3, 20.0)  # a tall narrow heap before slumping
    pile.grow(np.zeros((0, 3)), np.zeros(0))
    h = pile.heights_m
    assert float(h.max()) > 0.0
    limit_x, limit_y = pile.max_slope * pile._dx, pile.max_slope * pile._dy
    assert float(np.abs(np.diff(h, axis=0)).max()) <= limit_x + 1e-6
    assert float(np.abs(np.diff(h, axis=1)).max()) <= limit_y + 1e-6
    assert float(h.sum()) * pile.grid.cell_area_m2 == pytest.approx(20.0, rel=1e-12)


def test_compiled_slumping_gives_the_numpy_floats(pile):
    """`Pile._slumped` (compiled) against `_slumped_numpy` bit for bit, on heaps that need
    many iterations (one tall column, random fields) and on a flat one (no iteration moves)."""
    from hislo_env.simulation import _kernels

    if _kernels.slump is None:
        pytest.skip("numba is not installed: the numpy form is the one used")
    rng = np.random.default_rng(3)
    shape = pile.heights_m.shape
    heaps = [np.zeros(shape), np.full(shape, 0.7)]
    for _ in range(40):
        h = np.zeros(shape)
        h[rng.integers(shape[0]), rng.integers(shape[1])] = rng.uniform(1, 6)
        heaps += [h, np.abs(rng.normal(0.0, 1.0, shape)) * rng.uniform(0.1, 3.0)]
    for h in heaps:
        assert np.array_equal(pile._slumped(h), pile._slumped_numpy(h))
    assert np.array_equal(pile._slumped(heaps[2], iterations=3), pile._slumped_numpy(heaps[2], iterations=3))
    assert not np.array_equal(pile._slumped(heaps[2]), heaps[2])  # it did slump


def test_pile_column_stops_under_a_moving_lump_and_keeps_the_rest_queued(pile):
    x, y = _centre(pile)
    radius_m = 0.4
    bottom_above_floor_m = 0.3
    lump = np.array([[x, y, pile.grid.floor_z_m + bottom_above_floor_m + radius_m]])
    pile.add(x, y, 0.5, 5.0)
    pile.grow(lump, np.array([radius_m]))
    ix, iy, _ = pile.cell_of(np.array([x]), np.array([y]))
    assert pile.heights_m[ix[0], iy[0]] <= bottom_above_floor_m - LUMP_GAP_M + 1e-12
    stored = float(pile.heights_m.sum()) * pile.grid.cell_area_m2 + float(pile.pending_m3.sum())
    assert stored == pytest.approx(5.0, rel=1e-12)
    assert float(pile.pending_m3.sum()) > 0.0
    pile.grow(np.zeros((0, 3)), np.zeros(0))  # the lump has gone: the queue drains
    assert float(pile.pending_m3.sum()) == 0.0
    assert float(pile.heights_m.sum()) * pile.grid.cell_area_m2 == pytest.approx(5.0, rel=1e-12)


def test_pile_volume_outside_the_floor_is_returned(pile):
    far_x = float(pile.grid.x_edges_m[-1]) + 10.0
    assert pile.add(far_x, 0.0, 0.5, 2.0) == 2.0
    assert float(pile.pending_m3.sum()) == 0.0


def test_pile_height_under_is_the_highest_column(pile):
    x, y = _centre(pile)
    pile.add(x, y, 0.3, 1.0)
    pile.grow(np.zeros((0, 3)), np.zeros(0))
    assert pile.height_under(x, y, 10.0, 10.0) == pytest.approx(float(pile.heights_m.max()), abs=0.0)


def test_pile_heights_at_points_are_height_under_points(pile):
    pile.heights_m[:] = np.random.default_rng(0).uniform(0.0, 3.0, pile.grid.shape)
    # Over the floor, beyond its edges, and on cell edges.
    x = np.concatenate((np.random.default_rng(1).uniform(-15.0, 15.0, 200), pile.grid.x_edges_m))
    y = np.concatenate((np.random.default_rng(2).uniform(-6.0, 6.0, 200), pile.grid.y_edges_m[[0, -1] * 8]))
    expected = [pile.height_under(a, b, 0.0, 0.0) for a, b in zip(x.tolist(), y.tolist(), strict=True)]
    np.testing.assert_array_equal(pile.heights_at(x, y), expected)


def test_pile_columns_in_the_model_follow_their_heights(sim, pile):
    x, y = _centre(pile)
    pile.add(x, y, 0.5, 4.0)
    pile.grow(np.zeros((0, 3)), np.zeros(0))
    geoms = pile._geoms
    h = pile.heights_m
    tall = h >= 0.05
    np.testing.assert_allclose(2 * sim.model.geom_size[geoms[tall], 2], h[tall], rtol=1e-12)
    assert np.all(sim.model.geom_contype[geoms[~tall]] == 0)  # thin columns do not collide


# ---------------------------------------------------------------- dipper
@pytest.fixture()
def dipper(sim):
    d = Dipper(sim.shovel, sim.material_cfg, sim.floor_z_m)
    d.arrive(np.zeros(2))
    return d


def test_door_flow_follows_the_command_within_its_slew_limit(dipper, sim):
    shovel, dt = sim.shovel, sim.dt
    n = int(round(shovel.door_opening_time_s / dt)) + 20
    plan = dipper.plan(shovel.max_release_rate_kg_per_s, dipper.max_height_m, 0.0, 1e9, n, dt)
    slew = shovel.max_release_rate_kg_per_s / shovel.door_opening_time_s
    steps = np.diff(np.concatenate(([0.0], plan.rate_kg_per_s)))
    assert float(steps.max()) <= slew * dt * (1 + 1e-12)
    assert plan.rate_kg_per_s[-1] == pytest.approx(shovel.max_release_rate_kg_per_s, rel=1e-12)


def test_door_never_releases_more_than_the_dipper_holds(dipper, sim):
    remaining_kg = 1500.0
    n = 200
    plan = dipper.plan(
        sim.shovel.max_release_rate_kg_per_s, dipper.max_height_m, 0.0, remaining_kg, n, sim.dt
    )
    released = float(np.sum(plan.rate_kg_per_s) * sim.dt)
    assert released == pytest.approx(remaining_kg, rel=1e-9)
    assert np.all(plan.rate_kg_per_s >= 0.0)


def test_hoist_speed_and_floor_limit_bound_the_door_height(dipper, sim):
    shovel, dt = sim.shovel, sim.dt
    floor_limit_m = 3.0
    plan = dipper.plan(0.0, dipper.min_height_m, floor_limit_m, 1e5, 4000, dt)
    assert float(np.abs(plan.hoist_speed_mps).max()) <= shovel.hoist_speed_mps * (1 + 1e-12)
    assert dipper.height_m == pytest.approx(floor_limit_m, abs=1e-12)  # not lower than the material allows
    plan = dipper.plan(0.0, 100.0, 0.0, 1e5, 10000, dt)
    assert dipper.height_m == pytest.approx(dipper.max_height_m, abs=1e-12)  # clipped at the top


def test_exit_speed_is_the_continuity_of_the_bulk_flow(dipper, sim):
    rate = 0.3 * sim.shovel.max_release_rate_kg_per_s
    phi = dipper.opening(rate)
    v = dipper.exit_speed_mps(rate)
    assert rate == pytest.approx(
        sim.material_cfg.bulk_density_kg_per_m3 * phi * dipper.door_area_m2 * v, rel=1e-12
    )
    assert dipper.exit_speed_mps(0.0) == 0.0


def test_lump_places_lie_inside_the_door_opening(dipper, sim):
    radius_m = 0.4
    p = dipper.candidate_positions(np.random.default_rng(1), radius_m, 500)
    half = np.array([sim.shovel.door_length_m, sim.shovel.door_width_m]) / 2 - radius_m
    assert np.all(np.abs(p - dipper.spot_m) <= half + 1e-12)


def test_action_limits_map_both_ways(sim):
    env_limits = ActionLimits(sim.shovel.max_release_rate_kg_per_s, 1.8, 6.25, 1.8, 1.0, 0.5)
    for rate, height in ((0.0, 1.8), (sim.shovel.max_release_rate_kg_per_s, 6.25), (12345.0, 3.3)):
        u = env_limits.action(rate, height)
        assert env_limits.rate_kg_per_s(float(u[0])) == pytest.approx(rate, rel=1e-6, abs=1e-3)
        assert env_limits.height_m(float(u[1])) == pytest.approx(height, rel=1e-6)
    assert np.all(env_limits.action(1e9, 100.0) == 1.0)  # clipped into the box


# ----------------------------------------------------------- lump sizer
@pytest.mark.parametrize("seed", range(20))
def test_lumps_of_a_pass_add_up_to_the_pass_and_respect_the_sizes(sim, seed):
    sizer = LumpSizer(sim.material_cfg)
    mat = sim.material_cfg
    rng = np.random.default_rng(seed)
    remaining = 100_000.0
    masses, radii = [], []
    while remaining > 0.0:
        m, r = sizer.draw(rng, remaining)
        masses.append(m)
        radii.append(r)
        remaining -= m
    assert sum(masses) == pytest.approx(100_000.0, rel=1e-12)
    assert remaining == pytest.approx(0.0, abs=1e-6)
    assert min(masses) >= sizer.min_mass_kg * (1 - 1e-12)
    # The last lump takes what is left: at most one largest plus one smallest lump.
    largest_kg = sphere_mass_kg(mat.max_diameter_m, mat.particle_density_kg_per_m3) + sizer.min_mass_kg
    assert max(masses) <= largest_kg * (1 + 1e-12)
    np.testing.assert_allclose(
        np.array(masses), mat.particle_density_kg_per_m3 * 4 / 3 * np.pi * np.array(radii) ** 3, rtol=1e-12
    )


# --------------------------------------------------------- mass ledger
def test_ledger_accounts_for_every_kilogram(sim):
    sim.reset(np.random.default_rng(3))
    mat = sim.material
    m = mat.masses()
    assert m["mass_dug_kg"] == sim.shovel.pass_mass_kg == m["mass_dipper_kg"]
    lump = FlyingLump(
        2000.0,
        0.5,
        0,
        float(sim.data.time),
        np.array([0.0, 0.0, 8.0]),
        np.zeros(3),
        float(sim.data.time) + 1.0,
    )
    mat.launch(lump)
    m = mat.masses()
    assert m["mass_airborne_kg"] == 2000.0
    assert m["mass_dipper_kg"] == sim.shovel.pass_mass_kg - 2000.0
    assert m["mass_total_kg"] == pytest.approx(m["mass_dug_kg"], rel=1e-15)
    mat.load_pass(50_000.0)  # a second pass dug
    m = mat.masses()
    assert m["mass_dug_kg"] == sim.shovel.pass_mass_kg + 50_000.0
    parts = m["mass_dipper_kg"] + m["mass_airborne_kg"] + m["mass_body_kg"] + m["mass_spilled_kg"]
    assert parts == pytest.approx(m["mass_dug_kg"], rel=1e-15)


def test_compiled_ceiling_gives_the_numpy_floats(pile):
    """`Pile._ceiling` (compiled) against `_ceiling_numpy` bit for bit: lumps over the floor,
    beyond its edges (clamped), centred on cell edges, low (ceiling 0) and high."""
    from hislo_env.simulation import _kernels

    if _kernels.ceiling is None:
        pytest.skip("numba is not installed: the numpy form is the one used")
    rng = np.random.default_rng(4)
    g = pile.grid
    for n in (0, 1, 5, 60):
        x = np.concatenate((rng.uniform(g.x_edges_m[0] - 2, g.x_edges_m[-1] + 2, n), g.x_edges_m[: n // 4]))
        y = rng.uniform(g.y_edges_m[0] - 1, g.y_edges_m[-1] + 1, x.size)
        z = g.floor_z_m + rng.uniform(-0.5, g.max_height_m + 1.0, x.size)
        local, radii = np.column_stack((x, y, z)), rng.uniform(0.05, 0.9, x.size)
        compiled, reference = pile._ceiling(local, radii), pile._ceiling_numpy(local, radii)
        assert np.array_equal(compiled, reference)
        if n == 60:
            assert (reference < g.max_height_m).any() and (reference == 0.0).any()  # lumps lowered columns
