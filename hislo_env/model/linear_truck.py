"""The MuJoCo truck as a linear state-space model, at several payloads: the truck of the
fast tier (``hislo/GentleDumpFast-v2``).

The truck is a spring-damper network about its static pose (`hislo_env.model.equilibrium`),
so about that pose it is linear to the amplitude of a dumped pass (the fast-tier bench
measures how closely). For each payload of a grid this module

1. puts the payload into the dump body (`TruckModel.set_payload`: a heap of the
   material's bulk density at the layout's payload centre) and finds the static pose;
2. differentiates MuJoCo's own forward dynamics there by central finite differences in
   the tangent space (`mj_integratePos`, so the chassis's free joint is handled):
   d qacc / d(q, v, w) and d y / d(q, v, w), with the input w the wrench
   (force, torque; world axes) applied to the dump body at its centre of mass through
   ``xfrc_applied``, and the outputs y the gravity-free accelerations of the six sensor
   sites in their own frames (what `hislo_env.measurement.vibration` makes of the
   accelerometers) and the seat suspension position;
3. discretises the continuous model x' = A x + B w with the simulation's integrator,
   step and input held over the step: MuJoCo's RK4 applied to a linear system is exactly
   x+ = (I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24) x + h (I + hA/2 + (hA)^2/6 + (hA)^3/24) B w,
   so the linear truck carries the full env's own integration error (RK4 at 2 ms
   misses the converged seat r.m.s. by up to 4.6 %, docs/truck_model.md) instead of
   differing from it by that much. The output is the one MuJoCo's sensors report after
   ``mj_step``: y_k = C x_k + D w_k, at the state the step started from.

The state x is (dq, v): the tangent-space displacement from the static pose *at that
payload* and the joint velocities. The static poses themselves are kept (relative to the
empty truck's), so a simulator that moves between payloads re-expresses its state
(`LinearTruck.equilibrium_shift`), which is how a landed lump's weight excites the truck.
Between grid payloads every matrix is interpolated linearly (`LinearTruck.at`); the
grid is fine enough that this moves the natural frequencies by well under 1 %
(tests/test_fast_tier.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

from hislo_env.model.layout import RigidPart
from hislo_env.model.truck import TruckModel
from hislo_env.model.truck_mjcf import SENSOR_SITES

N_WRENCH = 6  # force (3) and torque (3) on the dump body, world axes, about its centre of mass
# Outputs: (site, axis) accelerations in the site frames, then the seat suspension position.
OUTPUT_NAMES = [f"{site}_{axis}" for site in SENSOR_SITES for axis in "xyz"] + ["seat_stroke_m"]
SEAT_STROKE = len(OUTPUT_NAMES) - 1


def heap_part(
    mass_kg: float, truck: TruckModel, bulk_density_kg_per_m3: float, repose_deg: float
) -> RigidPart:
    """The payload as a cone of loose material standing on the body floor at the layout's
    payload centre (the shape a pass takes at its angle of repose), its walls ignored:
    centre of mass a quarter of its height above the floor, solid-cone inertia."""
    g = truck.setup.truck.geometry
    volume = mass_kg / bulk_density_kg_per_m3
    slope = np.tan(np.radians(repose_deg))
    # V = pi R^2 h / 3 with h = R tan(slope)
    radius = (3.0 * volume / (np.pi * slope)) ** (1.0 / 3.0)
    height = radius * slope
    com = np.array([truck.layout.payload_cg_x_m, 0.0, g.body_floor_z_m + height / 4.0])
    i_axis = 0.3 * mass_kg * radius**2
    i_cross = mass_kg * (3.0 / 20.0 * radius**2 + 3.0 / 80.0 * height**2)
    return RigidPart(float(mass_kg), com, np.diag([i_cross, i_cross, i_axis]))


@dataclass(frozen=True)
class LinearTruck:
    """Discrete-time linear truck models on a payload grid (SI units throughout).

    Shapes: ``payloads_kg`` (K,), ``A`` (K, nx, nx), ``B`` (K, nx, 6), ``C`` (K, ny, nx),
    ``D`` (K, ny, 6), ``q_static`` (K, nv): static pose relative to the empty truck's
    (tangent space), ``y_static`` (K, ny): outputs at rest (zero accelerations, the seat
    position), ``wrench_point_m`` (K, 3): world point the wrench's torque is taken about
    (the dump body's centre of mass in the static pose), ``body_pose_m`` (K, 3): the dump
    body pivot's world position (maps the truck frame to the world)."""

    timestep_s: float
    integrator: str
    payloads_kg: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    q_static: np.ndarray
    y_static: np.ndarray
    wrench_point_m: np.ndarray
    nv: int
    mujoco_version: str

    @property
    def nx(self) -> int:
        return int(self.A.shape[1])

    def weights(self, payload_kg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grid interval and interpolation weight of each payload (clamped to the grid)."""
        p = np.clip(np.asarray(payload_kg, dtype=float), self.payloads_kg[0], self.payloads_kg[-1])
        i = np.clip(np.searchsorted(self.payloads_kg, p, side="right") - 1, 0, len(self.payloads_kg) - 2)
        w = (p - self.payloads_kg[i]) / (self.payloads_kg[i + 1] - self.payloads_kg[i])
        return i, w

    def at(self, payload_kg: np.ndarray) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) interpolated at each payload: (..., nx, nx) etc."""
        i, w = self.weights(payload_kg)
        w = np.asarray(w)[..., None, None]
        return tuple(m[i] + w * (m[i + 1] - m[i]) for m in (self.A, self.B, self.C, self.D))

    @cached_property
    def _static_table(self) -> tuple[np.ndarray, np.ndarray]:
        """q_static, y_static and wrench_point_m side by side, and their steps between grid
        payloads: one interpolation gives all three."""
        table = np.concatenate((self.q_static, self.y_static, self.wrench_point_m), axis=1)
        return table, table[1:] - table[:-1]

    def static(self, payload_kg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_static, y_static, wrench_point_m) interpolated at each payload."""
        i, w = self.weights(payload_kg)
        table, step = self._static_table
        values = table[i] + np.asarray(w)[..., None] * step[i]
        nv, ny = self.q_static.shape[1], self.y_static.shape[1]
        return values[..., :nv], values[..., nv : nv + ny], values[..., nv + ny :]

    def equilibrium_shift(self, old_kg: np.ndarray, new_kg: np.ndarray) -> np.ndarray:
        """Change of the static pose (tangent space, (..., nv)) from payload old to new."""
        return self.static(new_kg)[0] - self.static(old_kg)[0]

    def save(self, path: str | Path) -> None:
        np.savez_compressed(
            path,
            timestep_s=self.timestep_s,
            integrator=self.integrator,
            payloads_kg=self.payloads_kg,
            A=self.A,
            B=self.B,
            C=self.C,
            D=self.D,
            q_static=self.q_static,
            y_static=self.y_static,
            wrench_point_m=self.wrench_point_m,
            nv=self.nv,
            mujoco_version=self.mujoco_version,
        )

    @staticmethod
    def load(path: str | Path) -> LinearTruck:
        with np.load(path) as f:
            return LinearTruck(
                timestep_s=float(f["timestep_s"]),
                integrator=str(f["integrator"]),
                payloads_kg=f["payloads_kg"],
                A=f["A"],
                B=f["B"],
                C=f["C"],
                D=f["D"],
                q_static=f["q_static"],
                y_static=f["y_static"],
                wrench_point_m=f["wrench_point_m"],
                nv=int(f["nv"]),
                mujoco_version=str(f["mujoco_version"]),
            )


def _outputs(
    model: mujoco.MjModel, data: mujoco.MjData, site_ids: np.ndarray, seat_qadr: int, adrs=None
) -> np.ndarray:
    """Gravity-free site accelerations (site frames) and the seat position, after mj_forward."""
    g = float(-model.opt.gravity[2])
    acc = np.empty((len(site_ids), 3))
    adrs = _accelerometer_adr(model, site_ids) if adrs is None else adrs
    for k, (sid, adr) in enumerate(zip(site_ids, adrs, strict=True)):
        zrow = data.site_xmat[sid].reshape(3, 3)[2]  # world z seen in the site frame
        acc[k] = data.sensordata[adr : adr + 3] - g * zrow
    return np.append(acc.ravel(), data.qpos[seat_qadr])


def _accelerometer_adr(model: mujoco.MjModel, site_ids: np.ndarray) -> list[int]:
    """sensordata address of each site's accelerometer."""
    return [int(model.sensor_adr[_accelerometer_of(model, int(s))]) for s in site_ids]


def _accelerometer_of(model: mujoco.MjModel, site_id: int) -> int:
    for s in range(model.nsensor):
        if (
            int(model.sensor_type[s]) == int(mujoco.mjtSensor.mjSENS_ACCELEROMETER)
            and int(model.sensor_objid[s]) == site_id
        ):
            return s
    raise KeyError(f"no accelerometer on site {model.site(site_id).name!r}")


def linearize_at(truck: TruckModel, eps: float = 1e-6) -> dict[str, np.ndarray]:
    """Continuous-time (A, B, C, D) of ``truck`` (its present payload) about its static
    pose, and that pose. Central differences: d qacc and d outputs per tangent-space
    displacement, velocity and wrench component."""
    m = truck.model
    q0 = truck.static_pose()
    data = mujoco.MjData(m)
    body = truck.body_id
    site_ids = np.array([m.site(s).id for s in SENSOR_SITES])
    seat_qadr = int(m.jnt_qposadr[m.joint(truck.names.seat_joint).id])
    adrs = _accelerometer_adr(m, site_ids)  # looked up once, not at every difference
    nv = m.nv

    def evaluate(dq: np.ndarray, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = q0.copy()
        mujoco.mj_integratePos(m, q, dq, 1.0)
        data.qpos[:] = q
        data.qvel[:] = v
        data.xfrc_applied[:] = 0.0
        data.xfrc_applied[body] = w
        mujoco.mj_forward(m, data)
        return data.qacc.copy(), _outputs(m, data, site_ids, seat_qadr, adrs)

    zero_v, zero_w = np.zeros(nv), np.zeros(N_WRENCH)
    acc0, y0 = evaluate(np.zeros(nv), zero_v, zero_w)
    ny = y0.size
    dacc = np.zeros((nv, 2 * nv + N_WRENCH))
    dy = np.zeros((ny, 2 * nv + N_WRENCH))
    # qacc is linear in the applied wrench: any step is exact; 1 N (N m) keeps it small.
    scales = np.concatenate((np.full(2 * nv, eps), np.full(N_WRENCH, 1.0)))
    for col in range(2 * nv + N_WRENCH):
        h = scales[col]
        plus, minus = (
            [np.zeros(nv), zero_v.copy(), zero_w.copy()],
            [np.zeros(nv), zero_v.copy(), zero_w.copy()],
        )
        part, idx = (0, col) if col < nv else ((1, col - nv) if col < 2 * nv else (2, col - 2 * nv))
        plus[part][idx] = h
        minus[part][idx] = -h
        ap, yp = evaluate(*plus)
        am, ym = evaluate(*minus)
        dacc[:, col] = (ap - am) / (2 * h)
        dy[:, col] = (yp - ym) / (2 * h)
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, :] = dacc[:, : 2 * nv]
    B = np.zeros((2 * nv, N_WRENCH))
    B[nv:, :] = dacc[:, 2 * nv :]
    data.qpos[:] = q0
    data.qvel[:] = 0.0
    data.xfrc_applied[:] = 0.0
    mujoco.mj_forward(m, data)
    rest_dq = np.zeros(nv)
    mujoco.mj_differentiatePos(m, rest_dq, 1.0, truck.empty_qpos, q0)
    return {
        "A": A,
        "B": B,
        "C": dy[:, : 2 * nv],
        "D": dy[:, 2 * nv :],
        "q_static": rest_dq,
        "y_static": y0,
        "wrench_point_m": data.xipos[body].copy(),
        "residual_acc": acc0,
    }


def rk4_discretize(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's RK4 step of x' = A x + B w with w held over the step (exact for a linear system)."""
    n = A.shape[0]
    hA = h * A
    hA2 = hA @ hA
    hA3 = hA2 @ hA
    phi = np.eye(n) + hA + hA2 / 2 + hA3 / 6 + hA3 @ hA / 24
    gamma = h * (np.eye(n) + hA / 2 + hA2 / 6 + hA3 / 24) @ B
    return phi, gamma


def euler_discretize(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Semi-implicit Euler as MuJoCo's Euler integrator does it (velocity first, then position)."""
    nv = A.shape[0] // 2
    phi = np.eye(A.shape[0])
    phi[nv:, :] += h * A[nv:, :]
    phi[:nv, :] += h * phi[nv:, :]
    gamma = np.zeros_like(B)
    gamma[nv:] = h * B[nv:]
    gamma[:nv] = h * gamma[nv:]
    return phi, gamma


def build(
    truck: TruckModel,
    payloads_kg: np.ndarray,
    bulk_density_kg_per_m3: float,
    repose_deg: float,
    progress=None,
) -> LinearTruck:
    """Linearise ``truck`` (empty; its payload is restored afterwards) at every payload."""
    m = truck.model
    integrator = mujoco.mjtIntegrator(int(m.opt.integrator)).name
    if integrator == "mjINT_RK4":
        discretize = rk4_discretize
    elif integrator == "mjINT_EULER":
        discretize = euler_discretize
    else:
        raise ValueError(
            "the linear truck reproduces MuJoCo's RK4 and Euler steps; "
            f"the truck integrates with {integrator}"
        )
    h = float(m.opt.timestep)
    saved = truck.payload
    mats: dict[str, list[np.ndarray]] = {
        k: [] for k in ("A", "B", "C", "D", "q_static", "y_static", "wrench_point_m")
    }
    try:
        for p in np.asarray(payloads_kg, dtype=float):
            truck.set_payload(heap_part(p, truck, bulk_density_kg_per_m3, repose_deg) if p > 0 else None)
            lin = linearize_at(truck)
            phi, gamma = discretize(lin["A"], lin["B"], h)
            for key, value in (("A", phi), ("B", gamma), ("C", lin["C"]), ("D", lin["D"])):
                mats[key].append(value)
            for key in ("q_static", "y_static", "wrench_point_m"):
                mats[key].append(lin[key])
            if progress is not None:
                progress()
    finally:
        truck.set_payload(saved)
    return LinearTruck(
        timestep_s=h,
        integrator=integrator,
        payloads_kg=np.asarray(payloads_kg, dtype=float),
        **{k: np.array(v) for k, v in mats.items()},
        nv=m.nv,
        mujoco_version=mujoco.__version__,
    )
