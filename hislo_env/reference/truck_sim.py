"""Stepping the 3D truck and reading its accelerometers at every physics step.

Accelerometers in MuJoCo report proper acceleration (they read +g at rest) in the site
frame. `TruckSim` removes gravity, expressed in the site frame, so the recorded values
are the vibration accelerations a measuring chain with gravity compensation gives: zero
at rest, in the seat's own axes. `mj_step` evaluates sensors and kinematics at the
state it starts from and then integrates, so the values read right after a step belong
to the start of that step; they are time-stamped accordingly and no second
`mj_forward` is needed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from hislo_env.measurement.vibration import remove_gravity
from hislo_env.model.impulse import velocity_jump
from hislo_env.model.truck import TruckModel
from hislo_env.model.truck_mjcf import SENSOR_SITES


@dataclass
class Recording:
    """Accelerations (gravity removed, site frames) sampled at every physics step."""

    t_s: np.ndarray
    acc_mps2: dict[str, np.ndarray]  # site -> (n, 3)

    @property
    def fs_hz(self) -> float:
        return 1.0 / float(self.t_s[1] - self.t_s[0])

    def window(self, t0_s: float, t1_s: float) -> dict[str, np.ndarray]:
        mask = (self.t_s >= t0_s) & (self.t_s < t1_s)
        return {k: v[mask] for k, v in self.acc_mps2.items()}


class TruckSim:
    """One truck model plus its MuJoCo data, started at static equilibrium."""

    def __init__(self, truck: TruckModel):
        self.truck = truck
        self.model = truck.model
        self.data = mujoco.MjData(self.model)
        self._site_ids = np.array([self.model.site(s).id for s in SENSOR_SITES])
        self._sensor_adr = np.array(
            [self.model.sensor_adr[self.model.sensor(f"{s}_acc").id] for s in SENSOR_SITES]
        )
        if np.any(self.model.opt.gravity[:2] != 0.0):
            raise ValueError(f"gravity must point along -z, got {self.model.opt.gravity.tolist()}")
        self._g_mps2 = float(-self.model.opt.gravity[2])
        self.reset()

    def reset(self, qpos: np.ndarray | None = None) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.truck.empty_qpos if qpos is None else qpos
        mujoco.mj_forward(self.model, self.data)

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def site_accelerations(self) -> np.ndarray:
        """(n_sites, 3) vibration accelerations at the sensor sites, gravity removed,
        each in its site frame; the current `mj_forward` results are used."""
        raw = np.stack([self.data.sensordata[a : a + 3] for a in self._sensor_adr])
        rot = self.data.site_xmat[self._site_ids].reshape(-1, 3, 3)
        # The third row of each site rotation is the world z axis in the site frame.
        return remove_gravity(raw, rot[:, 2, :], self._g_mps2)

    def apply_impulse(self, impulse_ns: np.ndarray, point_m: np.ndarray, body: str = "dump_body") -> None:
        """An instantaneous impulse at a point of a body: qvel += M^-1 J^T impulse.

        The mass matrix is refreshed first, so a payload change made just before (the
        material that brings the impulse) is part of the impact."""
        mujoco.mj_forward(self.model, self.data)
        self.data.qvel[:] += velocity_jump(
            self.model, self.data, self.model.body(body).id, [(impulse_ns, point_m)]
        )
        mujoco.mj_forward(self.model, self.data)

    def body_point(self, point_truck_m: np.ndarray) -> np.ndarray:
        """Current world position of a point given in the truck frame at the design pose
        and attached to the dump body."""
        b = self.truck.body_id
        local = np.asarray(point_truck_m, dtype=float) - self.truck.layout.body_pivot_m
        return self.data.xpos[b] + self.data.xmat[b].reshape(3, 3) @ local

    def run(self, duration_s: float, before_step: Callable[[TruckSim], None] | None = None) -> Recording:
        """Step for ``duration_s``, recording every step; ``before_step`` may set
        applied forces (``data.qfrc_applied`` / ``xfrc_applied``) or add impulses."""
        n = int(round(duration_s / self.model.opt.timestep))
        t = np.zeros(n)
        acc = np.zeros((n, len(SENSOR_SITES), 3))
        for i in range(n):
            if before_step is not None:
                before_step(self)
            t[i] = self.data.time
            mujoco.mj_step(self.model, self.data)
            acc[i] = self.site_accelerations()
        return Recording(t, {s: acc[:, k] for k, s in enumerate(SENSOR_SITES)})
