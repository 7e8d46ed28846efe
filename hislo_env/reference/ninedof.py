"""The dissertation's 9-DOF Lagrangian truck model (eq. 3.12-3.50) as a reference.

Coordinates, in the order of eq. 3.35: body z1, chassis z2, rear unsprung z3, front
unsprung z4, cab z5, seat z6, rear ground z0r, front ground z0f, chassis pitch theta2
(a point at distance x ahead of the chassis centre of mass moves by z2 + x theta2).
All coordinates are measured from static equilibrium, so gravity does not appear.

What is here:
- `NineDofParams` and its two sources: the dissertation's parameters as printed
  (`from_printed`) and the project's parameters derived from the 3D truck
  configuration (`from_truck`);
- `matrices` (symmetric M, C, K of eq. 3.35), `modes` (undamped natural frequencies
  and mass-normalised mode shapes), `rayleigh_fit` (eq. 3.37);
- three solutions of the forced problem: `modal_response` (decoupled modal equations
  3.44 solved in closed form, i.e. Duhamel's integral 3.49 evaluated exactly for
  impulses and steps), `exact_response` (exact discretisation of the state equations
  with any damping matrix) and `rk45_response` (adaptive Runge-Kutta like the
  dissertation's RKF45).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.optimize

from hislo_env.config.schema import HalfSpaceGround, NineDofConfig, OperatorConfig, TruckConfig
from hislo_env.model.ground import patch_soil
from hislo_env.model.layout import TruckLayout
from hislo_env.reference import dissertation as diss

COORDINATES = (
    "z1_body",
    "z2_chassis",
    "z3_rear_unsprung",
    "z4_front_unsprung",
    "z5_cab",
    "z6_seat",
    "z0r_ground",
    "z0f_ground",
    "theta2_pitch",
)
BODY, CHASSIS, REAR, FRONT, CAB, SEAT, GROUND_R, GROUND_F, PITCH = range(9)


@dataclass(frozen=True)
class NineDofParams:
    name: str
    m0r_kg: float
    m0f_kg: float
    m1_kg: float
    m2_kg: float
    m3_kg: float
    m4_kg: float
    m5_kg: float
    m6_kg: float
    i2_kg_m2: float
    k0r_n_per_m: float
    k0f_n_per_m: float
    c0r_ns_per_m: float
    c0f_ns_per_m: float
    k1_n_per_m: float
    c1_ns_per_m: float
    k2r_n_per_m: float
    c2r_ns_per_m: float
    k2f_n_per_m: float
    c2f_ns_per_m: float
    k3r_n_per_m: float
    c3r_ns_per_m: float
    k3f_n_per_m: float
    c3f_ns_per_m: float
    k4_n_per_m: float
    c4_ns_per_m: float
    k5_n_per_m: float
    c5_ns_per_m: float
    a_m: float
    d_m: float
    e_m: float
    f_m: float

    def undamped(self) -> NineDofParams:
        return replace(self, **{f.name: 0.0 for f in fields(self) if f.name.startswith("c")})

    def as_dict(self) -> dict[str, float | str]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def from_printed(cfg: NineDofConfig) -> NineDofParams:
    """The dissertation's parameter set (one ground stiffness for both axles)."""
    return NineDofParams(
        name=cfg.name,
        m0r_kg=cfg.m0_rear_kg,
        m0f_kg=cfg.m0_front_kg,
        m1_kg=cfg.m1_body_kg,
        m2_kg=cfg.m2_chassis_kg,
        m3_kg=cfg.m3_rear_unsprung_kg,
        m4_kg=cfg.m4_front_unsprung_kg,
        m5_kg=cfg.m5_cab_kg,
        m6_kg=cfg.m6_seat_kg,
        i2_kg_m2=cfg.i2_chassis_pitch_kg_m2,
        k0r_n_per_m=cfg.k0_ground_n_per_m,
        k0f_n_per_m=cfg.k0_ground_n_per_m,
        c0r_ns_per_m=cfg.c0_ground_ns_per_m,
        c0f_ns_per_m=cfg.c0_ground_ns_per_m,
        k1_n_per_m=cfg.k1_body_n_per_m,
        c1_ns_per_m=cfg.c1_body_ns_per_m,
        k2r_n_per_m=cfg.k2r_rear_suspension_n_per_m,
        c2r_ns_per_m=cfg.c2r_rear_suspension_ns_per_m,
        k2f_n_per_m=cfg.k2f_front_suspension_n_per_m,
        c2f_ns_per_m=cfg.c2f_front_suspension_ns_per_m,
        k3r_n_per_m=cfg.k3r_rear_tires_n_per_m,
        c3r_ns_per_m=cfg.c3r_rear_tires_ns_per_m,
        k3f_n_per_m=cfg.k3f_front_tires_n_per_m,
        c3f_ns_per_m=cfg.c3f_front_tires_ns_per_m,
        k4_n_per_m=cfg.k4_cab_n_per_m,
        c4_ns_per_m=cfg.c4_cab_ns_per_m,
        k5_n_per_m=cfg.k5_seat_n_per_m,
        c5_ns_per_m=cfg.c5_seat_ns_per_m,
        a_m=cfg.a_body_offset_m,
        d_m=cfg.d_rear_axle_offset_m,
        e_m=cfg.e_front_axle_offset_m,
        f_m=cfg.f_cab_offset_m,
    )


def from_truck(truck: TruckConfig, ground: HalfSpaceGround, operator: OperatorConfig) -> NineDofParams:
    """Collapse the 3D truck configuration onto the 9 coordinates of eq. 3.35.

    Mapping: body = the dump body as a point mass at its centre of mass, on the pad
    stiffness referred to that point (the 3D body pivots on its hinge pins, so a pad
    spring k at lever l_pad acts at the centre of mass like k (l_pad / l_cg)^2);
    chassis = frame with its pitch inertia; unsprung = the wheel assemblies without
    their tread bands; "ground masses" = the tread bands at the contact patches, on the
    soil springs (so the ground coordinate is the patch; the 3D model folds tire and soil
    into one element instead, see `hislo_env.model.ground.in_series`); seat = seat pan
    plus the operator, rigidly seated. Masses, springs and lever arms come from
    `TruckLayout`.
    """
    layout = TruckLayout(truck, operator)
    x_cg = layout.chassis.com_m[0]
    n_rear = sum(t.axle == "rear" for t in layout.tires)
    n_front = len(layout.tires) - n_rear
    soil = patch_soil(ground)
    lever = (layout.body.com_m[0] - layout.g.body_pivot_x_m) / layout.body_pad_lever_m
    tire, susp, bm, cab, seat = truck.tire, truck.suspension, truck.body_mount, truck.cab_mount, truck.seat
    return NineDofParams(
        name=f"{truck.name}, {ground.name} (9-DOF projection)",
        m0r_kg=n_rear * truck.masses.tire_patch_kg,
        m0f_kg=n_front * truck.masses.tire_patch_kg,
        m1_kg=layout.body.mass_kg,
        m2_kg=layout.chassis.mass_kg,
        m3_kg=layout.wheels("rear").mass_kg - n_rear * truck.masses.tire_patch_kg,
        m4_kg=layout.wheels("front").mass_kg - n_front * truck.masses.tire_patch_kg,
        m5_kg=layout.cab.mass_kg,
        m6_kg=layout.seated_mass_kg,
        i2_kg_m2=float(layout.chassis.inertia_kg_m2[1, 1]),
        k0r_n_per_m=n_rear * soil.vertical_stiffness_n_per_m,
        k0f_n_per_m=n_front * soil.vertical_stiffness_n_per_m,
        c0r_ns_per_m=n_rear * soil.vertical_damping_ns_per_m,
        c0f_ns_per_m=n_front * soil.vertical_damping_ns_per_m,
        k1_n_per_m=bm.stiffness_n_per_m / lever**2,
        c1_ns_per_m=bm.damping_ns_per_m / lever**2,
        k2r_n_per_m=susp.rear_stiffness_n_per_m,
        c2r_ns_per_m=susp.rear_damping_ns_per_m,
        k2f_n_per_m=susp.front_stiffness_n_per_m,
        c2f_ns_per_m=susp.front_damping_ns_per_m,
        k3r_n_per_m=n_rear * tire.vertical_stiffness_n_per_m,
        c3r_ns_per_m=n_rear * tire.vertical_damping_ns_per_m,
        k3f_n_per_m=n_front * tire.vertical_stiffness_n_per_m,
        c3f_ns_per_m=n_front * tire.vertical_damping_ns_per_m,
        k4_n_per_m=cab.vertical_stiffness_n_per_m,
        c4_ns_per_m=cab.vertical_damping_ns_per_m,
        k5_n_per_m=seat.stiffness_n_per_m,
        c5_ns_per_m=seat.damping_ns_per_m,
        a_m=float(x_cg - layout.body.com_m[0]),
        d_m=float(x_cg),
        e_m=float(truck.geometry.wheelbase_m - x_cg),
        f_m=float(layout.cab.com_m[0] - x_cg),
    )


# ------------------------------------------------------------------------ matrices
def spring_elements(p: NineDofParams) -> list[tuple[str, dict[int, float], float, float]]:
    """Each spring-damper of eq. 3.13/3.14 as (name, coefficients of its elongation in
    the coordinates, stiffness, damping). Ground springs tie one coordinate to the world."""
    return [
        ("k1_body", {CHASSIS: 1.0, BODY: -1.0, PITCH: -p.a_m}, p.k1_n_per_m, p.c1_ns_per_m),
        ("k2r_rear_suspension", {REAR: 1.0, CHASSIS: -1.0, PITCH: p.d_m}, p.k2r_n_per_m, p.c2r_ns_per_m),
        ("k2f_front_suspension", {FRONT: 1.0, CHASSIS: -1.0, PITCH: -p.e_m}, p.k2f_n_per_m, p.c2f_ns_per_m),
        ("k3r_rear_tires", {GROUND_R: 1.0, REAR: -1.0}, p.k3r_n_per_m, p.c3r_ns_per_m),
        ("k3f_front_tires", {GROUND_F: 1.0, FRONT: -1.0}, p.k3f_n_per_m, p.c3f_ns_per_m),
        ("k4_cab", {CHASSIS: 1.0, CAB: -1.0, PITCH: p.f_m}, p.k4_n_per_m, p.c4_ns_per_m),
        ("k5_seat", {CAB: 1.0, SEAT: -1.0}, p.k5_n_per_m, p.c5_ns_per_m),
        ("k0r_ground", {GROUND_R: 1.0}, p.k0r_n_per_m, p.c0r_ns_per_m),
        ("k0f_ground", {GROUND_F: 1.0}, p.k0f_n_per_m, p.c0f_ns_per_m),
    ]


def matrices(p: NineDofParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of eq. 3.35 (symmetric by construction:
    each element contributes k b b^T for its elongation vector b)."""
    M = np.diag([p.m1_kg, p.m2_kg, p.m3_kg, p.m4_kg, p.m5_kg, p.m6_kg, p.m0r_kg, p.m0f_kg, p.i2_kg_m2])
    C = np.zeros((9, 9))
    K = np.zeros((9, 9))
    for _, coeffs, k, c in spring_elements(p):
        b = np.zeros(9)
        for i, v in coeffs.items():
            b[i] = v
        K += k * np.outer(b, b)
        C += c * np.outer(b, b)
    return M, C, K


@dataclass(frozen=True)
class Modes:
    frequencies_hz: np.ndarray  # ascending
    shapes: np.ndarray  # columns, mass-normalised: shapes.T @ M @ shapes = I

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2 * np.pi * self.frequencies_hz

    def dominant_coordinate(self, M: np.ndarray) -> list[str]:
        """Name of the coordinate holding most kinetic energy in each mode."""
        energy = (self.shapes**2) * np.diag(M)[:, None]
        return [COORDINATES[i] for i in np.argmax(energy, axis=0)]


def modes(p: NineDofParams) -> Modes:
    """Undamped free vibration (eq. 4.1-4.11): K u = omega^2 M u."""
    M, _, K = matrices(p)
    lam, shapes = scipy.linalg.eigh(K, M)
    return Modes(np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi), shapes)


def rayleigh_fit(p: NineDofParams) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Rayleigh coefficients (eq. 3.37) fitted to the modal damping of the real C.

    The dissertation gives no rule for alpha and beta. Here they are the non-negative
    least-squares fit of zeta_i = alpha / (2 omega_i) + beta omega_i / 2 to the diagonal
    of the modal damping matrix P^T C P of the actual (non-proportional) dampers;
    non-negative so that no mode is given negative damping. Returns alpha, beta, and
    the fitted and the actual modal damping ratios.
    """
    _, C, _ = matrices(p)
    md = modes(p)
    w = md.omega_rad_s
    zeta_actual = np.diag(md.shapes.T @ C @ md.shapes) / (2 * w)
    A = np.column_stack([1 / (2 * w), w / 2])
    (alpha, beta), _ = scipy.optimize.nnls(A, zeta_actual)
    return float(alpha), float(beta), A @ np.array([alpha, beta]), zeta_actual


def rayleigh_matrix(p: NineDofParams) -> np.ndarray:
    M, _, K = matrices(p)
    alpha, beta, *_ = rayleigh_fit(p)
    return alpha * M + beta * K


# ----------------------------------------------------------------------- loading
@dataclass(frozen=True)
class Pass:
    """One shovel pass landing on the body: a Dirac impulse of the arriving momentum
    plus, from then on (if ``retained``), the weight of the material that stays."""

    time_s: float
    mass_kg: float
    impact_speed_mps: float
    retained: bool = True

    @property
    def impulse_ns(self) -> float:
        return self.mass_kg * self.impact_speed_mps

    @property
    def weight_n(self) -> float:
        return self.mass_kg * 9.81 if self.retained else 0.0


@dataclass(frozen=True)
class ImpulseCase:
    """Downward loads on the body (coordinate z1), eq. 3.1 plus the retained weight."""

    passes: tuple[Pass, ...]
    end_time_s: float

    def step_force_n(self, t_s: np.ndarray) -> np.ndarray:
        """Continuous part of the force on z1 (negative: downward)."""
        t_s = np.asarray(t_s, dtype=float)
        return -sum(ps.weight_n * (t_s >= ps.time_s) for ps in self.passes)


def impact_speed_mps(drop_height_m: float) -> float:
    """Free-fall speed after ``drop_height_m`` (air drag of metre-size lumps is negligible)."""
    if drop_height_m <= 0:
        raise ValueError(f"drop_height_m must be > 0, got {drop_height_m}")
    return float(np.sqrt(2 * 9.81 * drop_height_m))


def dissertation_case(
    pass_mass_kg: float = 1.0e5, drop_height_m: float = 5.0, retained_weight: bool = True
) -> ImpulseCase:
    """The two-pass impulse case: passes at 0.1 s and 38 s, simulated to 100 s.

    The impulse F0 of eq. 3.1 is never given as a number in the dissertation; here it is
    the momentum of a pass falling freely from ``drop_height_m`` above the floor,
    J = m sqrt(2 g h); with ``retained_weight`` the pass weight then stays on the body.
    """
    speed = impact_speed_mps(drop_height_m)
    return ImpulseCase(
        tuple(Pass(t, pass_mass_kg, speed, retained_weight) for t in diss.PASS_TIMES_S), diss.SIMULATION_END_S
    )


def spread(case: ImpulseCase, duration_s: float, timestep_s: float) -> ImpulseCase:
    """The same passes arriving as a steady stream over ``duration_s`` each, written as
    one small pass per time step (each with its own impulse and retained weight): the
    dissertation's "each load is applied for 3 s" instead of a single Dirac impulse."""
    if duration_s <= 0 or timestep_s <= 0:
        raise ValueError(f"duration_s and timestep_s must be > 0, got {duration_s}, {timestep_s}")
    n = max(1, int(round(duration_s / timestep_s)))
    parts = tuple(
        Pass(ps.time_s + i * timestep_s, ps.mass_kg / n, ps.impact_speed_mps, ps.retained)
        for ps in case.passes
        for i in range(n)
    )
    return ImpulseCase(parts, case.end_time_s)


# ----------------------------------------------------------------------- solutions
@dataclass(frozen=True)
class Response:
    t_s: np.ndarray
    displacement_m: np.ndarray  # (n, 9)
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


def _accelerations(M, C, K, case: ImpulseCase, t, z, v) -> np.ndarray:
    force = np.zeros_like(z)
    force[:, BODY] = case.step_force_n(t)
    return np.linalg.solve(M, (force - v @ C.T - z @ K.T).T).T


def _sdof_kernels(w: np.ndarray, zeta: np.ndarray, tau: np.ndarray):
    """Unit-impulse response h, its derivative, and the unit-step response of
    q'' + 2 zeta w q' + w^2 q = input, for any damping ratio (under-, over- or
    critically damped), evaluated at the delays ``tau`` >= 0 (broadcast over modes)."""
    root = np.sqrt((zeta**2 - 1).astype(complex))
    s1, s2 = w * (-zeta + root), w * (-zeta - root)
    gap = s1 - s2
    critical = np.abs(gap) < 1e-9 * w
    safe_gap = np.where(critical, 1.0, gap)
    e1, e2 = np.exp(s1 * tau), np.exp(s2 * tau)
    h = np.where(critical, tau * np.exp(-w * tau), (e1 - e2) / safe_gap)
    dh = np.where(critical, (1 - w * tau) * np.exp(-w * tau), (s1 * e1 - s2 * e2) / safe_gap)
    step = np.where(
        critical,
        (1 - (1 + w * tau) * np.exp(-w * tau)) / w**2,
        (1 + (s2 * e1 - s1 * e2) / safe_gap) / w**2,
    )
    return h.real, dh.real, step.real


def modal_response(p: NineDofParams, case: ImpulseCase, t_s: np.ndarray) -> Response:
    """Eq. 3.38-3.50 with Rayleigh damping: the nine decoupled modal equations (3.46)
    are solved by Duhamel's integral in closed form for their two kinds of input, the
    impulses (impulse response) and the retained weights (step response), and the modes
    are superposed (3.38). Velocities follow from the same kernels, accelerations from
    the equations of motion."""
    M, _, K = matrices(p)
    md = modes(p)
    alpha, beta, *_ = rayleigh_fit(p)
    w = md.omega_rad_s
    zeta = alpha / (2 * w) + beta * w / 2
    t = np.asarray(t_s, dtype=float)[:, None]
    q = np.zeros((t.shape[0], 9))
    dq = np.zeros_like(q)
    for ps in case.passes:
        on = t >= ps.time_s
        h, dh, step = _sdof_kernels(w, zeta, np.clip(t - ps.time_s, 0.0, None))
        n_imp = -md.shapes[BODY, :] * ps.impulse_ns  # modal impulse of the downward pass
        n_step = -md.shapes[BODY, :] * ps.weight_n
        q += on * (n_imp * h + n_step * step)
        dq += on * (n_imp * dh + n_step * h)
    z = q @ md.shapes.T
    v = dq @ md.shapes.T
    C = alpha * M + beta * K
    return Response(t[:, 0], z, v, _accelerations(M, C, K, case, t[:, 0], z, v))


def _state_matrix(M, C, K) -> np.ndarray:
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((9, 9)), np.eye(9)], [-Minv @ K, -Minv @ C]])


def exact_response(p: NineDofParams, case: ImpulseCase, t_s: np.ndarray, damping: str = "actual") -> Response:
    """Exact discretisation of x' = A x + B u on a uniform time grid: the weight steps
    are piecewise constant, and each impulse is a velocity jump J / m1 on the body.

    ``damping`` is "actual" (the dampers of eq. 3.35, non-proportional) or "rayleigh".
    Pass times must lie on the grid.
    """
    t = np.asarray(t_s, dtype=float)
    dt = float(t[1] - t[0])
    if not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0):
        raise ValueError("exact_response needs a uniform time grid t_s")
    M, C_actual, K = matrices(p)
    C = C_actual if damping == "actual" else rayleigh_matrix(p)
    A = _state_matrix(M, C, K)
    # Augmented exponential gives both the transition and the input integral in one go.
    B = np.zeros((18, 1))
    B[9 + BODY, 0] = 1.0 / M[BODY, BODY]
    aug = np.zeros((19, 19))
    aug[:18, :18] = A * dt
    aug[:18, 18:] = B * dt
    E = scipy.linalg.expm(aug)
    Ad, Bd = E[:18, :18], E[:18, 18:]
    force = case.step_force_n(t)
    impulse_at = {}
    for ps in case.passes:
        idx = int(round((ps.time_s - t[0]) / dt))
        if abs(t[0] + idx * dt - ps.time_s) > 1e-9 * max(1.0, ps.time_s):
            raise ValueError(f"pass time {ps.time_s} s is not on the time grid of step {dt} s")
        impulse_at[idx] = ps
    x = np.zeros(18)
    out = np.zeros((len(t), 18))
    for i in range(len(t)):
        if i in impulse_at:
            x[9 + BODY] -= impulse_at[i].impulse_ns / M[BODY, BODY]
        out[i] = x
        # Zero-order hold on the force active from t_i on (steps switch on at pass times).
        x = Ad @ x + Bd[:, 0] * force[i]
    z, v = out[:, :9], out[:, 9:]
    return Response(t, z, v, _accelerations(M, C, K, case, t, z, v))


def rk45_response(
    p: NineDofParams,
    case: ImpulseCase,
    t_s: np.ndarray,
    damping: str = "actual",
    rtol: float = 1e-6,
    atol: float = 1e-7,
) -> Response:
    """Adaptive Runge-Kutta (Dormand-Prince 4(5), scipy's RK45; the dissertation used
    Fehlberg's RKF45 with the same default tolerances 1e-6 relative, 1e-7 absolute).
    Integration restarts at each pass with the velocity jump of the impulse."""
    M, C_actual, K = matrices(p)
    C = C_actual if damping == "actual" else rayleigh_matrix(p)
    A = _state_matrix(M, C, K)
    minv_body = 1.0 / M[BODY, BODY]
    t = np.asarray(t_s, dtype=float)
    x = np.zeros(18)
    out = np.zeros((len(t), 18))
    pass_times = [ps.time_s for ps in case.passes]
    bounds = [t[0], *[pt for pt in pass_times if t[0] < pt < t[-1]], t[-1]]
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        for ps in case.passes:
            if np.isclose(ps.time_s, lo):
                x = x.copy()
                x[9 + BODY] -= ps.impulse_ns * minv_body
        f_const = float(case.step_force_n(np.array([lo]))[0])

        def rhs(_t, y, f_const=f_const):
            dy = A @ y
            dy[9 + BODY] += f_const * minv_body
            return dy

        mask = (t >= lo) & ((t < hi) | (hi == t[-1]))
        t_eval = np.append(t[mask], hi) if t[mask].size == 0 or t[mask][-1] < hi else t[mask]
        sol = scipy.integrate.solve_ivp(rhs, (lo, hi), x, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"RK45 failed on [{lo}, {hi}] s: {sol.message}")
        out[mask] = sol.y.T[: mask.sum()]
        x = sol.y[:, -1]
    z, v = out[:, :9], out[:, 9:]
    return Response(t, z, v, _accelerations(M, C, K, case, t, z, v))
