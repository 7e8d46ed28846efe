"""The reduced-order loading cycle of the fast tier (``hislo/GentleDumpFast-v0``): many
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
  impact) with probability ``spill_fraction + spill_per_mps x`` (its impact speed);
- **the door's clearing**: lumps leave the door no faster than ``door_throughput_kg_per_s``
  (the full env places each lump where no other is, and waits when the opening is full).

It leaves out horizontal contact forces, lumps striking lumps in the stream, rolling and
the heap's slumping under the door; docs/environment.md ("Fast tier") says when not to
trust it. All randomness of a pass (spot, lump sizes, places in the door, spill draws) is
drawn from the env's generator when the pass arrives, so an episode depends on its seed
only, whatever the other envs of the batch do.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from hislo_env.config import loader
from hislo_env.config.schema import EnvConfig, FastTierConfig
from hislo_env.measurement.vibration import HEALTH_K, BatchSpineDose, BatchWeighting
from hislo_env.model import linear_truck
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.simulation.dipper import Dipper
from hislo_env.simulation.material import sphere_mass_kg
from hislo_env.simulation.pile import LUMP_GAP_M

# Outputs of the linear truck the env reads at every physics step: seat x, y, z, cab floor z,
# seat position (all of them when recording).
_SEAT = [0, 1, 2]
_CAB_Z = linear_truck.OUTPUT_NAMES.index("cab_floor_z")
_HOT = np.array([0, 1, 2, _CAB_Z, linear_truck.SEAT_STROKE])
_ALL = np.arange(len(linear_truck.OUTPUT_NAMES))
QUIET_SPEED = 1e-4  # as the full env (hislo_env.simulation.loading)
QUIET_ACCELERATION_MPS2 = 1e-3
PHASES = ("dumping", "away", "settling", "done")
DUMPING, AWAY, SETTLING, DONE = range(4)
_G_END = 1.0 + np.exp(-2.0)  # integral of (2 - u) exp(-u) over [0, 2]


def _pulse_integral(u: np.ndarray) -> np.ndarray:
    """Integral of (2 - v) exp(-v) from 0 to u (u clipped to [0, 2])."""
    u = np.clip(u, 0.0, 2.0)
    return (u - 1.0) * np.exp(-u) + 1.0


@dataclass(frozen=True)
class ModalTruck:
    """The linear truck of each grid payload in modal coordinates z = V^-1 x."""

    lin: linear_truck.LinearTruck
    lam: np.ndarray  # (K, nx) eigenvalues of the discrete transition
    V: np.ndarray  # (K, nx, nx)
    Vinv: np.ndarray
    Bm: np.ndarray  # (K, nx, 3): V^-1 B for the inputs (Fz, Mx, My)
    Cm: np.ndarray  # (K, ny, nx): C V
    D: np.ndarray  # (K, ny, 3)

    @staticmethod
    def of(lin: linear_truck.LinearTruck) -> ModalTruck:
        lam, V = np.linalg.eig(lin.A)
        Vinv = np.linalg.inv(V)
        inputs = [2, 3, 4]
        return ModalTruck(
            lin,
            lam,
            V,
            Vinv,
            Vinv @ lin.B[:, :, inputs].astype(complex),
            lin.C.astype(complex) @ V,
            lin.D[:, :, inputs],
        )

    def nearest(self, payload_kg: np.ndarray) -> np.ndarray:
        p = self.lin.payloads_kg
        return np.clip(np.rint((np.asarray(payload_kg) - p[0]) / (p[1] - p[0])).astype(int), 0, len(p) - 1)


@lru_cache(maxsize=8)
def _truck_models(cfg_key: tuple, step_kg: float, max_kg: float) -> tuple[TruckModel, ModalTruck]:
    truck_name, ground, operator, simulation, material_name = cfg_key
    truck = TruckModel(TruckSetup.default(truck_name, ground, operator, simulation))
    material = loader.load("material", material_name)
    grid = np.arange(0.0, max_kg + step_kg, step_kg)
    lin = linear_truck.build(truck, grid, material.bulk_density_kg_per_m3, material.angle_of_repose_deg)
    return truck, ModalTruck.of(lin)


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

    def __init__(self, cfg: EnvConfig, fast: FastTierConfig, n_envs: int, record: bool = False):
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self.cfg, self.fast, self.n = cfg, fast, int(n_envs)
        self.record = bool(record)
        self.material = loader.load("material", cfg.material)
        self.shovel = loader.load("shovel", cfg.shovel)
        max_kg = cfg.n_passes * self.shovel.pass_mass_kg + fast.payload_step_kg
        self.truck, self.modal = _truck_models(
            (cfg.truck, cfg.ground, cfg.operator, cfg.simulation, cfg.material), fast.payload_step_kg, max_kg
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
        self.dipper_limits = Dipper(self.shovel, self.material, self.floor_z_m)  # the same checks and limits
        self.pile_max_height_m = geo.body_side_top_z_m - geo.body_floor_z_m + self.material.max_diameter_m
        self.heap_centre_x_m = self.truck.layout.payload_cg_x_m
        self.cone = ConePile(
            (geo.body_tail_x_m, geo.body_headboard_x_m),
            geo.body_inside_width_m / 2,
            self.heap_centre_x_m,
            fast.pile_repose_deg,
        )
        self.min_lump_kg = float(
            sphere_mass_kg(self.material.min_diameter_m, self.material.particle_density_kg_per_m3)
        )
        self.door_half = np.array([self.shovel.door_length_m, self.shovel.door_width_m]) / 2
        self.out_idx = _ALL if self.record else _HOT
        self.seat_meter = BatchWeighting(self.fs_hz, self.n, ("Wd", "Wd", "Wk"), HEALTH_K)
        self.spine = BatchSpineDose(self.fs_hz, self.n)
        self.rngs = [np.random.default_rng(k) for k in range(self.n)]
        self._alloc()
        self.reset_envs(np.arange(self.n), self.rngs)

    # ------------------------------------------------------------------ state
    def _alloc(self) -> None:
        n, K, F, Q = self.n, self.MAX_LUMPS, self.MAX_FLYING, self.MAX_PULSES
        nx = self.modal.lin.nx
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
        self.f_on = z((n, F), dtype=bool)
        self.f_m, self.f_r, self.f_x, self.f_y, self.f_z0, self.f_vz0, self.f_t0 = (
            z((n, F)) for _ in range(7)
        )
        self.f_u = z((n, F))
        self.f_head = z(n, dtype=int)
        self.p_on = z((n, Q), dtype=bool)
        self.p_t, self.p_j, self.p_tau, self.p_x, self.p_y = (z((n, Q)) for _ in range(5))
        self.p_head = z(n, dtype=int)
        self.dug_kg, self.body_kg, self.spilled_kg = z(n), z(n), z(n)
        self.heap_m3, self.heap_centre = z(n), np.tile([self.heap_centre_x_m, 0.0], (n, 1))
        self.heap_moment = z((n, 2))  # sum of m (x, y) of the heap's lumps: its centre
        self.torque_fix = z((n, 2))  # moment (x, y) of the payload's offsets from the model heap
        self.z = z((n, nx), dtype=complex)
        self.basis = z(n, dtype=int)
        self.model_payload_kg = z(n)
        self.recent = z((n, max(1, int(round(1.0 / (self.n_sub * self.dt))))))
        self.recent_count = z(n, dtype=int)
        self.last_w_rms, self.last_cab_rms = z((n, 3)), z(n)
        self.last_seat_acc, self.last_seat_rms = z((n, 3)), z((n, 3))
        self.last_bed_n, self.last_peak_n, self.stroke_m = z(n), z(n), z(n)
        self.history: list[dict] = [dict(t=[], acc=[], w=[], bed=[]) for _ in range(n)] if self.record else []

    def reset_envs(self, idx: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Start new episodes in envs ``idx`` with their generators (one per env)."""
        idx = np.asarray(idx, dtype=int)
        for k, rng in zip(idx.tolist(), rngs, strict=True):
            self.rngs[k] = rng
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
        self.seat_meter.reset(idx)
        self.spine.reset(idx)
        if self.record:
            for k in idx.tolist():
                self.history[k] = dict(t=[], acc=[], w=[], bed=[])
        self._arrive(idx)

    def _arrive(self, idx: np.ndarray) -> None:
        """A full dipper arrives over each of ``idx`` at the top height, door shut; the
        pass's randomness is drawn from the env's own generator."""
        mat, sh = self.material, self.shovel
        for k in idx.tolist():
            rng = self.rngs[k]
            self.spot_m[k] = np.array([self.heap_centre_x_m, 0.0]) + sh.spot_noise_m * rng.uniform(
                -1, 1, size=2
            )
            d = np.clip(
                mat.median_diameter_m * mat.geometric_std ** rng.standard_normal(self.MAX_LUMPS),
                mat.min_diameter_m,
                mat.max_diameter_m,
            )
            m = sphere_mass_kg(d, mat.particle_density_kg_per_m3)
            cum = np.cumsum(m)
            # The lump after which less than the smallest lump would be left takes the rest.
            last = int(np.argmax(sh.pass_mass_kg - cum < self.min_lump_kg))
            m[last] = sh.pass_mass_kg - (cum[last - 1] if last else 0.0)
            m[last + 1 :] = 0.0
            cum = np.cumsum(m)
            cum[last] = sh.pass_mass_kg
            cum[last + 1 :] = np.inf
            self.lump_m[k], self.lump_cum[k] = m, cum
            self.lump_r[k] = np.where(
                m > 0, (6.0 * m / (np.pi * mat.particle_density_kg_per_m3)) ** (1.0 / 3.0) / 2.0, 0.0
            )
            half = np.maximum(self.door_half - self.lump_r[k][:, None], 0.0)
            self.lump_off[k] = half * rng.uniform(-1.0, 1.0, size=(self.MAX_LUMPS, 2))
            self.lump_u[k] = rng.uniform(size=self.MAX_LUMPS)
        self.next_lump[idx] = 0
        self.last_launch_s[idx] = -np.inf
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
        """`Dipper.plan` for every env of ``idx`` at once (same arithmetic)."""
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
        """Lumps whose mass the door lets through this step leave it (into free fall)."""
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
        cum = np.take_along_axis(self.lump_cum[idx], cols, axis=1)
        sub = (before[:, None, :] < cum[:, :, None] * (1 - 1e-12)).sum(axis=2)  # first substep with enough
        valid = (sub < n) & (cols >= self.next_lump[idx][:, None])
        valid &= np.cumsum(~valid, axis=1) == 0  # in order
        count = valid.sum(axis=1)
        if not count.any():
            return
        # The door cannot pass lumps faster than they clear its opening: lump k leaves at
        # t_k = max(release_k, t_(k-1) + m_k / throughput), i.e. (max-plus, per env)
        # t_k = S_k + max(t_last, cummax_j(release_j - S_j)) with S the cumulated m / throughput.
        t0 = self.time_s[idx][:, None]
        m_w = np.take_along_axis(self.lump_m[idx], cols, axis=1)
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
        m = self.lump_m[env, lump]
        r = self.lump_r[env, lump]
        r_launch = plan["rate"][rows, s]
        phi = (r_launch / self.shovel.max_release_rate_kg_per_s) ** 0.4
        exit_speed = np.where(
            phi > 0,
            r_launch
            / (
                self.material.bulk_density_kg_per_m3
                * np.maximum(phi, 1e-12)
                * self.dipper_limits.door_area_m2
            ),
            0.0,
        )
        slot = (self.f_head[env] + np.arange(rows.size) - np.searchsorted(rows, rows)) % self.MAX_FLYING
        if np.any(self.f_on[env, slot]):
            raise RuntimeError("fast tier: more than MAX_FLYING lumps in flight in one env")
        self.f_on[env, slot] = True
        self.f_m[env, slot], self.f_r[env, slot] = m, r
        xy = self.spot_m[env] + self.lump_off[env, lump]
        self.f_x[env, slot], self.f_y[env, slot] = xy[:, 0], xy[:, 1]
        self.f_z0[env, slot] = self.floor_z_m + plan["height"][rows, s] - r - LUMP_GAP_M
        self.f_vz0[env, slot] = plan["speed"][rows, s] - exit_speed
        self.f_t0[env, slot] = self.time_s[env] + s * dt
        self.f_u[env, slot] = self.lump_u[env, lump]
        self.f_head[idx] = (self.f_head[idx] + count) % self.MAX_FLYING
        self.next_lump[idx] += count
        np.subtract.at(self.dipper_kg, env, m)  # (env repeats: a plain -= would count each env once)
        np.maximum(self.dipper_kg, 0.0, out=self.dipper_kg)
        done = self.next_lump[idx] > 0
        done &= (
            np.take_along_axis(self.lump_cum[idx], np.maximum(self.next_lump[idx] - 1, 0)[:, None], 1)[:, 0]
            >= self.shovel.pass_mass_kg
        )
        self.dipper_kg[idx[done]] = 0.0

    def _land(self, idx: np.ndarray) -> tuple[np.ndarray, ...]:
        """Lumps in flight that reach the material under them this step: (env rows, slots,
        landing times, impact speeds, heap heights under them)."""
        t0 = self.time_s[idx][:, None]
        t1 = t0 + self.n_sub * self.dt
        on = self.f_on[idx]
        if not on.any():
            return (np.zeros(0, int),) * 2 + (np.zeros(0),) * 3
        apex = self.apex_m(idx)[:, None]
        h = self.cone.height(apex, self.heap_centre[idx][:, None, :], self.f_x[idx], self.f_y[idx])
        zc = self.floor_z_m + h + self.f_r[idx]
        z0, vz0, tl0 = self.f_z0[idx], self.f_vz0[idx], self.f_t0[idx]
        g = self.g
        drop = np.maximum(z0 - zc, 0.0)
        tau = (vz0 + np.sqrt(vz0 * vz0 + 2.0 * g * drop)) / g
        t_land = np.maximum(tl0 + tau, t0)
        # speed at landing; a heap risen above a lump's path stops it where it is now
        dt_now = np.maximum(t_land - tl0, 0.0)
        v = np.abs(vz0 - g * dt_now)
        hit = on & (t_land < t1)
        rows, slots = np.nonzero(hit)
        return rows, slots, t_land[rows, slots], v[rows, slots], h[rows, slots]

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
        spill = self.f_u[env, slots] < np.clip(fast.spill_fraction + fast.spill_per_mps * v, 0.0, 1.0)
        self.f_on[env, slots] = False
        # New contact pulses.
        if rows.size:
            tau = np.where(
                h >= fast.material_contact_height_m, fast.material_timeconst_s, fast.steel_timeconst_s
            )
            order = np.argsort(rows, kind="stable")
            rk = rows[order]
            pslot = (self.p_head[env[order]] + np.arange(rk.size) - np.searchsorted(rk, rk)) % self.MAX_PULSES
            pe = env[order]
            self.p_on[pe, pslot] = True
            self.p_t[pe, pslot] = t_land[order]
            self.p_j[pe, pslot] = (1.0 + fast.restitution) * mass[order] * v[order]
            self.p_tau[pe, pslot] = tau[order]
            self.p_x[pe, pslot], self.p_y[pe, pslot] = x[order], y[order]
            np.add.at(self.p_head, pe, 1)
            self.p_head[idx] %= self.MAX_PULSES
        # Vertical force of the material on the body over each substep: pulses (their exact
        # mean over the substep) and the weight of the lumps that came to rest.
        ts = t0[:, None] + dt * np.arange(n)  # substep starts
        wp = self.wrench_point(idx)
        f = np.zeros((m_env, n))
        mx = np.zeros((m_env, n))
        my = np.zeros((m_env, n))
        pon = self.p_on[idx]
        if pon.any():
            pr, ps = np.nonzero(pon)
            pe = idx[pr]
            tau = self.p_tau[pe, ps][:, None]
            u0 = (ts[pr] - self.p_t[pe, ps][:, None]) / tau
            mean = self.p_j[pe, ps][:, None] * (
                _pulse_integral(u0 + dt / tau[:, 0:1] * 1.0) - _pulse_integral(u0)
            )
            mean /= _G_END * dt
            rx = (self.p_x[pe, ps] - wp[pr, 0])[:, None]
            ry = (self.p_y[pe, ps] - wp[pr, 1])[:, None]
            np.add.at(f, pr, mean)
            np.add.at(mx, pr, -ry * mean)
            np.add.at(my, pr, rx * mean)
            ended = ts[pr, -1] + dt >= self.p_t[pe, ps] + 2.0 * tau[:, 0]
            self.p_on[pe[ended], ps[ended]] = False
        rest = ~spill
        if rest.any():
            frac = np.clip((ts[rows[rest]] + dt - t_land[rest][:, None]) / dt, 0.0, 1.0)
            weight = mass[rest][:, None] * g * frac
            rx = (x[rest] - wp[rows[rest], 0])[:, None]
            ry = (y[rest] - wp[rows[rest], 1])[:, None]
            np.add.at(f, rows[rest], weight)
            np.add.at(mx, rows[rest], -ry * weight)
            np.add.at(my, rows[rest], rx * weight)
        w = np.stack((-f, mx + self.torque_fix[idx][:, 0:1], my + self.torque_fix[idx][:, 1:2]), axis=2)
        # The linear truck, in modal coordinates (output before each step's update, as MuJoCo's sensors).
        k = self.basis[idx]
        lam = self.modal.lam[k]
        U = np.einsum("nmj,nsj->nsm", self.modal.Bm[k], w)
        Z = np.empty((m_env, n, lam.shape[1]), dtype=complex)
        z = self.z[idx]
        for s in range(n):
            Z[:, s] = z
            z = lam * z + U[:, s]
        self.z[idx] = z
        oi = self.out_idx
        Y = np.einsum("nok,nsk->nso", self.modal.Cm[k][:, oi], Z).real
        Y += np.einsum("noj,nsj->nso", self.modal.D[k][:, oi], w)
        stroke_col = -1
        Y[:, :, stroke_col] += self.modal.lin.static(self.model_payload_kg[idx])[1][
            :, linear_truck.SEAT_STROKE
        ][:, None]
        seat = Y[:, :, 0:3]
        cab = Y[:, :, _CAB_Z] if self.record else Y[:, :, 3]
        weighted = self.seat_meter.process(seat.transpose(1, 0, 2), records=idx)
        self.spine.process(seat[:, :, 2].T, records=idx)
        self.last_w_rms[idx] = np.sqrt(np.mean(weighted**2, axis=0))
        self.last_seat_rms[idx] = np.sqrt(np.mean(seat**2, axis=1))
        self.last_cab_rms[idx] = np.sqrt(np.mean(cab**2, axis=1))
        self.last_seat_acc[idx] = seat[:, -1]
        self.last_bed_n[idx] = f[:, -1]
        self.last_peak_n[idx] = f.max(axis=1)
        self.stroke_m[idx] = Y[:, -1, stroke_col]
        self.recent[idx] = np.roll(self.recent[idx], -1, axis=1)
        self.recent[idx, -1] = self.last_seat_rms[idx, 2] ** 2
        self.recent_count[idx] += 1
        if self.record:
            for j, kk in enumerate(idx.tolist()):
                hist = self.history[kk]
                hist["t"].append(ts[j])
                hist["acc"].append(Y[j, :, :18].reshape(n, 6, 3))
                hist["w"].append(weighted[:, j])
                hist["bed"].append(f[j])
        self.time_s[idx] = t0 + n * dt
        # Landed lumps: spilled ones leave the ledger's body, the rest join the payload.
        if rows.size:
            sp = spill
            np.add.at(self.spilled_kg, env[sp], mass[sp])
            re = env[rest]
            mr = mass[rest]
            np.add.at(self.body_kg, re, mr)
            np.add.at(self.heap_m3, re, mr / self.material.bulk_density_kg_per_m3)
            np.add.at(self.heap_moment[:, 0], re, mr * x[rest])
            np.add.at(self.heap_moment[:, 1], re, mr * y[rest])
            # Its weight now acts at the model heap's centre: keep the moment of the offset.
            np.add.at(self.torque_fix[:, 0], re, -(y[rest] - 0.0) * mr * g)
            np.add.at(self.torque_fix[:, 1], re, (x[rest] - self.heap_centre_x_m) * mr * g)
            changed = np.unique(re)
            if changed.size:
                held = self.body_kg[changed] > 0
                self.heap_centre[changed[held]] = (
                    self.heap_moment[changed[held]] / self.body_kg[changed[held]][:, None]
                )
                self._rebase(changed)

    def wrench_point(self, idx) -> np.ndarray:
        return self.modal.lin.static(self.model_payload_kg[idx])[2]

    def _rebase(self, idx: np.ndarray) -> None:
        """Carry the truck state of ``idx`` to its new payload: same physical motion,
        measured from the new static pose, in the basis of the nearest grid payload."""
        lin, nv = self.modal.lin, self.modal.lin.nv
        x = np.einsum("nij,nj->ni", self.modal.V[self.basis[idx]], self.z[idx]).real
        x[:, :nv] -= lin.equilibrium_shift(self.model_payload_kg[idx], self.body_kg[idx])
        self.model_payload_kg[idx] = self.body_kg[idx]
        self.basis[idx] = self.modal.nearest(self.body_kg[idx])
        self.z[idx] = np.einsum("nij,nj->ni", self.modal.Vinv[self.basis[idx]], x.astype(complex))

    def truck_speed_max(self, idx) -> np.ndarray:
        nv = self.modal.lin.nv
        v = np.einsum("nij,nj->ni", self.modal.V[self.basis[idx]][:, nv:, :], self.z[idx]).real
        return np.abs(v).max(axis=1)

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

    def _ring_down(self, k: int, until_s: float, limit_s: float, block: int = 500) -> None:
        """Free vibration of env ``k``'s truck (nothing in flight or in contact) from now
        until ``until_s`` (the next arrival) or, settling, until the first control-period
        boundary where the seat's last 1 s r.m.s. z is below the settled threshold (or
        ``limit_s``): z_j = lambda^j z, sampled in blocks of ``block`` steps."""
        lam = self.modal.lam[self.basis[k]]
        oi = self.out_idx
        cm = self.modal.Cm[self.basis[k]][oi]
        stroke0 = self.modal.lin.static(np.array([self.model_payload_kg[k]]))[1][0, linear_truck.SEAT_STROKE]
        powers = lam[:, None] ** np.arange(block)[None, :]  # (nx, block)
        step_block = lam**block
        n_sub, dt = self.n_sub, self.dt
        settling = np.isinf(until_s)
        end_s = limit_s if settling else until_s
        # The payload's moment correction is a constant input: decay about its steady state.
        w_c = np.array([0.0, *self.torque_fix[k]])
        z_ss = (self.modal.Bm[self.basis[k]] @ w_c) / (1.0 - lam)
        y_c = (cm @ z_ss).real + self.modal.D[self.basis[k]][oi] @ w_c
        z = self.z[k] - z_ss
        rec = np.array([k])
        while True:
            left = int(round((end_s - self.time_s[k]) / dt))
            if left <= 0:
                break
            nb = min(block, left)
            if settling:
                nb = min(nb, n_sub * max(1, nb // n_sub))
            Y = (cm @ (z[:, None] * powers[:, :nb])).real.T + y_c  # (nb, n_out)
            Y[:, -1] += stroke0
            seat = Y[:, 0:3]
            stop = nb
            if settling:
                # first period boundary whose trailing 1 s seat z r.m.s. is below the threshold
                periods = nb // n_sub
                ms = (seat[: periods * n_sub, 2].reshape(periods, n_sub) ** 2).mean(axis=1)
                w = self.recent.shape[1]
                window = np.concatenate((self.recent[k], ms))
                count = self.recent_count[k] + np.arange(1, periods + 1)
                rms = np.sqrt(np.convolve(window, np.ones(w) / w, mode="valid")[1:])
                ok = np.flatnonzero((rms < self.cfg.settled_seat_rms_mps2) & (count >= w))
                used = periods if not ok.size else int(ok[0]) + 1
                stop = used * n_sub
                self.recent[k] = window[used : used + w]
                self.recent_count[k] += used
            seat = seat[:stop]
            weighted = self.seat_meter.process(seat[:, None, :], records=rec)
            self.spine.process(seat[:, 2:3], records=rec)
            t_block = self.time_s[k] + dt * np.arange(stop)
            if self.record:
                hist = self.history[k]
                hist["t"].append(t_block[:stop])
                hist["acc"].append(Y[:stop, :18].reshape(stop, 6, 3))
                hist["w"].append(weighted[:stop, 0])
                hist["bed"].append(np.zeros(stop))
            j = stop
            z = z * lam**j if j != block else z * step_block
            self.time_s[k] += j * dt
            last = Y[j - 1]
            self.last_seat_acc[k] = last[0:3]
            self.stroke_m[k] = last[-1]
            tail = Y[max(0, j - n_sub) : j]
            self.last_seat_rms[k] = np.sqrt(np.mean(tail[:, 0:3] ** 2, axis=0))
            self.last_cab_rms[k] = np.sqrt(np.mean(tail[:, 3 if not self.record else _CAB_Z] ** 2))
            self.last_w_rms[k] = np.sqrt(np.mean(weighted[max(0, j - n_sub) : j, 0] ** 2, axis=0))
            self.last_bed_n[k] = 0.0
            if stop < nb:
                break
        self.z[k] = z + z_ss

    def _quiet(self, idx: np.ndarray, steps: np.ndarray) -> None:
        """Skip ``steps`` physics steps of trucks at rest: the filters ring down on zeros."""
        for k, s in zip(idx.tolist(), steps.tolist(), strict=True):
            if s <= 0:
                continue
            zeros = np.zeros((s, 1, 3))
            w = self.seat_meter.process(zeros, records=np.array([k]))
            self.spine.process(zeros[:, :, 2], records=np.array([k]))
            if self.record:
                hist = self.history[k]
                hist["t"].append(self.time_s[k] + self.dt * np.arange(s))
                hist["acc"].append(np.zeros((s, 6, 3)))
                hist["w"].append(w[:, 0])
                hist["bed"].append(np.zeros(s))
            self.time_s[k] += s * self.dt
            self.fast_forward_s[k] += s * self.dt
            self.z[k] = 0.0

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
        }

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
