"""The 9-DOF reference model: matrices, modes, the three solutions, the dissertation's
printed numbers, and the MuJoCo build of the same model."""

import numpy as np
import pytest

from hislo_env.config import loader
from hislo_env.model.linearize import linear_modes
from hislo_env.reference import dissertation as diss
from hislo_env.reference import ninedof as nd
from hislo_env.reference import ninedof_mjcf
from hislo_env.reference.ninedof_run import mujoco_response


@pytest.fixture(scope="module")
def printed():
    return nd.from_printed(loader.load("ninedof", "dissertation_printed"))


@pytest.fixture(scope="module")
def project():
    return nd.from_truck(
        loader.load("truck", "cat793d"), loader.load("ground", "frozen"), loader.load("operator", "two_mass")
    )


def _rel_rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


@pytest.mark.parametrize("which", ["printed", "project"])
def test_matrices_symmetric_and_positive(which, request):
    p = request.getfixturevalue(which)
    M, C, K = nd.matrices(p)
    assert np.allclose(K, K.T) and np.allclose(C, C.T)
    assert np.all(np.linalg.eigvalsh(K) > 0)
    assert np.all(np.linalg.eigvalsh(C) >= -1e-6 * np.abs(C).max())
    md = nd.modes(p)
    assert np.allclose(md.shapes.T @ M @ md.shapes, np.eye(9), atol=1e-9)
    assert np.allclose(md.shapes.T @ K @ md.shapes, np.diag(md.omega_rad_s**2), rtol=1e-8, atol=1e-6)


def test_matrix_entries_follow_eq_3_35(printed):
    p = printed
    _, _, K = nd.matrices(p)
    # A few entries written out from eq. 3.35 / 3.35a.
    assert K[nd.CHASSIS, nd.CHASSIS] == pytest.approx(
        p.k1_n_per_m + p.k2r_n_per_m + p.k2f_n_per_m + p.k4_n_per_m
    )
    assert K[nd.CHASSIS, nd.PITCH] == pytest.approx(
        p.e_m * p.k2f_n_per_m + p.f_m * p.k4_n_per_m - p.a_m * p.k1_n_per_m - p.d_m * p.k2r_n_per_m
    )
    assert K[nd.PITCH, nd.PITCH] == pytest.approx(
        p.a_m**2 * p.k1_n_per_m
        + p.d_m**2 * p.k2r_n_per_m
        + p.e_m**2 * p.k2f_n_per_m
        + p.f_m**2 * p.k4_n_per_m
    )
    assert K[nd.REAR, nd.PITCH] == pytest.approx(p.d_m * p.k2r_n_per_m)
    assert K[nd.GROUND_R, nd.GROUND_R] == pytest.approx(p.k0r_n_per_m + p.k3r_n_per_m)


@pytest.mark.parametrize("which", ["printed", "project"])
def test_modal_duhamel_equals_exact_discretisation(which, request):
    p = request.getfixturevalue(which)
    case = nd.dissertation_case()
    t = np.arange(0.0, 100.0 + 1e-9, 0.002)
    modal = nd.modal_response(p, case, t)
    exact = nd.exact_response(p, case, t, damping="rayleigh")
    for i in range(9):
        assert _rel_rms(modal.displacement_m[:, i], exact.displacement_m[:, i]) < 1e-8
        assert _rel_rms(modal.velocity_mps[:, i], exact.velocity_mps[:, i]) < 1e-8


def test_rk45_agrees_with_exact(printed):
    case = nd.dissertation_case()
    t = np.arange(0.0, 100.0 + 1e-9, 0.01)
    rk = nd.rk45_response(printed, case, t)
    ex = nd.exact_response(printed, case, t)
    for i in range(9):
        assert _rel_rms(rk.displacement_m[:, i], ex.displacement_m[:, i]) < 1e-3


def test_rayleigh_fit_is_non_negative_and_least_squares(project):
    alpha, beta, fitted, actual = nd.rayleigh_fit(project)
    assert alpha >= 0 and beta >= 0
    # Least squares: perturbing either coefficient does not reduce the residual.
    w = nd.modes(project).omega_rad_s
    base = np.sum((fitted - actual) ** 2)
    for da, db in ((1e-3, 0), (0, 1e-6)):
        trial = (alpha + da) / (2 * w) + (beta + db) * w / 2
        assert np.sum((trial - actual) ** 2) >= base


def test_impulse_from_physics():
    case = nd.dissertation_case(pass_mass_kg=1.0e5, drop_height_m=5.0)
    assert [p.time_s for p in case.passes] == [0.1, 38.0]
    assert case.passes[0].impulse_ns == pytest.approx(1.0e5 * np.sqrt(2 * 9.81 * 5.0))
    assert case.step_force_n(np.array([0.0, 1.0, 40.0])) == pytest.approx([0.0, -1.0e5 * 9.81, -2.0e5 * 9.81])
    streamed = nd.spread(case, 3.0, 0.01)
    assert len(streamed.passes) == 600
    assert sum(p.mass_kg for p in streamed.passes) == pytest.approx(2.0e5)
    with pytest.raises(ValueError, match="drop_height_m"):
        nd.dissertation_case(drop_height_m=-1.0)


def test_dissertation_polynomial_and_matrix_facts():
    roots = diss.a5_roots()
    negative = roots[roots < 0]
    assert negative.size == 1 and negative[0] == pytest.approx(-2332.0, rel=1e-3)
    # The reported 7.69 Hz is sqrt(|lambda|) of that negative root ...
    assert np.sqrt(-negative[0]) == pytest.approx(diss.A6_OMEGA_RAD_S[-1], rel=1e-4)
    # ... and the other eight reported frequencies are the positive roots.
    positive = np.sort(np.sqrt(roots[roots > 0]))
    assert positive == pytest.approx(diss.A6_OMEGA_RAD_S[:8], rel=1e-4)
    # A.3 as printed: its characteristic polynomial matches A.5 except the two leading terms.
    a3 = diss.a3_characteristic_coefficients()
    a5 = np.array(diss.A5_COEFFICIENTS)
    assert np.allclose(a3[2:], a5[2:], rtol=3e-3)
    assert a3[0] == pytest.approx(-1.0) and a3[1] == pytest.approx(np.trace(diss.a3_matrix()))
    assert np.all(np.linalg.eigvals(diss.a3_matrix()).real > 0)


@pytest.mark.parametrize("which", ["printed", "project"])
def test_mujoco_ninedof_frequencies_within_1_percent(which, request):
    p = request.getfixturevalue(which)
    model = ninedof_mjcf.build(p)
    mj = np.array([m.frequency_hz for m in linear_modes(model, model.qpos0, undamped=True)])
    ref = nd.modes(p).frequencies_hz
    assert mj.shape == ref.shape
    assert np.max(np.abs(mj / ref - 1.0)) < 0.01


@pytest.mark.parametrize("which, timestep_s, end_s", [("printed", 1e-3, 100.0), ("project", 2.5e-4, 45.0)])
def test_mujoco_ninedof_impulse_response_within_2_percent(which, timestep_s, end_s, request):
    p = request.getfixturevalue(which)
    case = nd.ImpulseCase(nd.dissertation_case().passes, end_s)
    mj = mujoco_response(p, case, timestep_s, "RK4")
    ex = nd.exact_response(p, case, mj.t_s)
    for i in range(9):
        assert _rel_rms(mj.displacement_m[:, i], ex.displacement_m[:, i]) < 0.02, nd.COORDINATES[i]
        assert _rel_rms(mj.velocity_mps[:, i], ex.velocity_mps[:, i]) < 0.02, nd.COORDINATES[i]
    after = mj.t_s > 0.2
    assert _rel_rms(mj.acceleration_mps2[after, nd.SEAT], ex.acceleration_mps2[after, nd.SEAT]) < 0.02
