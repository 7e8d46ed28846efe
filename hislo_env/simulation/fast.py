"""The reduced-order loading cycle of the fast tier (``hislo/GentleDumpFast-v2``): many
loading cycles stepped at once with array operations.

What it keeps from the full env (`hislo_env.simulation.loading`): the same dipper
(door flow slew and Beverloo exit speed, hoist limits, pile clearance, the pass time
limit), the same lumps (sizes from the material's distribution, masses of a pass adding
up to the pass, launched when the door has let their mass through, at a random place in
the door opening, in free fall), the same loading cycle (35 s away between passes,
settling after the last) and the same measurement (ISO 2631-1 weighting and VDV, ISO
2631-5 dose, at the physics rate).

What it replaces:

- **the truck**: the MuJoCo truck linearised about its static pose on a payload grid
  (`hislo_env.model.linear_truck`), in modal coordinates (one complex multiply per mode
  and physics step). The basis of an env is the grid payload nearest to its own; when
  material joins the payload the state is carried over in physical coordinates and
  re-expressed about the new static pose, so the landed weight excites the truck;
- **contacts**: a lump that reaches the material under it (the floor, or the heap)
  gives the body a vertical impulse (1 + ``restitution``) m v at its landing point, with
  the force history of a critically damped MuJoCo contact of time constant tau
  (F ~ (2 - t/tau) exp(-t/tau) for t < 2 tau: ``steel_timeconst_s`` on the bare floor,
  ``material_timeconst_s`` on material), then rests there with its weight until the end
  of the control step, when it joins the payload (mass at the heap's centre of mass,
  plus the moment of its offset from it);
- **the pile**: one cone of the material's bulk volume at ``pile_repose_deg``, centred
  at the mass-weighted spot of the passes and confined by the body's floor (its height
  follows the volume through a table of the cone cut by the body's walls);
- **spillage**: a landing lump spills (bounces and rolls out of the body after its
  impact) with probability ``spill_fraction + spill_per_mps x`` (its impact speed); or,
  with ``spill_model: logistic`` (configs/fast/logistic_spill.yaml), with the probability of
  `hislo_env.simulation.spill` (a logistic function of the material already in the body,
  how far forward of the payload's centre it lands and its size, fitted per lump to the
  full env's traces: its spill is big lumps rolling off the heap's tail in the second pass);
- **the door's clearing**: lumps leave the door no faster than ``door_throughput_kg_per_s``
  (the full env places each lump where no other is, and waits when the opening is full).

By default (``landing_model: vertical``, GentleDumpFast-v2's) it leaves out horizontal
contact forces, lumps striking lumps in the stream, rolling and the heap's slumping under
the door. ``landing_model: slope`` (configs/fast/slope.yaml) adds the horizontal load of a
lump landing on the heap's slope and rolling down it, and drives all six components of the
truck's load (`FastLoadingSim._slope_pulses`). docs/environment.md ("Fast tier") says when
not to trust either. All randomness of a pass (spot, lump sizes, places in the door, spill draws) is
drawn from the env's generator when the pass arrives, so an episode depends on its seed
only, whatever the other envs of the batch do.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import mujoco
import numpy as np
from scipy import sparse

from hislo_env.config import loader
from hislo_env.config.schema import EnvConfig, FastTierConfig
from hislo_env.measurement.vibration import HEALTH_K, BatchSpineDose, BatchWeighting
from hislo_env.model import linear_truck
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.simulation import _kernels
from hislo_env.simulation.dipper import Dipper

# ``door_model: placement`` is the full env's door: a due lump tries DOOR_CANDIDATES random
# places in the opening, and waits DOOR_RETRY_STEPS physics steps before it tries again.
from hislo_env.simulation.loading import DOOR_CANDIDATES, DOOR_RETRY_STEPS
from hislo_env.simulation.material import sphere_mass_kg
from hislo_env.simulation.pile import LUMP_GAP_M
from hislo_env.simulation.spill import spill_probability

# Outputs of the augmented linear system (`ModalTruck`): the truck's 18 site accelerations
# and the seat position (`linear_truck.OUTPUT_NAMES`), then the ISO 2631-1 weighted seat
# x, y, z and the ISO 2631-5 spine response to seat z.
_CAB_Z = linear_truck.OUTPUT_NAMES.index("cab_floor_z")
_STROKE = linear_truck.SEAT_STROKE
_W = len(linear_truck.OUTPUT_NAMES)  # first weighted output
_SPINE = _W + 3
# The ones the env reads at every physics step (all of them when recording).
_HOT = np.array([0, 1, 2, _CAB_Z, _STROKE, _W, _W + 1, _W + 2, _SPINE])
_ALL = np.arange(_SPINE + 1)
PHASES = ("dumping", "away", "settling", "done")
# A wait between passes stops being sampled once what it could still add to the sums of
# the fourth powers (VDV) and sixth powers (spine dose) is below this fraction of them.
SKIP_TOLERANCE = 1e-6
DUMPING, AWAY, SETTLING, DONE = range(4)
_G_END = 1.0 + np.exp(-2.0)  # integral of (2 - u) exp(-u) over [0, 2]


def door_uniforms(key: int, first: int, count: int) -> np.ndarray:
    """Draws ``first`` .. ``first + count - 1`` of the door's stream ``key``, uniform in
    [-1, 1): splitmix64, the n-th number mix(key + n * GOLDEN) (inline in `_kernels._launch`,
    the same floats). Addressed by an env's attempt counter, so a batch draws what one env
    alone does, with nothing stored."""
    golden, m1, m2 = _kernels._GOLDEN, _kernels._MIX1, _kernels._MIX2
    z = np.uint64(key) + np.arange(first, first + count, dtype=np.uint64) * golden  # wraps mod 2^64
    z = (z ^ (z >> np.uint64(30))) * m1
    z = (z ^ (z >> np.uint64(27))) * m2
    z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(float) * (2.0 / 9007199254740992.0) - 1.0


def _pulse_integral(u: np.ndarray) -> np.ndarray:
    """Integral of (2 - v) exp(-v) from 0 to u (u clipped to [0, 2])."""
    u = np.clip(u, 0.0, 2.0)
    return (u - 1.0) * np.exp(-u) + 1.0


def contact_pulse(
    ts_s: np.ndarray, t_land_s: np.ndarray, tau_s: np.ndarray, impulse_ns: np.ndarray, dt_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The vertical force (N) of a critically damped contact of time constant ``tau_s`` that
    starts at ``t_land_s`` and delivers ``impulse_ns``: F(t) = J (2 - u) exp(-u) / (G tau),
    u = (t - t_land) / tau in [0, 2), G its integral over [0, 2]. Returns its exact mean over
    each step [ts, ts + dt) (what drives the truck: the steps' impulses add up to J) and its
    value at ts (what a contact sensor reads at the state of that step; 0 before the landing)."""
    u0 = (ts_s - t_land_s) / tau_s
    mean = impulse_ns * (_pulse_integral(u0 + dt_s / tau_s) - _pulse_integral(u0))
    mean /= _G_END * dt_s
    on = (u0 >= 0.0) & (u0 < 2.0)
    u_on = np.where(on, u0, 0.0)
    sampled = np.where(on, impulse_ns * (2.0 - u_on) * np.exp(-u_on) / (_G_END * tau_s), 0.0)
    return mean, sampled


_SPARSE_SUM_MIN = 256  # rows: below, np.add.at is faster than building the sparse matrix


def _sum_rows(rows: np.ndarray, values: np.ndarray, n_rows: int) -> np.ndarray:
    """``np.add.at(zeros, rows, values)`` (each row's values added in their order, the same
    floats), as a sparse 0/1 matrix product for many rows: ten times faster for thousands."""
    if rows.size < _SPARSE_SUM_MIN:
        out = np.zeros((n_rows, *values.shape[1:]))
        np.add.at(out, rows, values)
        return out
    order = np.argsort(rows, kind="stable")
    indptr = np.concatenate(([0], np.cumsum(np.bincount(rows, minlength=n_rows))))
    ones = sparse.csr_matrix((np.ones(rows.size), order, indptr), shape=(n_rows, rows.size))
    return (ones @ values.reshape(rows.size, -1)).reshape(n_rows, *values.shape[1:])


def sos_state_space(sos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of a cascade of second-order sections in the transposed direct form
    II that ``scipy.signal.sosfilt`` uses (two states per section, in its ``zi`` order):
    s+ = A s + B u, y = C s + D u."""
    n = sos.shape[0]
    A, B = np.zeros((2 * n, 2 * n)), np.zeros(2 * n)
    C, D = np.zeros(2 * n), 1.0
    # Section i sees u_i = C_i s + D_i u (the previous section's output).
    c_in, d_in = np.zeros(2 * n), 1.0
    for i, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        k = 2 * i
        # y_i = b0 u_i + s1;  s1+ = b1 u_i - a1 y_i + s2;  s2+ = b2 u_i - a2 y_i
        c_out = b0 * c_in
        c_out[k] += 1.0
        d_out = b0 * d_in
        A[k] = (b1 * c_in) - a1 * c_out
        A[k, k + 1] += 1.0
        B[k] = b1 * d_in - a1 * d_out
        A[k + 1] = (b2 * c_in) - a2 * c_out
        B[k + 1] = b2 * d_in - a2 * d_out
        c_in, d_in = c_out, d_out
    C, D = c_in, d_in
    return A, B, C, D


@dataclass(frozen=True)
class ModalTruck:
    """The linear truck of each grid payload with the measurement's filters as further
    linear states (ISO 2631-1 Wd, Wd, Wk on seat x, y, z; ISO 2631-5 on seat z, the same
    sections as the full env's `sosfilt`), in modal coordinates z = V^-1 x: one complex
    multiply per state and physics step gives the truck, the weighted seat signals and
    the spine response together (no filter calls), and their free decay in closed form."""

    lin: linear_truck.LinearTruck
    lam: np.ndarray  # (K, n) eigenvalues of the discrete transition
    V: np.ndarray  # (K, n, n)
    Vinv: np.ndarray
    Bm: np.ndarray  # (K, n, n_in): V^-1 B for the inputs (`INPUTS_VERTICAL` or all six)
    Cm: np.ndarray  # (K, ny, n): C V
    D: np.ndarray  # (K, ny, n_in)

    @staticmethod
    def of(lin: linear_truck.LinearTruck, fs_hz: float, inputs: tuple[int, ...] = (2, 3, 4)) -> ModalTruck:
        """``inputs``: the columns of the linear truck's wrench (Fx, Fy, Fz, Mx, My, Mz) driven."""
        from hislo_env.measurement.vibration import spine_sos, weighting_sos

        inputs = list(inputs)
        n_in = len(inputs)
        chains = [
            (weighting_sos("Wd", fs_hz), 0),
            (weighting_sos("Wd", fs_hz), 1),
            (weighting_sos("Wk", fs_hz), 2),
        ]
        chains.append((spine_sos(fs_hz), 2))
        K, nx = lin.A.shape[0], lin.nx
        ny0 = lin.C.shape[1]
        nf = sum(2 * sos.shape[0] for sos, _ in chains)
        n = nx + nf
        A = np.zeros((K, n, n))
        B = np.zeros((K, n, n_in))
        C = np.zeros((K, ny0 + len(chains), n))
        D = np.zeros((K, ny0 + len(chains), n_in))
        A[:, :nx, :nx] = lin.A
        B[:, :nx] = lin.B[:, :, inputs]
        C[:, :ny0, :nx] = lin.C
        D[:, :ny0] = lin.D[:, :, inputs]
        at = nx
        for row, (sos, axis) in enumerate(chains):
            Af, Bf, Cf, Df = sos_state_space(sos)
            m = Af.shape[0]
            sl = slice(at, at + m)
            c_seat, d_seat = lin.C[:, axis], lin.D[:, axis][:, inputs]  # the seat signal it filters
            A[:, sl, sl] = Af
            A[:, sl, :nx] = Bf[None, :, None] * c_seat[:, None, :]
            B[:, sl] = Bf[None, :, None] * d_seat[:, None, :]
            C[:, ny0 + row, sl] = Cf
            C[:, ny0 + row, :nx] = Df * c_seat
            D[:, ny0 + row] = Df * d_seat
            at += m
        lam, V = np.linalg.eig(A)
        Vinv = np.linalg.inv(V)
        return ModalTruck(lin, lam, V, Vinv, Vinv @ B.astype(complex), C.astype(complex) @ V, D)

    def nearest(self, payload_kg: np.ndarray) -> np.ndarray:
        p = self.lin.payloads_kg
        return np.clip(np.rint((np.asarray(payload_kg) - p[0]) / (p[1] - p[0])).astype(int), 0, len(p) - 1)


def _runs(keys: np.ndarray) -> tuple[np.ndarray | None, list[tuple[int, int, int]]]:
    """``keys`` sorted into runs of equal values: (the stable sorting order, None if ``keys``
    are sorted already; (key, start, stop) of each run in that order). Per-key work on
    contiguous slices of the sorted rows needs no gathers and scatters per key."""
    if keys.size and np.all(keys[1:] >= keys[:-1]):
        order, sk = None, keys
    else:
        order = np.argsort(keys, kind="stable")
        sk = keys[order]
    cut = np.flatnonzero(sk[1:] != sk[:-1]) + 1
    starts = [0, *cut.tolist()]
    stops = [*cut.tolist(), keys.size]
    return order, [(int(sk[a]), a, b) for a, b in zip(starts, stops, strict=True)]


# The linear truck's inputs each landing model drives (columns of Fx, Fy, Fz, Mx, My, Mz).
INPUTS = {"vertical": (2, 3, 4), "slope": (0, 1, 2, 3, 4, 5)}


@lru_cache(maxsize=8)
def _linear_truck(
    cfg_key: tuple, step_kg: float, max_kg: float
) -> tuple[TruckModel, linear_truck.LinearTruck]:
    truck_name, ground, operator, simulation, material_name = cfg_key
    truck = TruckModel(TruckSetup.default(truck_name, ground, operator, simulation))
    material = loader.load("material", material_name)
    grid = np.arange(0.0, max_kg + step_kg, step_kg)
    lin = linear_truck.build(truck, grid, material.bulk_density_kg_per_m3, material.angle_of_repose_deg)
    return truck, lin


@lru_cache(maxsize=8)
def _truck_models(
    cfg_key: tuple, step_kg: float, max_kg: float, inputs: tuple[int, ...] = INPUTS["vertical"]
) -> tuple[TruckModel, ModalTruck]:
    truck, lin = _linear_truck(cfg_key, step_kg, max_kg)
    return truck, ModalTruck.of(lin, 1.0 / lin.timestep_s, inputs)


class ConePile:
    """The heap as one cone at a slope, cut by the body's floor rectangle: height at a
    point from the heap's bulk volume (m^3) and its centre (truck frame)."""

    def __init__(
        self, x_range: tuple[float, float], half_width_m: float, centre_x_m: float, repose_deg: float
    ):
        self.slope = float(np.tan(np.radians(repose_deg)))
        self.x_range, self.half_width_m = x_range, half_width_m
        xs = np.linspace(x_range[0], x_range[1], 121)
        ys = np.linspace(-half_width_m, half_width_m, 81)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        rho = np.hypot(gx - centre_x_m, gy).ravel()
        cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
        self.apex_m = np.linspace(0.0, 12.0, 600)
        self.volume_m3 = np.array([np.maximum(h - self.slope * rho, 0.0).sum() * cell for h in self.apex_m])

    def apex(self, volume_m3: np.ndarray) -> np.ndarray:
        return np.interp(volume_m3, self.volume_m3, self.apex_m)

    def height(self, apex_m: np.ndarray, centre: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Heap height over the floor at (x, y); ``apex_m`` and ``centre`` broadcast against them."""
        rho = np.hypot(x - centre[..., 0], y - centre[..., 1])
        return np.maximum(apex_m - self.slope * rho, 0.0)

    def under_rectangle(
        self, apex_m: np.ndarray, centre: np.ndarray, rect_centre: np.ndarray, half: np.ndarray
    ):
        """Highest heap point under axis-aligned rectangles."""
        d = np.maximum(np.abs(rect_centre - centre) - half, 0.0)
        return np.maximum(apex_m - self.slope * np.hypot(d[..., 0], d[..., 1]), 0.0)


@dataclass
class BatchReport:
    """What one control step did, per env (arrays over the stepped envs)."""

    duration_s: np.ndarray
    over_truck_s: np.ndarray
    spilled_kg: np.ndarray
    terminated: np.ndarray
    forced_release: np.ndarray


class FastLoadingSim:
    """``n_envs`` reduced-order loading cycles (arrays over envs, SI units)."""

    MAX_LUMPS = 900  # per pass: the pass mass over the smallest lump's (134 kg) is 746
    MAX_FLYING = 256
    MAX_PULSES = 256
    PERIOD_BLOCK = 10  # substeps per block of the closed-form control period (at most)
    PERIOD_BLAS_MIN = 12  # envs of one basis from which its period is BLAS products (`_periods`)

    def __init__(
        self,
        cfg: EnvConfig,
        fast: FastTierConfig,
        n_envs: int,
        record: bool = False,
        max_initial_payload_kg: float | None = None,
    ):
        """``max_initial_payload_kg`` (None: no initial payload) extends the linear
        truck's payload grid for episodes that start with material in the truck, and
        reports ``mass_initial_kg`` in the ledger."""
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self.cfg, self.fast, self.n = cfg, fast, int(n_envs)
        self.record = bool(record)
        self.material = loader.load("material", cfg.material)
        self.shovel = loader.load("shovel", cfg.shovel)
        self.track_initial = max_initial_payload_kg is not None
        max_kg = (
            cfg.n_passes * self.shovel.pass_mass_kg + fast.payload_step_kg + (max_initial_payload_kg or 0.0)
        )
        self.slope = fast.landing_model == "slope"
        self.placement = fast.door_model == "placement"
        self.n_in = len(INPUTS[fast.landing_model])
        # where the moments about x and y (Mx, My: the payload's correction) sit in the inputs
        self._moment_xy = [INPUTS[fast.landing_model].index(c) for c in (3, 4)]
        if self.slope:  # three pulses a lump, a roll's lasting a second or more
            self.MAX_PULSES = 4 * FastLoadingSim.MAX_PULSES
        self.truck, self.modal = _truck_models(
            (cfg.truck, cfg.ground, cfg.operator, cfg.simulation, cfg.material),
            fast.payload_step_kg,
            max_kg,
            INPUTS[fast.landing_model],
        )
        lin = self.modal.lin
        self.dt = lin.timestep_s
        self.n_sub = max(1, int(round(cfg.control_period_s / self.dt)))
        self.fs_hz = 1.0 / self.dt
        self.g = float(-self.truck.model.opt.gravity[2])
        geo = self.truck.setup.truck.geometry
        data = mujoco.MjData(self.truck.model)
        data.qpos[:] = self.truck.empty_qpos
        mujoco.mj_kinematics(self.truck.model, data)
        self.floor_z_m = float(data.site("body_floor_center").xpos[2])
        # The slope landing's lever arms reach up from the body's floor to the heap: the floor's
        # height in each grid payload's static pose, where the wrench point is taken (the body
        # sinks 0.15 m between 0 and 200 t; the vertical model's arms are horizontal only).
        self._floor_z_grid = self._floor_heights(data) if self.slope else None
        self.dipper_limits = Dipper(self.shovel, self.material, self.floor_z_m)  # the same checks and limits
        self.pile_max_height_m = geo.body_side_top_z_m - geo.body_floor_z_m + self.material.max_diameter_m
        self.heap_centre_x_m = self.truck.layout.payload_cg_x_m
        self.cone = ConePile(
            (geo.body_tail_x_m, geo.body_headboard_x_m),
            geo.body_inside_width_m / 2,
            self.heap_centre_x_m,
            fast.pile_repose_deg,
        )
        # Each env's material (domain randomisation changes it per episode, `reset_envs`).
        self.env_material = [self.material] * self.n
        self.min_lump_kg = np.full(self.n, self._min_lump_kg(self.material))
        self.bulk_density = np.full(self.n, self.material.bulk_density_kg_per_m3)
        self.door_half = np.array([self.shovel.door_length_m, self.shovel.door_width_m]) / 2
        self._spill_coef = (
            fast.spill_logit_intercept,
            fast.spill_logit_per_body_t,
            fast.spill_logit_per_forward_m,
            fast.spill_logit_per_radius_m,
        )
        self.out_idx = _ALL if self.record else _HOT
        # Columns of the outputs computed at every step (all of them when recording).
        where = {int(o): i for i, o in enumerate(self.out_idx)}
        self._c_seat = np.array([where[0], where[1], where[2]])
        self._c_cab, self._c_stroke = where[_CAB_Z], where[_STROKE]
        self._c_w = np.array([where[_W], where[_W + 1], where[_W + 2]])
        self._c_spine = where[_SPINE]
        self._c_need = np.append(self._c_w, self._c_spine)
        self._c_ring = np.append(self._c_need, self._c_seat[2])  # + seat z: the settled test
        self._all_out = np.arange(self.out_idx.size)
        # Per-basis products in the layout the step's matrix products want (contiguous).
        self._BmT = np.ascontiguousarray(self.modal.Bm.transpose(0, 2, 1))  # (K, n_in, n)
        self._CmT = np.ascontiguousarray(self.modal.Cm[:, self.out_idx].transpose(0, 2, 1))  # (K, n, n_out)
        self._DT = np.ascontiguousarray(self.modal.D[:, self.out_idx].transpose(0, 2, 1))  # (K, n_in, n_out)
        self._tables: dict[int, tuple[np.ndarray, ...]] = {}
        # The same tables of every basis side by side, for the compiled period (`_kernels`);
        # a basis's are filled when first built (the zeros are not touched before).
        K, nx = self.modal.lam.shape
        # substeps per block of the closed-form period: the largest divisor of n_sub up to 10
        self._block = max(d for d in range(1, min(self.n_sub, self.PERIOD_BLOCK) + 1) if self.n_sub % d == 0)
        L, n_out = self._block, self.out_idx.size
        # G by conjugate pairs (`_kernels.period`, `_pair_rows`): 2 rows a pair, 1 a real mode
        self._G_pairs = np.zeros((K, 2 * nx, L * n_out))
        self._g_rows = np.zeros((K, 2 * nx), dtype=np.int64)
        self._g_partner = np.full((K, 2 * nx), -1, dtype=np.int64)
        self._g_imag = np.zeros((K, 2 * nx), dtype=np.bool_)
        self._g_n_rows = np.zeros(K, dtype=np.int64)
        self._T_all = np.zeros((K, self.n_in * L, L * n_out))
        self._E_all = np.zeros((K, self.n_in * L, 2 * nx))
        self._lam_l_all = np.zeros((K, nx), dtype=complex)
        # the tables as `_kernels.period` takes them (filled in place, basis by basis)
        self._period_args = (
            self._G_pairs, self._g_rows, self._g_partner, self._g_imag, self._g_n_rows,
            self._T_all, self._E_all, self._lam_l_all,
        )  # fmt: skip
        self._built = np.zeros(K, dtype=bool)
        # V^T and V^-T of each basis, real and imaginary parts apart, for the compiled rebase
        # (filled when a basis is first left or entered)
        self._VT, self._VinvT = np.zeros((2, K, nx, nx)), np.zeros((2, K, nx, nx))
        self._v_built = np.zeros(K, dtype=bool)
        # V^-1's columns of the pose coordinates, transposed: a static pose change in modal form
        self._VinvT_q = np.ascontiguousarray(self.modal.Vinv[:, :, : self.modal.lin.nv].transpose(0, 2, 1))
        self._ring: dict[int, SimpleNamespace] = {}
        self.seat_meter = BatchWeighting(self.fs_hz, self.n, ("Wd", "Wd", "Wk"), HEALTH_K)
        self.spine = BatchSpineDose(self.fs_hz, self.n)
        self.rngs = [np.random.default_rng(k) for k in range(self.n)]
        self._alloc()
        self.reset_envs(np.arange(self.n), self.rngs)

    def _floor_heights(self, data: mujoco.MjData) -> np.ndarray:
        """World height (m) of the body floor's centre in the static pose of every grid payload."""
        lin, m = self.modal.lin, self.truck.model
        out = np.empty(lin.payloads_kg.size)
        site = m.site("body_floor_center").id
        for k in range(out.size):
            q = self.truck.empty_qpos.copy()
            mujoco.mj_integratePos(m, q, lin.q_static[k], 1.0)
            data.qpos[:] = q
            mujoco.mj_kinematics(m, data)
            out[k] = data.site_xpos[site, 2]
        return out

    def _min_lump_kg(self, mat) -> float:
        """The smallest lump's mass; a pass must fit in MAX_LUMPS of them."""
        kg = float(sphere_mass_kg(mat.min_diameter_m, mat.particle_density_kg_per_m3))
        if self.shovel.pass_mass_kg / kg > self.MAX_LUMPS:
            raise ValueError(
                f"particle_density_kg_per_m3 = {mat.particle_density_kg_per_m3!r}: a pass of "
                f"{self.shovel.pass_mass_kg:g} kg could need more than the fast tier's {self.MAX_LUMPS} lumps"
            )
        return kg

    # ------------------------------------------------------------------ state
    def _alloc(self) -> None:
        n, K, F, Q = self.n, self.MAX_LUMPS, self.MAX_FLYING, self.MAX_PULSES
        nx = self.modal.lam.shape[1]
        z = np.zeros
        self.time_s, self.arrival_s, self.over_truck_s = z(n), z(n), z(n)
        self.fast_forward_s, self.loading_done_s = z(n), np.full(n, np.nan)
        self.pass_index, self.phase = z(n, dtype=int), z(n, dtype=int)
        self.present = z(n, dtype=bool)
        self.height_m, self.rate_kg_per_s, self.spot_m = z(n), z(n), z((n, 2))
        self.door_kg, self.dipper_kg = z(n), z(n)
        self.lump_m, self.lump_r, self.lump_cum = z((n, K)), z((n, K)), np.full((n, K), np.inf)
        self.lump_off, self.lump_u = z((n, K, 2)), z((n, K))
        self.next_lump = z(n, dtype=int)
        self.last_launch_s = np.full(n, -np.inf)
        # ``door_model: placement``: each pass's stream of door draws and the attempts made on it
        self.door_key, self.door_attempts = z(n, dtype=np.uint64), z(n, dtype=np.int64)
        self.f_on = z((n, F), dtype=bool)
        self.f_m, self.f_r, self.f_x, self.f_y, self.f_z0, self.f_vz0, self.f_t0 = (
            z((n, F)) for _ in range(7)
        )
        self.f_u = z((n, F))
        self.f_head = z(n, dtype=int)
        self.p_on = z((n, Q), dtype=bool)
        self.p_t, self.p_j, self.p_tau, self.p_x, self.p_y = (z((n, Q)) for _ in range(5))
        self.p_head = z(n, dtype=int)
        # the slope landing's pulses (`_push_pulses`): unit direction of the impulse on the
        # body, height of its point, and whether it is a roll's constant force (p_tau long)
        self.p_dir, self.p_z, self.p_box = z((n, Q, 3)), z((n, Q)), z((n, Q), dtype=bool)
        self.dug_kg, self.body_kg, self.spilled_kg, self.initial_kg = z(n), z(n), z(n), z(n)
        self.heap_m3, self.heap_centre = z(n), np.tile([self.heap_centre_x_m, 0.0], (n, 1))
        self.heap_moment = z((n, 2))  # sum of m (x, y) of the heap's lumps: its centre
        self.torque_fix = z((n, 2))  # moment (x, y) of the payload's offsets from the model heap
        self.z = z((n, nx), dtype=complex)
        self.stroke_static_m, self.wrench_point_m = z(n), z((n, 3))
        self.floor_static_z = np.full(n, self.floor_z_m)  # the body floor's height where wrench_point_m is
        self.q_static = z((n, self.modal.lin.nv))  # static pose at model_payload_kg (tangent space)
        self.basis = z(n, dtype=int)
        self.model_payload_kg = z(n)
        self.recent = z((n, max(1, int(round(1.0 / (self.n_sub * self.dt))))))
        self.recent_count = z(n, dtype=int)
        self.last_w_rms, self.last_cab_rms = z((n, 3)), z(n)
        self.last_seat_acc, self.last_seat_rms = z((n, 3)), z((n, 3))
        self.last_bed_n, self.last_peak_n, self.stroke_m = z(n), z(n), z(n)
        self.history: list[dict] = [dict(t=[], acc=[], w=[], bed=[]) for _ in range(n)] if self.record else []

    def reset_envs(
        self,
        idx: np.ndarray,
        rngs: list[np.random.Generator],
        materials: list | None = None,
        initial_payload_kg: np.ndarray | None = None,
    ) -> None:
        """Start new episodes in envs ``idx`` with their generators (one per env), and
        optionally their materials (MaterialConfig) and payloads already in the truck
        (kg, at rest: in the body's mass, the heap's volume and the static pose)."""
        idx = np.asarray(idx, dtype=int)
        for k, rng in zip(idx.tolist(), rngs, strict=True):
            self.rngs[k] = rng
        if materials is not None:
            for k, mat in zip(idx.tolist(), materials, strict=True):
                self.min_lump_kg[k] = self._min_lump_kg(mat)
                self.env_material[k] = mat
                self.bulk_density[k] = mat.bulk_density_kg_per_m3
        for arr in (
            self.time_s,
            self.arrival_s,
            self.over_truck_s,
            self.fast_forward_s,
            self.door_kg,
            self.dipper_kg,
            self.rate_kg_per_s,
            self.dug_kg,
            self.body_kg,
            self.spilled_kg,
            self.heap_m3,
            self.model_payload_kg,
            self.initial_kg,
            self.last_cab_rms,
            self.last_bed_n,
            self.last_peak_n,
        ):
            arr[idx] = 0.0
        self.loading_done_s[idx] = np.nan
        self.pass_index[idx] = 0
        self.phase[idx] = DUMPING
        self.f_on[idx] = False
        self.p_on[idx] = False
        self.f_head[idx] = 0
        self.p_head[idx] = 0
        self.heap_moment[idx] = 0.0
        self.heap_centre[idx] = (self.heap_centre_x_m, 0.0)
        self.torque_fix[idx] = 0.0
        self.z[idx] = 0.0
        self.basis[idx] = 0
        self.recent[idx] = 0.0
        self.recent_count[idx] = 0
        for arr in (self.last_w_rms, self.last_seat_acc, self.last_seat_rms):
            arr[idx] = 0.0
        self.stroke_m[idx] = self.modal.lin.y_static[0, linear_truck.SEAT_STROKE]
        if initial_payload_kg is not None:
            p = np.asarray(initial_payload_kg, dtype=float)
            if np.any(p > self.modal.lin.payloads_kg[-1] - self.cfg.n_passes * self.shovel.pass_mass_kg):
                raise ValueError(
                    f"initial_payload_kg = {p.max()!r} is beyond the linear truck's payload grid "
                    "(max_initial_payload_kg of FastLoadingSim)"
                )
            self.initial_kg[idx] = self.body_kg[idx] = self.model_payload_kg[idx] = p
            self.heap_m3[idx] = p / self.bulk_density[idx]
            self.heap_moment[idx, 0] = p * self.heap_centre_x_m
            self.basis[idx] = self.modal.nearest(p)
        self._set_static(idx)
        if initial_payload_kg is not None:
            self.stroke_m[idx] = self.stroke_static_m[idx]
        self.seat_meter.reset(idx)
        self.spine.reset(idx)
        if self.record:
            for k in idx.tolist():
                self.history[k] = dict(t=[], acc=[], w=[], bed=[])
        self._arrive(idx)

    def _arrive(self, idx: np.ndarray) -> None:
        """A full dipper arrives over each of ``idx`` at the top height, door shut; the
        pass's randomness is drawn from the env's own generator."""
        sh, K, ne = self.shovel, self.MAX_LUMPS, idx.size
        # Each env's draws from its own generator, in the order the pass uses them; the
        # arithmetic on them below is elementwise (the same floats as env by env).
        u_spot, gauss = np.empty((ne, 2)), np.empty((ne, K))
        u_off, u_lump = np.empty((ne, K, 2)), np.empty((ne, K))
        mats = [self.env_material[k] for k in idx.tolist()]
        for j, k in enumerate(idx.tolist()):
            rng = self.rngs[k]
            u_spot[j] = rng.uniform(-1, 1, size=2)
            gauss[j] = rng.standard_normal(K)
            u_off[j] = rng.uniform(-1.0, 1.0, size=(K, 2))
            u_lump[j] = rng.uniform(size=K)
            if self.placement:  # drawn last: the lumps are the same with either door model
                self.door_key[k] = rng.integers(0, 2**64, dtype=np.uint64, endpoint=False)

        def col(name):
            return np.array([getattr(mat, name) for mat in mats], dtype=float)[:, None]

        rho = col("particle_density_kg_per_m3")
        self.spot_m[idx] = np.array([self.heap_centre_x_m, 0.0]) + sh.spot_noise_m * u_spot
        d = np.clip(
            col("median_diameter_m") * col("geometric_std") ** gauss,
            col("min_diameter_m"),
            col("max_diameter_m"),
        )
        m = sphere_mass_kg(d, rho)
        cum = np.cumsum(m, axis=1)
        # The lump after which less than the smallest lump would be left takes the rest.
        rows = np.arange(ne)
        last = np.argmax(sh.pass_mass_kg - cum < self.min_lump_kg[idx][:, None], axis=1)
        m[rows, last] = sh.pass_mass_kg - np.where(last > 0, cum[rows, np.maximum(last - 1, 0)], 0.0)
        after = np.arange(K)[None, :] > last[:, None]
        m[after] = 0.0
        cum = np.cumsum(m, axis=1)
        cum[rows, last] = sh.pass_mass_kg
        cum[after] = np.inf
        self.lump_m[idx], self.lump_cum[idx] = m, cum
        r = np.where(m > 0, (6.0 * m / (np.pi * rho)) ** (1.0 / 3.0) / 2.0, 0.0)
        self.lump_r[idx] = r
        half = np.maximum(self.door_half - r[:, :, None], 0.0)
        self.lump_off[idx] = half * u_off
        self.lump_u[idx] = u_lump
        self.next_lump[idx] = 0
        self.last_launch_s[idx] = -np.inf
        self.door_attempts[idx] = 0
        self.present[idx] = True
        self.height_m[idx] = self.dipper_limits.max_height_m
        self.rate_kg_per_s[idx] = 0.0
        self.door_kg[idx] = 0.0
        self.dipper_kg[idx] = sh.pass_mass_kg
        self.dug_kg[idx] += sh.pass_mass_kg
        self.arrival_s[idx] = self.time_s[idx]

    # -------------------------------------------------------------- measures
    def apex_m(self, idx) -> np.ndarray:
        return self.cone.apex(self.heap_m3[idx])

    def pile_under_door_m(self, idx) -> np.ndarray:
        return self.cone.under_rectangle(
            self.apex_m(idx), self.heap_centre[idx], self.spot_m[idx], self.door_half
        )

    def door_floor_limit_m(self, idx) -> np.ndarray:
        return self.pile_under_door_m(idx) + self.shovel.pile_clearance_m

    def airborne_kg(self, idx) -> np.ndarray:
        return np.where(self.f_on[idx], self.f_m[idx], 0.0).sum(axis=1)

    # -------------------------------------------------------------- stepping
    def step(self, idx: np.ndarray, rate_kg_per_s: np.ndarray, height_m: np.ndarray) -> BatchReport:
        """One control step of envs ``idx`` with SI commands (arrays over ``idx``)."""
        idx = np.asarray(idx, dtype=int)
        rate = np.asarray(rate_kg_per_s, dtype=float)
        height = np.asarray(height_m, dtype=float)
        max_rate = self.shovel.max_release_rate_kg_per_s
        if np.any(self.phase[idx] == DONE):
            raise RuntimeError("the episode is over: call reset()")
        if not np.all((rate >= 0.0) & (rate <= max_rate)):
            bad = rate[~((rate >= 0.0) & (rate <= max_rate))][0]
            raise ValueError(f"rate_kg_per_s = {bad!r} is outside [0, {max_rate:g}] kg/s")
        start = self.time_s[idx].copy()
        spilled_before = self.spilled_kg[idx].copy()
        forced = start - self.arrival_s[idx] >= self.cfg.pass_time_limit_s
        rate = np.where(forced, max_rate, rate)
        plan = self._plan(idx, rate, height)
        self._advance(idx, plan)
        self.over_truck_s[idx] += self.n_sub * self.dt
        peak = self.last_peak_n[idx].copy()
        terminated = np.zeros(idx.size, dtype=bool)
        empty = (self.dipper_kg[idx] <= 1e-9) & (self.next_lump[idx] >= 0)
        if np.any(empty):
            e = idx[empty]
            self.present[e] = False
            self.rate_kg_per_s[e] = 0.0
            last = self.pass_index[e] + 1 >= self.cfg.n_passes
            away, settle = e[~last], e[last]
            pass_time = self.time_s[e] - self.arrival_s[e]
            arrival = self.arrival_s[e] + pass_time + self.shovel.swing_dig_swing_s
            self.phase[away] = AWAY
            self.phase[settle] = SETTLING
            self.loading_done_s[settle] = self.time_s[settle]
            peak_e = self._idle(e, arrival[~last], self.time_s[settle] + self.cfg.settle_time_limit_s)
            pos = (
                np.searchsorted(idx, e)
                if np.all(np.diff(idx) > 0)
                else np.array([np.flatnonzero(idx == k)[0] for k in e])
            )
            peak[pos] = np.maximum(peak[pos], peak_e)
            if away.size:
                self.pass_index[away] += 1
                self.phase[away] = DUMPING
                self._arrive(away)
            self.phase[settle] = DONE
            terminated[np.isin(idx, settle)] = True
        self.last_peak_n[idx] = peak
        return BatchReport(
            duration_s=self.time_s[idx] - start,
            over_truck_s=np.full(idx.size, self.n_sub * self.dt),
            spilled_kg=self.spilled_kg[idx] - spilled_before,
            terminated=terminated,
            forced_release=forced,
        )

    def _plan(self, idx, rate_cmd, height_cmd) -> dict[str, np.ndarray]:
        """`Dipper.plan` for every env of ``idx`` at once (same arithmetic): the door's rate
        (kg/s), the dipper's height at each substep's start (m) and its speed (m/s), (m, n)
        each. Compiled (`_kernels.plan`) when numba is there; else `_plan_numpy` (its
        reference, the same floats)."""
        if _kernels.plan is None:
            return self._plan_numpy(idx, rate_cmd, height_cmd)
        sh, n, dt, lim = self.shovel, self.n_sub, self.dt, self.dipper_limits
        slew = sh.max_release_rate_kg_per_s / max(sh.door_opening_time_s, dt)
        rate, starts, speed = np.empty((idx.size, n)), np.empty((idx.size, n)), np.empty((idx.size, n))
        _kernels.plan(
            idx, rate_cmd, height_cmd, self.door_floor_limit_m(idx), self.rate_kg_per_s, self.height_m,
            self.door_kg, slew * dt, sh.hoist_speed_mps * dt, sh.pass_mass_kg, lim.min_height_m,
            lim.max_height_m, dt, rate, starts, speed,
        )  # fmt: skip
        return {"rate": rate, "height": starts, "speed": speed}

    def _plan_numpy(self, idx, rate_cmd, height_cmd) -> dict[str, np.ndarray]:
        """`_plan` in array form."""
        sh, n, dt = self.shovel, self.n_sub, self.dt
        slew = sh.max_release_rate_kg_per_s / max(sh.door_opening_time_s, dt)
        steps = np.arange(1, n + 1)
        r0 = self.rate_kg_per_s[idx][:, None]
        rate = r0 + np.clip(rate_cmd[:, None] - r0, -slew * dt * steps, slew * dt * steps)
        room = np.maximum(sh.pass_mass_kg - self.door_kg[idx], 0.0)[:, None]
        cum = np.cumsum(rate, axis=1) * dt
        rate = np.where(cum <= room, rate, np.maximum(0.0, room - (cum - rate * dt)) / dt)
        lim = self.dipper_limits
        target = np.clip(
            np.maximum(height_cmd, self.door_floor_limit_m(idx)), lim.min_height_m, lim.max_height_m
        )
        h0 = self.height_m[idx][:, None]
        move = np.clip(
            target[:, None] - h0, -sh.hoist_speed_mps * dt * steps, sh.hoist_speed_mps * dt * steps
        )
        ends = h0 + move
        starts = np.concatenate((h0, ends[:, :-1]), axis=1)
        self.rate_kg_per_s[idx] = rate[:, -1]
        self.height_m[idx] = ends[:, -1]
        return {"rate": rate, "height": starts, "speed": (ends - starts) / dt}

    def _launch(self, idx: np.ndarray, plan: dict[str, np.ndarray]) -> None:
        """Lumps whose mass the door lets through this step leave it (into free fall).
        Compiled (`_kernels.launch`) when numba is there and a control period has at most
        128 substeps (the kernel sums a period's mass as numpy does up to there); else
        `_launch_numpy` (its reference, the same floats). With ``door_model: placement`` the
        kernel's placement branch, else `_launch_placement_numpy` (the same floats)."""
        if _kernels.launch is None or self.n_sub > 128:
            return (
                self._launch_placement_numpy(idx, plan) if self.placement else self._launch_numpy(idx, plan)
            )
        ok = _kernels.launch(
            idx, plan["rate"], plan["height"], plan["speed"], self.time_s, self.door_kg, self.next_lump,
            self.lump_cum, self.lump_m, self.lump_r, self.lump_off, self.lump_u, self.last_launch_s,
            self.spot_m, self.bulk_density, self.fast.door_throughput_kg_per_s,
            self.shovel.max_release_rate_kg_per_s, self.dipper_limits.door_area_m2, self.floor_z_m,
            LUMP_GAP_M, self.dt, self.shovel.pass_mass_kg, self.dipper_kg, self.f_head, self.f_on,
            self.f_m, self.f_r, self.f_x, self.f_y, self.f_z0, self.f_vz0, self.f_t0, self.f_u,
            self.placement, self.door_key, self.door_attempts, self.door_half, self.g, DOOR_CANDIDATES,
            DOOR_RETRY_STEPS,
        )  # fmt: skip
        if not ok:
            raise RuntimeError("fast tier: more than MAX_FLYING lumps in flight in one env")

    def _launch_numpy(self, idx: np.ndarray, plan: dict[str, np.ndarray]) -> None:
        """`_launch` in array form."""
        n, dt = self.n_sub, self.dt
        rate = plan["rate"]
        before = self.door_kg[idx][:, None] + np.concatenate(
            (np.zeros((idx.size, 1)), np.cumsum(rate, axis=1)[:, :-1] * dt), axis=1
        )
        self.door_kg[idx] += rate.sum(axis=1) * dt
        # At most this many lumps leave one env's door in a control step (50 t/s x 0.1 s / 134 kg = 37).
        W = 64
        cols = self.next_lump[idx][:, None] + np.arange(W)
        cols = np.minimum(cols, self.MAX_LUMPS - 1)
        # (the lumps' entries of the envs' rows, without gathering the whole rows first)
        cum = self.lump_cum[idx[:, None], cols] * (1 - 1e-12)
        # the door has let through enough for them by the end of the step, in order
        valid = (before.max(axis=1)[:, None] >= cum) & (cols >= self.next_lump[idx][:, None])
        valid &= np.cumsum(~valid, axis=1) == 0
        count = valid.sum(axis=1)
        if not count.any():
            return
        W = int(count.max())  # the lumps after these do not leave in this step
        cols, cum, valid = cols[:, :W], cum[:, :W], valid[:, :W]
        sub = (before[:, None, :] < cum[:, :, None]).sum(axis=2)  # first substep with enough
        # The door cannot pass lumps faster than they clear its opening: lump k leaves at
        # t_k = max(release_k, t_(k-1) + m_k / throughput), i.e. (max-plus, per env)
        # t_k = S_k + max(t_last, cummax_j(release_j - S_j)) with S the cumulated m / throughput.
        t0 = self.time_s[idx][:, None]
        m_w = self.lump_m[idx[:, None], cols]
        S = np.cumsum(m_w / self.fast.door_throughput_kg_per_s, axis=1)
        release = t0 + sub * dt
        t_k = S + np.maximum(self.last_launch_s[idx][:, None], np.maximum.accumulate(release - S, axis=1))
        sub = np.ceil((t_k - t0) / dt - 1e-9).astype(int)
        valid &= sub < n
        valid &= np.cumsum(~valid, axis=1) == 0
        count = valid.sum(axis=1)
        if not count.any():
            return
        rows, js = np.nonzero(valid)
        env = idx[rows]
        lump = cols[rows, js]
        s = sub[rows, js]
        self.last_launch_s[env] = t_k[rows, js]  # rows ascend: each env ends with its last launch
        slot = (self.f_head[env] + np.arange(rows.size) - np.searchsorted(rows, rows)) % self.MAX_FLYING
        xy = self.spot_m[env] + self.lump_off[env, lump]
        self._take_off(env, slot, lump, xy[:, 0], xy[:, 1], plan, rows, s)
        m = self.lump_m[env, lump]
        self.f_head[idx] = (self.f_head[idx] + count) % self.MAX_FLYING
        self.next_lump[idx] += count
        np.subtract.at(self.dipper_kg, env, m)  # (env repeats: a plain -= would count each env once)
        np.maximum(self.dipper_kg, 0.0, out=self.dipper_kg)
        done = self.next_lump[idx] > 0
        done &= self.lump_cum[idx, np.maximum(self.next_lump[idx] - 1, 0)] >= self.shovel.pass_mass_kg
        self.dipper_kg[idx[done]] = 0.0

    def _launch_placement_numpy(self, idx: np.ndarray, plan: dict[str, np.ndarray]) -> None:
        """`_launch` with ``door_model: placement``, the full env's door (`LoadingSim._events`,
        `_launch`), env by env. A lump is due at the first substep at whose start the door has let its mass
        through. It then takes the first of DOOR_CANDIDATES random places in the opening (the
        lump inside it) whose centre, at the door height less its radius and LUMP_GAP_M, is
        more than LUMP_GAP_M from every lump in flight (their free fall at that substep); with
        none free it tries again DOOR_RETRY_STEPS substeps later, and from the next control
        period's first substep. The door's throughput is what this lets through: it falls
        when the stream is slow to clear the opening (low rates leave the door slowly) and
        door_throughput_kg_per_s is not used. The full env also keeps the door's places free
        of lumps in its physics (a heap risen to the door, lumps bouncing up): not modelled."""
        n, dt, g = self.n_sub, self.dt, self.g
        rate, height = plan["rate"], plan["height"]
        for e, k in enumerate(idx.tolist()):
            before = self.door_kg[k] + np.concatenate(([0.0], np.cumsum(rate[e])[:-1] * dt))
            self.door_kg[k] += rate[e].sum() * dt
            top, nl, t0, s_from, count = before.max(), int(self.next_lump[k]), self.time_s[k], 0, 0
            for j in range(64):
                col = min(nl + j, self.MAX_LUMPS - 1)
                cum = self.lump_cum[k, col] * (1 - 1e-12)
                if not (top >= cum and col >= nl):
                    break
                s = max(int((before < cum).sum()), s_from)
                rk = self.lump_r[k, col]
                half = np.maximum(self.door_half - rk, 0.0)
                place = None
                while s < n:
                    t = t0 + s * dt
                    cz = self.floor_z_m + height[e, s] - rk - LUMP_GAP_M
                    u = door_uniforms(
                        int(self.door_key[k]),
                        int(self.door_attempts[k]) * 2 * DOOR_CANDIDATES,
                        2 * DOOR_CANDIDATES,
                    ).reshape(DOOR_CANDIDATES, 2)
                    self.door_attempts[k] += 1
                    xy = self.spot_m[k] + half * u
                    on = self.f_on[k]
                    tau = t - self.f_t0[k, on]
                    fz = self.f_z0[k, on] + self.f_vz0[k, on] * tau - 0.5 * g * tau * tau
                    d = np.sqrt(
                        (xy[:, None, 0] - self.f_x[k, on]) ** 2 + (xy[:, None, 1] - self.f_y[k, on]) ** 2
                        + (cz - fz) ** 2
                    )  # fmt: skip
                    clear = np.all(d > self.f_r[k, on] + rk + LUMP_GAP_M, axis=1)
                    if clear.any():
                        place = xy[int(np.argmax(clear))]
                        break
                    s += DOOR_RETRY_STEPS
                if place is None:
                    break
                s_from = s
                slot = (self.f_head[k] + count) % self.MAX_FLYING
                self._take_off(k, slot, col, place[0], place[1], plan, e, s)
                self.dipper_kg[k] -= self.lump_m[k, col]
                count += 1
            if count == 0:
                continue
            self.f_head[k] = (self.f_head[k] + count) % self.MAX_FLYING
            self.next_lump[k] = nl + count
            self.dipper_kg[k] = max(self.dipper_kg[k], 0.0)
            if self.lump_cum[k, max(nl + count - 1, 0)] >= self.shovel.pass_mass_kg:
                self.dipper_kg[k] = 0.0

    def _take_off(self, env, slot, lump, x, y, plan: dict[str, np.ndarray], row, s) -> None:
        """Lumps ``lump`` of envs ``env`` (arrays of them, or one) leave the door at substep
        ``s`` of their plan's row ``row``, at (x, y), into flight slots ``slot``: from the door
        height less their radius and LUMP_GAP_M, with the hoist's vertical speed less the
        stream's exit speed (the commanded rate through the part of the door's area it opens,
        as `_kernels._launch`). Both numpy forms of the launch end here."""
        if np.any(self.f_on[env, slot]):
            raise RuntimeError("fast tier: more than MAX_FLYING lumps in flight in one env")
        rate = plan["rate"][row, s]
        r = self.lump_r[env, lump]
        phi = (rate / self.shovel.max_release_rate_kg_per_s) ** 0.4
        exit_speed = np.where(
            phi > 0,
            rate / (self.bulk_density[env] * np.maximum(phi, 1e-12) * self.dipper_limits.door_area_m2),
            0.0,
        )
        self.f_on[env, slot] = True
        self.f_m[env, slot], self.f_r[env, slot] = self.lump_m[env, lump], r
        self.f_x[env, slot], self.f_y[env, slot] = x, y
        self.f_z0[env, slot] = self.floor_z_m + plan["height"][row, s] - r - LUMP_GAP_M
        self.f_vz0[env, slot] = plan["speed"][row, s] - exit_speed
        self.f_t0[env, slot] = self.time_s[env] + s * self.dt
        self.f_u[env, slot] = self.lump_u[env, lump]

    def _land(self, idx: np.ndarray) -> tuple[np.ndarray, ...]:
        """Lumps in flight that reach the material under them this step: (env rows, slots,
        landing times, impact speeds, heap heights under them). Compiled (`_kernels.land`)
        when numba is there; else `_land_numpy` (its reference)."""
        if _kernels.land is None:
            return self._land_numpy(idx)
        t0 = self.time_s[idx]
        return _kernels.land(
            idx, t0, t0 + self.n_sub * self.dt, self.f_on, self.f_x, self.f_y, self.f_z0, self.f_vz0,
            self.f_t0, self.f_r, self.apex_m(idx), self.heap_centre[idx], self.cone.slope,
            self.floor_z_m, self.g,
        )  # fmt: skip

    def _land_numpy(self, idx: np.ndarray) -> tuple[np.ndarray, ...]:
        """`_land` in array form."""
        rows, slots = np.nonzero(self.f_on[idx])
        if not rows.size:
            return (np.zeros(0, int),) * 2 + (np.zeros(0),) * 3
        env = idx[rows]
        t0 = self.time_s[env]
        t1 = t0 + self.n_sub * self.dt
        x, y = self.f_x[env, slots], self.f_y[env, slots]
        # (the apex per env, then per lump: np.interp elementwise, the same floats)
        h = self.cone.height(self.apex_m(idx)[rows], self.heap_centre[env], x, y)
        zc = self.floor_z_m + h + self.f_r[env, slots]
        z0, vz0, tl0 = self.f_z0[env, slots], self.f_vz0[env, slots], self.f_t0[env, slots]
        g = self.g
        drop = np.maximum(z0 - zc, 0.0)
        tau = (vz0 + np.sqrt(vz0 * vz0 + 2.0 * g * drop)) / g
        t_land = np.maximum(tl0 + tau, t0)
        # speed at landing; a heap risen above a lump's path stops it where it is now
        dt_now = np.maximum(t_land - tl0, 0.0)
        v = np.abs(vz0 - g * dt_now)
        hit = t_land < t1
        return rows[hit], slots[hit], t_land[hit], v[hit], h[hit]

    def _advance(self, idx: np.ndarray, plan: dict[str, np.ndarray] | None) -> None:
        """One control period of physics for envs ``idx`` (door shut when ``plan`` is None)."""
        n, dt, g, fast = self.n_sub, self.dt, self.g, self.fast
        m_env = idx.size
        t0 = self.time_s[idx]
        if plan is not None:
            self._launch(idx, plan)
        rows, slots, t_land, v, h = self._land(idx)
        env = idx[rows]
        mass = self.f_m[env, slots]
        x, y = self.f_x[env, slots], self.f_y[env, slots]
        if fast.spill_model == "logistic":
            # (the body's material before this step's landings join it: they land in this step)
            p_spill = spill_probability(
                self._spill_coef, self.body_kg[env], x - self.heap_centre_x_m, self.f_r[env, slots]
            )
        else:
            p_spill = np.clip(fast.spill_fraction + fast.spill_per_mps * v, 0.0, 1.0)
        spill = self.f_u[env, slots] < p_spill
        rest = ~spill
        if self.slope:
            # the lumps then lie where they stopped
            x, y, w, f_sensor = self._slope_load(idx, t0, rows, env, slots, t_land, v, h, mass, x, y, spill)
        else:
            w, f_sensor = self._vertical_load(idx, t0, rows, env, slots, t_land, v, h, mass, x, y, rest)
        # The linear truck over the whole control period in closed form (output before each
        # step's update, as MuJoCo's sensors): y_s = Re(C lambda^s z0) + sum_j<s H_(s-1-j) w_j
        # + D w_s, z_n = lambda^n z0 + sum_j lambda^(n-1-j) B w_j, per basis with its tables.
        Y = self._periods(idx, w.reshape(m_env, n * self.n_in))
        Y = Y.reshape(m_env, n, self.out_idx.size)
        self._outputs(idx, Y, f_sensor)
        weighted = Y[:, :, self._c_w].transpose(1, 0, 2)
        self.seat_meter.accumulate(weighted, records=idx)
        self.spine.accumulate(Y[:, :, self._c_spine].T, records=idx)
        if self.record:
            for j, kk in enumerate(idx.tolist()):
                hist = self.history[kk]
                hist["t"].append(t0[j] + dt * np.arange(n))
                hist["acc"].append(Y[j, :, :18].reshape(n, 6, 3))
                hist["w"].append(weighted[:, j])
                hist["bed"].append(f_sensor[j])
        self.time_s[idx] = t0 + n * dt
        # Landed lumps: spilled ones leave the ledger's body, the rest join the payload.
        if rows.size and _kernels.settle is not None:
            _kernels.settle(
                idx, rows, mass, x, y, spill, self.bulk_density, self.heap_centre_x_m, g,
                self.spilled_kg, self.body_kg, self.heap_m3, self.heap_moment, self.torque_fix,
            )  # fmt: skip
            self._heap_moved(np.unique(env[rest]))
        elif rows.size:
            sp = spill
            np.add.at(self.spilled_kg, env[sp], mass[sp])
            re = env[rest]
            mr = mass[rest]
            np.add.at(self.body_kg, re, mr)
            np.add.at(self.heap_m3, re, mr / self.bulk_density[re])
            np.add.at(self.heap_moment[:, 0], re, mr * x[rest])
            np.add.at(self.heap_moment[:, 1], re, mr * y[rest])
            # Its weight now acts at the model heap's centre: keep the moment of the offset.
            np.add.at(self.torque_fix[:, 0], re, -(y[rest] - 0.0) * mr * g)
            np.add.at(self.torque_fix[:, 1], re, (x[rest] - self.heap_centre_x_m) * mr * g)
            self._heap_moved(np.unique(re))

    def _vertical_load(self, idx, t0, rows, env, slots, t_land, v, h, mass, x, y, rest):
        """``landing_model: vertical`` (GentleDumpFast-v2's): each landing's vertical pulse
        (1 + e) m v starts, and the load over the period's substeps on the truck's three
        inputs (Fz, Mx, My; the payload's moment correction in) and the sensed bed force."""
        fast = self.fast
        # New contact pulses (compiled when numba is there: the same values).
        if rows.size and _kernels.start_pulses is not None:
            ok = _kernels.start_pulses(
                idx, rows, slots, t_land, v, h, mass, x, y, fast.restitution,
                fast.material_contact_height_m, fast.material_timeconst_s, fast.steel_timeconst_s,
                self.f_on, self.p_head, self.p_on, self.p_t, self.p_j, self.p_tau, self.p_x, self.p_y,
            )  # fmt: skip
            if not ok:
                raise RuntimeError("fast tier: more than MAX_PULSES contact pulses in one env")
        elif rows.size:
            self.f_on[env, slots] = False
            tau = np.where(
                h >= fast.material_contact_height_m, fast.material_timeconst_s, fast.steel_timeconst_s
            )
            order = np.argsort(rows, kind="stable")
            rk = rows[order]
            pslot = (self.p_head[env[order]] + np.arange(rk.size) - np.searchsorted(rk, rk)) % self.MAX_PULSES
            pe = env[order]
            if np.any(self.p_on[pe, pslot]):
                raise RuntimeError("fast tier: more than MAX_PULSES contact pulses in one env")
            self.p_on[pe, pslot] = True
            self.p_t[pe, pslot] = t_land[order]
            self.p_j[pe, pslot] = (1.0 + fast.restitution) * mass[order] * v[order]
            self.p_tau[pe, pslot] = tau[order]
            self.p_x[pe, pslot], self.p_y[pe, pslot] = x[order], y[order]
            np.add.at(self.p_head, pe, 1)
            self.p_head[idx] %= self.MAX_PULSES
        fm = self._bed_forces(idx, t0, rows[rest], t_land[rest], mass[rest], x[rest], y[rest])
        f = fm[:, :, 0]
        f_sensor = fm[:, :, 3]
        w = np.empty((idx.size, self.n_sub, 3))
        w[:, :, 0] = -f
        w[:, :, 1:] = fm[:, :, 1:3] + self.torque_fix[idx][:, None, :]
        return w, f_sensor

    def _slope_load(self, idx, t0, rows, env, slots, t_land, v, h, mass, x, y, spill):
        """``landing_model: slope``: the landings on the heap's slope, the rolls and the stops
        (`_slope_pulses`), and the load over the period's substeps on all six inputs (the
        payload's moment correction in) and the sensed bed force; with where the lumps stop."""
        x, y = self._slope_pulses(env, slots, t_land, v, h, mass, x, y, spill)
        rest = ~spill
        fm = self._bed_wrench(idx, t0, rows[rest], t_land[rest], mass[rest], x[rest], y[rest])
        w = fm[:, :, :6].copy()
        w[:, :, self._moment_xy] += self.torque_fix[idx][:, None, :]
        return x, y, w, fm[:, :, 6]

    def _outputs(self, idx: np.ndarray, Y: np.ndarray, f_sensor: np.ndarray) -> None:
        """A control period's read-outs of envs ``idx`` from its outputs ``Y`` (m, n, n_out),
        whose seat stroke it makes absolute, and sensed bed force ``f_sensor`` (m, n): the
        r.m.s. over the period, the last values, the largest force and the recent seat z mean
        squares. Compiled (`_kernels.outputs`: one call instead of twenty small numpy
        calls per control period, which a one-env step pays in call overhead) when numba
        is there; else `_outputs_numpy` (its reference, the same to rounding)."""
        if _kernels.outputs is None or not Y.flags.c_contiguous:
            self._outputs_numpy(idx, Y, f_sensor)
            return
        _kernels.outputs(
            idx, Y, f_sensor, self._c_seat, self._c_cab, self._c_w, self._c_stroke, self.stroke_static_m,
            self.last_w_rms, self.last_seat_rms, self.last_cab_rms, self.last_seat_acc, self.last_bed_n,
            self.last_peak_n, self.stroke_m, self.recent, self.recent_count,
        )  # fmt: skip

    def _outputs_numpy(self, idx: np.ndarray, Y: np.ndarray, f_sensor: np.ndarray) -> None:
        """`_outputs` in array form."""
        Y[:, :, self._c_stroke] += self.stroke_static_m[idx][:, None]
        seat = Y[:, :, self._c_seat]
        cab = Y[:, :, self._c_cab]
        weighted = Y[:, :, self._c_w]
        self.last_w_rms[idx] = np.sqrt(np.mean(weighted**2, axis=1))
        self.last_seat_rms[idx] = np.sqrt(np.mean(seat**2, axis=1))
        self.last_cab_rms[idx] = np.sqrt(np.mean(cab**2, axis=1))
        self.last_seat_acc[idx] = seat[:, -1]
        self.last_bed_n[idx] = f_sensor[:, -1]
        self.last_peak_n[idx] = f_sensor.max(axis=1)
        self.stroke_m[idx] = Y[:, -1, self._c_stroke]
        recent = self.recent[idx]
        recent[:, :-1] = recent[:, 1:]
        recent[:, -1] = self.last_seat_rms[idx, 2] ** 2
        self.recent[idx] = recent
        self.recent_count[idx] += 1

    def _heap_moved(self, changed: np.ndarray) -> None:
        """Envs ``changed`` have new material at rest: the heap's centre and the truck's
        static pose follow it."""
        if changed.size:
            held = self.body_kg[changed] > 0
            moved = changed[held]
            self.heap_centre[moved] = self.heap_moment[moved] / self.body_kg[moved][:, None]
            self._rebase(changed)

    def _bed_forces(self, idx, t0, rows, t_land, mass, x, y) -> np.ndarray:
        """(force, moment x, moment y) of the material on the body over each substep of envs
        ``idx`` (control period from ``t0``), and the force a contact sensor reads at each
        substep's start (column 3): (m, n_sub, 4). The contact pulses (their exact mean over the
        substep; those that end in it are switched off) and the weight of the lumps come to
        rest this step (env rows ``rows`` of ``idx``, landing times, masses, places). Compiled
        (`_kernels.bed_forces`) when numba is there; else `_bed_forces_numpy` (its reference)."""
        if _kernels.bed_forces is None:
            return self._bed_forces_numpy(idx, t0, rows, t_land, mass, x, y)
        fm = np.zeros((idx.size, self.n_sub, 4))
        _kernels.bed_forces(
            idx, t0, self.dt, self.n_sub, self.p_on, self.p_t, self.p_j, self.p_tau, self.p_x, self.p_y,
            self.wrench_point(idx), rows, t_land, mass, x, y, self.g, fm,
        )  # fmt: skip
        return fm

    def _bed_forces_numpy(self, idx, t0, rows, t_land, mass, x, y) -> np.ndarray:
        """`_bed_forces` in array form."""
        n, dt, m_env = self.n_sub, self.dt, idx.size
        # Vertical force of the material on the body over each substep: pulses (their exact
        # mean over the substep) and the weight of the lumps that came to rest.
        ts = t0[:, None] + dt * np.arange(n)  # substep starts
        wp = self.wrench_point(idx)
        # (force, moment x, moment y) of the material over each substep, and the force a
        # contact sensor reads at each substep's start (column 3). The truck is driven by the
        # means, which carry each pulse's impulse exactly; the bed force reported (info,
        # observation, peak) is the sampled one, as the full env's contact sensor reads
        # MuJoCo's contact force at the state of each physics step: a pulse's mean over the
        # substep it starts in is diluted by the part of the substep before the landing, so
        # the means' largest is about a quarter below the contact's peak.
        fm = np.zeros((m_env, n, 4))
        parts: list[tuple[np.ndarray, np.ndarray]] = []

        def add(r, px, py, force, sampled):
            rx = (px - wp[r, 0])[:, None]
            ry = (py - wp[r, 1])[:, None]
            parts.append((r, np.stack((force, -ry * force, rx * force, sampled), axis=2)))

        pr, ps = np.nonzero(self.p_on[idx])
        if pr.size:
            pe = idx[pr]
            tau = self.p_tau[pe, ps][:, None]
            mean, sampled = contact_pulse(
                ts[pr], self.p_t[pe, ps][:, None], tau, self.p_j[pe, ps][:, None], dt
            )
            add(pr, self.p_x[pe, ps], self.p_y[pe, ps], mean, sampled)
            ended = ts[pr, -1] + dt >= self.p_t[pe, ps] + 2.0 * tau[:, 0]
            self.p_on[pe[ended], ps[ended]] = False
        if rows.size:
            add(rows, x, y, *self._landed_weight(ts[rows], t_land, mass))
        if parts:
            fm = _sum_rows(
                np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]), m_env
            )
        return fm

    # ----------------------------------------------------------- slope landing
    def _slope_pulses(self, env, slots, t_land, v, h, mass, x, y, spill) -> tuple[np.ndarray, np.ndarray]:
        """`_slope_pulses_numpy` compiled (`_kernels.slope_pulses`, lump by lump: the same
        pulses, stored in another order of the slots) when numba is there."""
        if _kernels.slope_pulses is None:
            return self._slope_pulses_numpy(env, slots, t_land, v, h, mass, x, y, spill)
        fast = self.fast
        self.f_on[env, slots] = False
        xe, ye = np.empty_like(x), np.empty_like(y)
        if not env.size:
            return xe, ye
        ok = _kernels.slope_pulses(
            env, t_land, v, h, mass, x, y, spill, self.heap_centre, fast.restitution,
            fast.slope_speed_fraction, self.cone.slope, fast.material_contact_height_m,
            fast.material_timeconst_s, fast.steel_timeconst_s, self.cone.x_range[0],
            self.cone.x_range[1], self.cone.half_width_m, float(fast.roll_accel_mps2), self.p_head, self.p_on,
            self.p_t, self.p_j, self.p_tau, self.p_dir, self.p_x, self.p_y, self.p_z, self.p_box, xe, ye,
        )  # fmt: skip
        if not ok:
            raise RuntimeError("fast tier: more than MAX_PULSES contact pulses in one env")
        return xe, ye

    def _slope_pulses_numpy(
        self, env, slots, t_land, v, h, mass, x, y, spill
    ) -> tuple[np.ndarray, np.ndarray]:
        """``landing_model: slope``: the pulses of the lumps landing this period (envs ``env``,
        flight ``slots``, impact speeds ``v``, heap heights ``h`` under them), and where
        each comes to rest (x, y; truck frame).

        A lump that lands on material (the heap ``material_contact_height_m`` high or more)
        meets the cone's slope theta (``pile_repose_deg``), whose outward normal leans away
        from the heap's centre. Its normal velocity v cos(theta) is reversed to ``e`` of it
        (``restitution``) and it keeps a fraction kappa (``slope_speed_fraction``) of its
        velocity along the slope, v sin(theta): 5/7 for a sphere that rolls without slipping
        (the friction this takes, 2/7 tan(theta) / (1 + e) of the normal impulse, is within
        lump-on-lump friction), less when friction and rolling resistance hold it back. So
        the body receives, as a contact pulse of the material's time constant at the
        landing point,

            J = m v (-(e + kappa) sin(theta) cos(theta) h_out, -(1 + e cos^2(theta) - kappa sin^2(theta)))

        (h_out the outward horizontal unit vector; on the bare floor, and at the apex,
        theta = 0: GentleDumpFast-v2's vertical (1 + e) m v). The lump then rolls down the
        slope from u0 = kappa v sin(theta), accelerating at ``roll_accel_mps2`` along it
        (negative: slowing), until it stops, reaches the floor (h / sin(theta) of slope) or
        the body's wall: while it rolls, the body feels the constant force -m a t (t the
        downhill tangent; a box pulse at the path's middle), and where it stops the lump's
        momentum m u1 t (a contact pulse). What the lump gives the body adds up to its own
        momentum m v plus its bounce's. A lump that spills leaves after its landing pulse;
        with kappa = 0 and a <= 0 a lump stays where it lands. Its weight rests where it
        stops, from the landing on (`_bed_wrench_numpy`, `_settle`): an approximation for the
        second or so it rolls, as is the heap's centre moving with it. The pulses' heights
        (``p_z``) are above the body's floor."""
        fast = self.fast
        self.f_on[env, slots] = False
        if not env.size:
            return x, y
        e, kappa = fast.restitution, fast.slope_speed_fraction
        cos = 1.0 / np.sqrt(1.0 + self.cone.slope**2)
        sin = self.cone.slope * cos
        d = np.column_stack((x, y)) - self.heap_centre[env]
        rho = np.hypot(d[:, 0], d[:, 1])
        slope = (h >= fast.material_contact_height_m) & (rho > 1e-6)
        hx = np.where(slope, d[:, 0] / np.where(slope, rho, 1.0), 0.0)
        hy = np.where(slope, d[:, 1] / np.where(slope, rho, 1.0), 0.0)
        mv = mass * v
        jh = np.where(slope, -(e + kappa) * sin * cos, 0.0) * mv
        jz = -np.where(slope, 1.0 + e * cos**2 - kappa * sin**2, 1.0 + e) * mv
        tau = np.where(h >= fast.material_contact_height_m, fast.material_timeconst_s, fast.steel_timeconst_s)
        no = np.zeros(env.size, dtype=bool)
        # (the pulses' heights are above the body's floor, `_bed_wrench_numpy`: h at the landing)
        parts = [(env, t_land, np.column_stack((jh * hx, jh * hy, jz)), tau, x, y, h, no)]
        # the roll, of the lumps on the slope that stay in the body
        r = np.flatnonzero(slope & ~spill)
        xe, ye = x.copy(), y.copy()
        if r.size:
            u0 = kappa * v[r] * sin
            lo_x, hi_x = self.cone.x_range
            half_y = self.cone.half_width_m
            with np.errstate(divide="ignore", invalid="ignore"):
                tx = np.where(
                    hx[r] > 0, (hi_x - x[r]) / hx[r], np.where(hx[r] < 0, (lo_x - x[r]) / hx[r], np.inf)
                )
                ty = np.where(
                    hy[r] > 0, (half_y - y[r]) / hy[r], np.where(hy[r] < 0, (-half_y - y[r]) / hy[r], np.inf)
                )
            # slope length to the floor or (horizontally) to the nearer wall
            length = np.minimum(h[r] / sin, np.maximum(np.minimum(tx, ty), 0.0) / cos)
            a = float(fast.roll_accel_mps2)
            if a > 0.0:
                travel = length
                u1 = np.sqrt(u0**2 + 2.0 * a * length)
                dur = (u1 - u0) / a
            elif a < 0.0:
                stop = u0**2 / (-2.0 * a)
                travel = np.minimum(stop, length)
                u1 = np.sqrt(np.maximum(u0**2 + 2.0 * a * travel, 0.0))
                u1[stop <= length] = 0.0
                dur = (u0 - u1) / -a
            else:
                travel, u1 = length, u0
                with np.errstate(divide="ignore", invalid="ignore"):
                    dur = np.where(u0 > 0.0, length / np.where(u0 > 0.0, u0, 1.0), 0.0)
            # (kappa = 0 and a <= 0: the lump stays where it lands, no roll)
            go = (travel > 1e-6) & (dur > 0.0) & np.isfinite(dur)
            r, u1, dur, travel = r[go], u1[go], dur[go], travel[go]
            tang = np.column_stack((cos * hx[r], cos * hy[r], np.full(r.size, -sin)))
            start = np.column_stack((x[r], y[r], h[r]))
            mid, end = start + 0.5 * travel[:, None] * tang, start + travel[:, None] * tang
            m_r = mass[r]
            if a != 0.0:
                box_j = -(m_r * a * dur)[:, None] * tang
                parts.append(
                    (
                        env[r],
                        t_land[r],
                        box_j,
                        dur,
                        mid[:, 0],
                        mid[:, 1],
                        mid[:, 2],
                        np.ones(r.size, dtype=bool),
                    )
                )
            moving = u1 > 0.0
            if moving.any():
                rm = np.flatnonzero(moving)
                parts.append(
                    (env[r[rm]], t_land[r[rm]] + dur[rm], (m_r[rm] * u1[rm])[:, None] * tang[rm],
                     np.full(rm.size, fast.material_timeconst_s), end[rm, 0], end[rm, 1], end[rm, 2],
                     np.zeros(rm.size, dtype=bool))
                )  # fmt: skip
            xe[r], ye[r] = end[:, 0], end[:, 1]
        self._push_pulses(*(np.concatenate(col) for col in zip(*parts, strict=True)))
        return xe, ye

    def _push_pulses(self, env, t, J, tau, px, py, pz, box) -> None:
        """New pulses (impulse vectors ``J`` (k, 3) on the body, N s) into their envs' next
        pulse slots; a pulse with ``box`` is a constant force over ``tau`` from ``t``, the
        others critically damped contacts of time constant ``tau``."""
        mag = np.linalg.norm(J, axis=1)
        keep = mag > 0.0
        env, t, J, mag, tau, px, py, pz, box = (a[keep] for a in (env, t, J, mag, tau, px, py, pz, box))
        order = np.argsort(env, kind="stable")
        pe = env[order]
        slot = (self.p_head[pe] + np.arange(pe.size) - np.searchsorted(pe, pe)) % self.MAX_PULSES
        if np.any(self.p_on[pe, slot]):
            raise RuntimeError("fast tier: more than MAX_PULSES contact pulses in one env")
        self.p_on[pe, slot] = True
        self.p_t[pe, slot] = t[order]
        self.p_j[pe, slot] = mag[order]
        self.p_tau[pe, slot] = tau[order]
        self.p_dir[pe, slot] = J[order] / mag[order][:, None]
        self.p_x[pe, slot], self.p_y[pe, slot], self.p_z[pe, slot] = px[order], py[order], pz[order]
        self.p_box[pe, slot] = box[order]
        np.add.at(self.p_head, pe, 1)
        self.p_head %= self.MAX_PULSES

    def _bed_wrench(self, idx, t0, rows, t_land, mass, x, y) -> np.ndarray:
        """`_bed_wrench_numpy` compiled (`_kernels.bed_wrench`) when numba is there."""
        if _kernels.bed_wrench is None:
            return self._bed_wrench_numpy(idx, t0, rows, t_land, mass, x, y)
        fm = np.zeros((idx.size, self.n_sub, 7))
        _kernels.bed_wrench(
            idx, t0, self.dt, self.n_sub, self.p_on, self.p_t, self.p_j, self.p_tau, self.p_dir, self.p_x,
            self.p_y, self.p_z, self.p_box, self.wrench_point(idx), rows, t_land, mass, x, y,
            self.floor_static_z[idx], self.g, fm,
        )  # fmt: skip
        return fm

    def _bed_wrench_numpy(self, idx, t0, rows, t_land, mass, x, y) -> np.ndarray:
        """``landing_model: slope``'s load on the body over each substep of envs ``idx``:
        (Fx, Fy, Fz, Mx, My, Mz) about the wrench point (world axes) and the vertical force a
        contact sensor reads at each substep's start (column 6): (m, n_sub, 7). The pulses
        (their exact means over the substep; ended ones switched off) and the weight of the
        lumps come to rest this step (env rows ``rows`` of ``idx``, landing times, masses,
        places where they stopped), as `_bed_forces_numpy`."""
        n, dt, m_env = self.n_sub, self.dt, idx.size
        ts = t0[:, None] + dt * np.arange(n)  # substep starts
        wp = self.wrench_point(idx)
        parts: list[tuple[np.ndarray, np.ndarray]] = []

        def add(r, px, py, pz, force, sampled):
            """``force`` (k, n, 3) at the points (k,): its wrench about the env's point."""
            arm = np.column_stack((px, py, pz + self.floor_static_z[idx[r]])) - wp[r]
            moment = np.cross(arm[:, None, :], force)
            parts.append((r, np.concatenate((force, moment, sampled[:, :, None]), axis=2)))

        pr, ps = np.nonzero(self.p_on[idx])
        if pr.size:
            pe = idx[pr]
            start, dur, jj = self.p_t[pe, ps][:, None], self.p_tau[pe, ps][:, None], self.p_j[pe, ps][:, None]
            box = self.p_box[pe, ps]
            mean, sampled = contact_pulse(ts[pr], start, dur, jj, dt)
            # a roll's constant force: its overlap with each substep
            overlap = np.clip(np.minimum(ts[pr] + dt, start + dur) - np.maximum(ts[pr], start), 0.0, None)
            mean = np.where(box[:, None], jj * overlap / (dur * dt), mean)
            on = (ts[pr] >= start) & (ts[pr] < start + dur)
            sampled = np.where(box[:, None], np.where(on, jj / dur, 0.0), sampled)
            u = self.p_dir[pe, ps]
            add(pr, self.p_x[pe, ps], self.p_y[pe, ps], self.p_z[pe, ps], mean[:, :, None] * u[:, None, :],
                sampled * -u[:, 2:3])  # fmt: skip
            ends = start[:, 0] + np.where(box, dur[:, 0], 2.0 * dur[:, 0])
            ended = ts[pr, -1] + dt >= ends
            self.p_on[pe[ended], ps[ended]] = False
        if rows.size:
            mean, sampled = self._landed_weight(ts[rows], t_land, mass)
            force = np.zeros((rows.size, n, 3))
            force[:, :, 2] = -mean
            add(rows, x, y, np.zeros(rows.size), force, sampled)
        if not parts:
            return np.zeros((m_env, n, 7))
        return _sum_rows(np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]), m_env)

    def _landed_weight(self, tr: np.ndarray, t_land: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, ...]:
        """The weight (N) of lumps come to rest at ``t_land`` over the substeps starting at
        ``tr`` (k, n): its mean over each (the part after the landing), and what a contact
        sensor reads at each start."""
        tl = t_land[:, None]
        weight = mass[:, None] * self.g
        frac = np.clip((tr + self.dt - tl) / self.dt, 0.0, 1.0)
        return weight * frac, np.where(tr >= tl, weight, 0.0)

    def wrench_point(self, idx) -> np.ndarray:
        return self.wrench_point_m[idx]

    def _set_static(self, idx) -> None:
        """The static pose's quantities at each env's model payload (kept: they change only
        when the payload does)."""
        q_static, y_static, point = self.modal.lin.static(self.model_payload_kg[idx])
        self.q_static[idx] = q_static
        self.stroke_static_m[idx] = y_static[:, _STROKE]
        self.wrench_point_m[idx] = point
        if self.slope:
            self.floor_static_z[idx] = np.interp(
                self.model_payload_kg[idx], self.modal.lin.payloads_kg, self._floor_z_grid
            )

    def _rebase(self, idx: np.ndarray) -> None:
        """Carry the truck state of ``idx`` to its new payload: same physical motion,
        measured from the new static pose, in the basis of the nearest grid payload."""
        old_basis = self.basis[idx]
        q_old = self.q_static[idx]
        self.model_payload_kg[idx] = self.body_kg[idx]
        self._set_static(idx)
        dq = self.q_static[idx] - q_old  # the change of the static pose
        new_basis = self.modal.nearest(self.body_kg[idx])
        self.basis[idx] = new_basis
        # Most landings leave an env in its basis: then z - V^-1 (dq, 0) is the same state as
        # V^-1 (Re(V z) - (dq, 0)) (without the round trip through the physical coordinates,
        # whose products dominate the rebase; they differ by rounding only).
        if _kernels.rebase is not None:
            moved = old_basis != new_basis
            if moved.any():
                keys = np.concatenate((old_basis[moved], new_basis[moved]))
                if not self._v_built[keys].all():
                    self._transposed_bases(np.unique(keys))
            VT, VinvT = self._VT, self._VinvT
            _kernels.rebase(
                self.z, idx, old_basis, new_basis, dq, VT[0], VT[1], VinvT[0], VinvT[1], self._VinvT_q
            )
            return
        self._rebase_numpy(idx, old_basis, new_basis, dq)

    def _transposed_bases(self, keys: np.ndarray) -> None:
        """Fill `_VT` and `_VinvT` of bases ``keys`` (those not filled yet)."""
        for key in keys[~self._v_built[keys]].tolist():
            self._VT[:, key] = self.modal.V[key].T.real, self.modal.V[key].T.imag
            self._VinvT[:, key] = self.modal.Vinv[key].T.real, self.modal.Vinv[key].T.imag
            self._v_built[key] = True

    def _rebase_numpy(self, idx, old_basis, new_basis, dq) -> None:
        """`_rebase`'s change of modal state in array form (the reference of the compiled one)."""
        nv = self.modal.lin.nv
        same = old_basis == new_basis
        if same.any():
            i_same, dq_same = idx[same], dq[same]
            order, runs = _runs(new_basis[same])
            if order is not None:
                i_same, dq_same = i_same[order], dq_same[order]
            z = self.z[i_same]
            for key, a, b in runs:
                z[a:b] -= dq_same[a:b] @ self._VinvT_q[key]
            self.z[i_same] = z
        if same.all():
            return
        moved = ~same
        i_mv, dq_mv, old_mv, new_mv = idx[moved], dq[moved], old_basis[moved], new_basis[moved]
        order, runs = _runs(old_mv)
        if order is not None:
            i_mv, dq_mv, new_mv = i_mv[order], dq_mv[order], new_mv[order]
        z = self.z[i_mv]
        x = np.empty(z.shape)
        for key, a, b in runs:
            x[a:b] = (z[a:b] @ self.modal.V[key].T).real
        x[:, :nv] -= dq_mv
        order, runs = _runs(new_mv)
        if order is not None:
            i_mv, x = i_mv[order], x[order]
        for key, a, b in runs:
            z[a:b] = x[a:b] @ self.modal.Vinv[key].T
        self.z[i_mv] = z

    def _periods(self, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
        """One control period of the truck of envs ``idx`` under the inputs ``w`` (m, S*3),
        each in its basis: the outputs (m, S*n_out) (and the modal states advanced). Compiled
        (`_kernels.period`) when numba is there; else `_period` per basis (its reference)."""
        m_env = idx.size
        keys = self.basis[idx]
        Y = np.empty((m_env, self.n_sub * self.out_idx.size))
        if _kernels.period is not None:
            if not self._built[keys].all():
                for key in np.unique(keys[~self._built[keys]]).tolist():
                    self._period_tables(key)
            tables = self._period_args
            if m_env < self.PERIOD_BLAS_MIN:
                # a few envs: one compiled call in their order (each env's result is its own:
                # the same floats as sorted by basis below)
                z_end = np.empty((m_env, self.z.shape[1]), dtype=complex)
                _kernels.period(self.z[idx], w, keys, *tables, Y, z_end)
                self.z[idx] = z_end
                return Y
            # envs of a basis one after the other: its tables stay in cache between them; a
            # basis with many envs goes to `_period` (BLAS products beat the compiled loops
            # from about ten envs on), the others to one compiled call
            order = np.argsort(keys, kind="stable")
            ii, ks, ws = idx[order], keys[order], w[order]
            z0 = self.z[ii]
            z_end = np.empty(z0.shape, dtype=complex)
            Ys = np.empty_like(Y)
            small = np.ones(m_env, dtype=bool)
            if m_env >= self.PERIOD_BLAS_MIN:
                for key, a, b in _runs(ks)[1]:
                    if b - a >= self.PERIOD_BLAS_MIN:
                        Ys[a:b], z_end[a:b] = self._period(key, z0[a:b], ws[a:b])
                        small[a:b] = False
            if small.any():
                part = slice(None) if small.all() else np.flatnonzero(small)
                y_part = np.empty((ks[part].size, Y.shape[1]))
                z_part = np.empty((ks[part].size, z0.shape[1]), dtype=complex)
                _kernels.period(z0[part], ws[part], ks[part], *tables, y_part, z_part)
                Ys[part], z_end[part] = y_part, z_part
            self.z[ii] = z_end
            Y[order] = Ys
            return Y
        order, runs = _runs(keys)
        ii = idx if order is None else idx[order]
        if order is not None:
            w = w[order]
        z0 = self.z[ii]
        z_end = np.empty(z0.shape, dtype=complex)
        for key, a, b in runs:
            Y[a:b], z_end[a:b] = self._period(key, z0[a:b], w[a:b])
        self.z[ii] = z_end
        if order is not None:
            Y[order] = Y.copy()
        return Y

    def _period(self, key: int, z0: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control period of envs in basis ``key`` in closed form: the outputs (m, S*n_out)
        before each substep's update (as MuJoCo's sensors) and the final modal state, from the
        modal states ``z0`` (m, n) and the inputs ``w`` (m, S*3), block after block of
        `_period_tables`. The blocks' matrix products are made once for all blocks (one product
        per table, not one per block: fewer, larger products); only the modal state's carry
        from block to block is a loop (elementwise)."""
        G, T, E, lam_l = self._period_tables(key)
        blocks = self.n_sub // self._block
        m, n = z0.shape
        wb = w.reshape(m * blocks, T.shape[0])
        # the inputs' effect on each block's final state, and the states at the blocks' starts
        push = (wb @ E).view(complex).reshape(m, blocks, n)
        Z = np.empty((m, blocks, n), dtype=complex)
        Z[:, 0] = z0
        for b in range(blocks - 1):
            Z[:, b + 1] = Z[:, b] * lam_l + push[:, b]
        z = Z[:, -1] * lam_l + push[:, -1]
        Y = Z.view(float).reshape(m * blocks, 2 * n) @ G + wb @ T
        return Y.reshape(m, -1), z

    def _pair_rows(self, key: int, G: np.ndarray) -> None:
        """The free-response table of basis ``key`` by conjugate pairs for `_kernels.period`
        (``G`` (n, L*n_out) complex, the rows of the modes): LAPACK gives each complex pair as
        consecutive modes, the one with the positive imaginary part first; a pair whose rows
        of G are exact conjugates takes two rows, a mode with a real row one, any other mode
        two (its own real and imaginary parts)."""
        lam = self.modal.lam[key]
        r, i = 0, 0

        def put(row, mode, partner, imag):
            self._G_pairs[key, r] = row
            self._g_rows[key, r], self._g_partner[key, r], self._g_imag[key, r] = mode, partner, imag

        while i < lam.size:
            if np.all(G[i].imag == 0.0):
                put(G[i].real, i, -1, False)
                r, i = r + 1, i + 1
                continue
            paired = i + 1 < lam.size and lam[i].imag > 0.0 and np.all(G[i + 1] == np.conj(G[i]))
            partner = i + 1 if paired else -1
            put(G[i].real, i, partner, False)
            r += 1
            put(-G[i].imag, i, partner, True)
            r += 1
            i += 2 if paired else 1
        self._g_n_rows[key] = r

    def _period_tables(self, key: int) -> tuple[np.ndarray, ...]:
        """The closed form of a block of L = ``_block`` substeps of basis ``key`` (built on first
        use; a control period is ``n_sub / L`` blocks: short blocks keep the tables small enough
        to stay in cache): G (2n, L*n_out), the free response of the modal state as (re, im)
        pairs (the real part of C lambda^s z); T (3L, L*n_out), the forced response (Markov
        parameters, and the feedthrough on the diagonal); E (3L, 2n), the inputs' effect on
        the block's final state as (re, im) pairs; lambda^L."""
        tables = self._tables.get(key)
        if tables is None:
            L, n_out = self._block, self.out_idx.size
            lam = self.modal.lam[key]
            pw = lam[:, None] ** np.arange(L + 1)[None, :]  # (n, L+1)
            cmT = self._CmT[key]  # (n, n_out)
            n_in = self.n_in
            bm = self.modal.Bm[key]  # (n, n_in)
            G = (pw[:, :L, None] * cmT[:, None, :]).reshape(lam.size, L * n_out)
            # H_l = Re(C lambda^l B): (L, n_out, n_in)
            H = np.einsum("mo,ml,mi->loi", cmT, pw[:, :L], bm).real
            T = np.zeros((L, n_in, L, n_out))
            for j in range(L):
                T[j, :, j, :] = self._DT[key]  # (n_in, n_out)
                if j + 1 < L:
                    T[j, :, j + 1 :, :] = H[: L - 1 - j].transpose(2, 0, 1)
            E = (pw[:, L - 1 :: -1][:, :L].T[:, None, :] * bm.T[None, :, :]).reshape(L * n_in, lam.size)
            tables = (
                np.stack((G.real, -G.imag), axis=1).reshape(2 * lam.size, L * n_out),
                T.reshape(L * n_in, L * n_out),
                np.stack((E.real, E.imag), axis=2).reshape(L * n_in, 2 * lam.size),
                pw[:, L],
            )
            self._tables[key] = tables
            _, self._T_all[key], self._E_all[key], self._lam_l_all[key] = tables
            self._pair_rows(key, G)
            self._built[key] = True
        return tables

    def _idle(self, idx: np.ndarray, arrival_s: np.ndarray, limit_s: np.ndarray) -> np.ndarray:
        """Door shut, dipper away: run ``idx`` (those to make another pass, in the order of
        ``arrival_s``; then those settling, with ``limit_s``) until the next arrival, or
        until settled (the full env's rule: no material moving and the seat's 1 s r.m.s. z
        below ``settled_seat_rms_mps2``, or the limit). Control periods are stepped while
        material is in flight or in contact; after that the truck rings down freely, and
        its response is computed in closed form (`_ring_down`). Returns the largest bed
        force seen."""
        peak = np.zeros(idx.size)
        away = self.phase[idx] == AWAY
        until = np.full(idx.size, np.inf)
        until[away] = arrival_s
        limit = np.full(idx.size, np.inf)
        limit[~away] = limit_s
        live = np.ones(idx.size, dtype=bool)
        while live.any():
            li = np.flatnonzero(live)
            sel = idx[li]
            busy = self.f_on[sel].any(axis=1) | self.p_on[sel].any(axis=1)
            ran = np.zeros(li.size, dtype=bool)
            if busy.any():
                self._advance(sel[busy], None)
                peak[li[busy]] = np.maximum(peak[li[busy]], self.last_peak_n[sel[busy]])
                ran = busy
            for j in np.flatnonzero(~busy):
                k = int(sel[j])
                self._ring_down(k, until[li[j]], limit[li[j]])
                live[li[j]] = False
            # busy envs that ran out of time (the next arrival, or the settling limit)
            t = self.time_s[sel]
            live[li[ran & (t >= np.minimum(until[li], limit[li]) - 1e-9)]] = False
        return peak

    def _ring_tables(self, key: int) -> SimpleNamespace:
        """What the closed-form free vibration of basis ``key`` needs (built on first use):
        lambda^(50 a) and lambda^b (a, b < 50), 1 / (1 - lambda_m lambda_n) and the output rows."""
        tables = self._ring.get(key)
        if tables is None:
            lam = self.modal.lam[key]
            log_lam = np.log(lam)
            cm = self.modal.Cm[key][self.out_idx]
            tables = SimpleNamespace(
                lam=lam,
                log_lam=log_lam,
                coarse=np.exp(log_lam[:, None] * (50 * np.arange(50))[None, :]),
                fine=np.exp(log_lam[:, None] * np.arange(50)[None, :]),
                inv_pair=1.0 / (1.0 - lam[:, None] * lam[None, :]),
                cm=cm,
                colmax=np.abs(cm).max(axis=0),
                rho=float(np.abs(lam).max()),
            )
            self._ring[key] = tables
        return tables

    def _ring_down(self, k: int, until_s: float, limit_s: float, block: int = 2500) -> None:
        """Free vibration of env ``k``'s truck (nothing in flight or in contact) from now
        until ``until_s`` (the next arrival) or, settling, until the first control-period
        boundary where the seat's last 1 s r.m.s. z is below the settled threshold (or
        ``limit_s``): z_j = lambda^j z, sampled in blocks of ``block`` steps (at most 2500)."""
        rt = self._ring_tables(int(self.basis[k]))
        lam, log_lam, cm = rt.lam, rt.log_lam, rt.cm
        oi = self.out_idx
        stroke0 = self.stroke_static_m[k]
        n_sub, dt = self.n_sub, self.dt
        settling = np.isinf(until_s)
        end_s = limit_s if settling else until_s
        # The payload's moment correction is a constant input: decay about its steady state.
        w_c = np.zeros(self.n_in)
        w_c[self._moment_xy] = self.torque_fix[k]
        z_ss = (self.modal.Bm[self.basis[k]] @ w_c) / (1.0 - lam)
        y_c = (cm @ z_ss).real + self.modal.D[self.basis[k]][oi] @ w_c
        z = self.z[k] - z_ss
        colmax = rt.colmax
        rec = np.array([k])
        # Waiting for the next pass (not recording), the sums of squares of the weighted seat
        # signals over the whole wait are exact in closed form: w_j = c + sum_m a_m lambda_m^j
        # gives sum_j w_j^2 = n c^2 + 2 c sum_m a_m G(lambda_m) + sum_mn a_m a_n G(lambda_m lambda_n)
        # with G(x) = (1 - x^n) / (1 - x). Only the fourth powers (VDV) and the spine's peaks
        # need samples then, and those die out much sooner (the skip below).
        closed = not settling and not self.record
        if closed:
            total = int(round((end_s - self.time_s[k]) / dt))
            if total > 0:
                a = cm[self._c_w] * z[None, :]  # (3, n)
                c = y_c[self._c_w]
                # (lambda_m lambda_n)^total = p_m p_n, so
                # G(lambda_m lambda_n) = (1 - p_m p_n) / (1 - lambda_m lambda_n)
                p = np.exp(total * log_lam)
                ap = a * p
                pair = ((a @ rt.inv_pair) * a).sum(axis=1) - ((ap @ rt.inv_pair) * ap).sum(axis=1)
                sq = pair.real + total * c**2 + 2 * c * (a @ ((1.0 - p) / (1.0 - lam))).real
                self.seat_meter.add_squares(k, sq, total)
        while True:
            left = int(round((end_s - self.time_s[k]) / dt))
            if left <= 0:
                break
            nb = min(block, left)
            if settling:
                nb = min(nb, n_sub * max(1, nb // n_sub))
            # The rest of the wait is skipped (counted as samples of zero vibration) once a
            # bound on what it could still add to the measures is below SKIP_TOLERANCE of what
            # they hold (VDV and the spine dose then move by less than 3e-7 of themselves):
            # |y_o,j| <= A_o rho^j with A_o = sum_m |C_om z_m| and rho the slowest |lambda|, so
            # the remaining sum of y^p is at most A^p min(left, 1 / (1 - rho^p)). The last
            # control period is still computed, for the step's observation.
            if closed and left > 2 * n_sub:
                # |y_o,j| <= A_o rho^j (A_o = sum_m |C_om z_m|, rho the slowest |lambda|)
                rho = rt.rho
                a = np.abs(cm[np.append(self._c_w, self._c_spine)]) @ np.abs(z)
                bound4 = a[:3] ** 4 * min(left, 1.0 / (1.0 - rho**4))
                bound6 = a[3] ** 6 * min(left, 1.0 / (1.0 - rho**6))
                _, fourth = self.seat_meter.sums(k)
                tol = SKIP_TOLERANCE
                if np.all(bound4 <= tol * fourth) and bound6 <= tol * self.spine.sixth_power_sum(k):
                    skip = left - n_sub
                    self.spine.accumulate(np.zeros((1, 1)), records=rec)
                    z = z * np.exp(log_lam * skip)
                    self.time_s[k] += skip * dt
                    continue
            amp = np.abs(z) * colmax
            # Modes that have died out (their bound on every output below 1e-12 of the
            # largest) are left out of the block.
            live = amp > 1e-12 * amp.max()
            # lambda^j of the live modes, j = 50 a + b: y_(50 a + b) = Re sum_m (C_m z_m
            # lambda_m^(50 a)) lambda_m^b, one real product with the tables of the basis
            coarse, fine = rt.coarse[live, : -(-nb // 50)], rt.fine[live]

            def sampled(rows, cz=cm[:, live] * z[live], coarse=coarse, fine=fine, nb=nb):
                cz = cz[rows][:, None, :] * coarse.T[None, :, :]  # (o, a, m)
                cz = cz.reshape(-1, cz.shape[2])
                y = cz.real @ fine.real - cz.imag @ fine.imag  # (o a, b)
                return y.reshape(len(rows), -1)[:, :nb].T + y_c[rows]

            if closed and nb < left - n_sub:
                # a block before the wait's last period: only what the sums need
                part = sampled(self._c_need)
                self.seat_meter.accumulate(part[:, None, :3], records=rec, fourth_only=True)
                self.spine.accumulate(part[:, 3:4], records=rec)
                z = z * np.exp(log_lam * nb)
                self.time_s[k] += nb * dt
                continue
            if self.record:
                Y = sampled(self._all_out)  # (nb, n_out)
                Y[:, self._c_stroke] += stroke0
                c_w, c_spine, c_z = self._c_w, self._c_spine, self._c_seat[2]
            else:
                # Only what the sums and the settled test need, for the whole block: every
                # output is needed for the last control period only (below).
                Y = sampled(self._c_ring)
                c_w, c_spine, c_z = np.arange(3), 3, 4
            stop = nb
            if settling:
                # first period boundary whose trailing 1 s seat z r.m.s. is below the threshold
                periods = nb // n_sub
                ms = (Y[: periods * n_sub, c_z].reshape(periods, n_sub) ** 2).mean(axis=1)
                w = self.recent.shape[1]
                window = np.concatenate((self.recent[k], ms))
                count = self.recent_count[k] + np.arange(1, periods + 1)
                rms = np.sqrt(np.convolve(window, np.ones(w) / w, mode="valid")[1:])
                ok = np.flatnonzero((rms < self.cfg.settled_seat_rms_mps2) & (count >= w))
                used = periods if not ok.size else int(ok[0]) + 1
                stop = used * n_sub
                self.recent[k] = window[used : used + w]
                self.recent_count[k] += used
            weighted = Y[:stop, c_w][:, None, :]
            self.seat_meter.accumulate(weighted, records=rec, fourth_only=closed)
            self.spine.accumulate(Y[:stop, c_spine][:, None], records=rec)
            j = stop
            t0 = max(0, j - n_sub)
            if self.record:
                hist = self.history[k]
                hist["t"].append(self.time_s[k] + dt * np.arange(stop))
                hist["acc"].append(Y[:stop, :18].reshape(stop, 6, 3))
                hist["w"].append(weighted[:stop, 0])
                hist["bed"].append(np.zeros(stop))
                tail = Y[t0:j]
            else:
                # the block's last control period, every output: from the state at its start
                tail = sampled(
                    self._all_out,
                    cz=cm[:, live] * (z[live] * np.exp(log_lam[live] * t0)),
                    coarse=coarse[:, : -(-(j - t0) // 50)],
                    nb=j - t0,
                )
                tail[:, self._c_stroke] += stroke0
            z = z * np.exp(log_lam * j)
            self.time_s[k] += j * dt
            last = tail[-1]
            self.last_seat_acc[k] = last[self._c_seat]
            self.stroke_m[k] = last[self._c_stroke]
            self.last_seat_rms[k] = np.sqrt(np.mean(tail[:, self._c_seat] ** 2, axis=0))
            self.last_cab_rms[k] = np.sqrt(np.mean(tail[:, self._c_cab] ** 2))
            self.last_w_rms[k] = np.sqrt(np.mean(tail[:, self._c_w] ** 2, axis=0))
            self.last_bed_n[k] = 0.0
            if stop < nb:
                break
        self.z[k] = z + z_ss

    # ------------------------------------------------------------- read-outs
    def masses(self, idx) -> dict[str, np.ndarray]:
        air = self.airborne_kg(idx)
        return {
            "mass_dipper_kg": self.dipper_kg[idx].copy(),
            "mass_airborne_kg": air,
            "mass_body_kg": self.body_kg[idx].copy(),
            "mass_loose_kg": np.zeros(len(idx)),
            "mass_spilled_kg": self.spilled_kg[idx].copy(),
            "mass_total_kg": self.dipper_kg[idx] + air + self.body_kg[idx] + self.spilled_kg[idx],
            "mass_dug_kg": self.dug_kg[idx].copy(),
        } | ({"mass_initial_kg": self.initial_kg[idx].copy()} if self.track_initial else {})

    def masses_of(self, k: int) -> dict[str, float]:
        """`masses` of env ``k`` as floats (the same sums in the same order: the same
        floats), without its arrays: a one-env step reads it every time."""
        dipper, body, spilled = float(self.dipper_kg[k]), float(self.body_kg[k]), float(self.spilled_kg[k])
        air = float(np.where(self.f_on[k], self.f_m[k], 0.0).sum())
        return {
            "mass_dipper_kg": dipper,
            "mass_airborne_kg": air,
            "mass_body_kg": body,
            "mass_loose_kg": 0.0,
            "mass_spilled_kg": spilled,
            "mass_total_kg": dipper + air + body + spilled,
            "mass_dug_kg": float(self.dug_kg[k]),
        } | ({"mass_initial_kg": float(self.initial_kg[k])} if self.track_initial else {})

    def history_of(self, k: int) -> dict[str, np.ndarray]:
        hist = self.history[k]
        if not hist["t"]:
            return {
                "t_s": np.zeros(0),
                "acc_mps2": np.zeros((0, 6, 3)),
                "seat_weighted_mps2": np.zeros((0, 3)),
                "bed_force_n": np.zeros(0),
            }
        return {
            "t_s": np.concatenate(hist["t"]),
            "acc_mps2": np.concatenate(hist["acc"]),
            "seat_weighted_mps2": np.concatenate(hist["w"]),
            "bed_force_n": np.concatenate(hist["bed"]),
        }
