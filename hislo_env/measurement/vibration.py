"""From the raw sensor data of every physics step to vibration measures.

Each physics step contributes one row of MuJoCo sensor data: the six accelerometers
(proper acceleration in their site frames), the six site orientations, and the net
contact force of the material on the dump body. `VibrationMeter.process` takes the rows
of one control step and

- removes gravity in each site frame (a = reading + R^T g), giving vibration
  accelerations that are zero at rest, in the seat's own axes;
- feeds the seat x, y, z into an ISO 2631-1 `StreamingWeighting` (Wd, Wd, Wk with the
  health factors 1.4, 1.4, 1) and seat z into an ISO 2631-5 `StreamingSpineDose`, so
  a_w, VDV and the spine dose since the episode start are exact at every step without
  re-filtering history;
- optionally keeps the whole history (for evaluation and plots).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hislo_env.iso2631 import StreamingSpineDose, StreamingWeighting
from hislo_env.iso2631.exposure import K_FACTORS

# The fast tier measures many envs at once with the batched forms of the same filters.
from hislo_env.iso2631.spine import spine_sos  # noqa: F401  (and their filters, as linear systems)
from hislo_env.iso2631.streaming import BatchSpineDose, BatchWeighting  # noqa: F401
from hislo_env.iso2631.weighting import weighting_sos  # noqa: F401
from hislo_env.model.scene import LoadingScene
from hislo_env.model.truck_mjcf import SENSOR_SITES

SEAT = SENSOR_SITES.index("seat")
CAB = SENSOR_SITES.index("cab_floor")
HEALTH_K = K_FACTORS["health"]  # the seat total and the reward use the health factors


def remove_gravity(acc_raw: np.ndarray, z_axis_in_site: np.ndarray, g_mps2: float) -> np.ndarray:
    """Vibration acceleration from accelerometer readings (..., 3), which measure the
    proper acceleration a - g: a = reading + R^T g = reading - g_mps2 (world z in the site
    frame) for gravity of magnitude ``g_mps2`` along -z."""
    return acc_raw - g_mps2 * z_axis_in_site


def gravity_free(acc_raw: np.ndarray, quat: np.ndarray, g_mps2: float) -> np.ndarray:
    """`remove_gravity` with the site orientations as quaternions (..., 4, w x y z)."""
    w, x, y, z = (quat[..., i] for i in range(4))
    # Third row of the site rotation matrix: the world z axis seen in the site frame.
    zrow = np.stack((2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)), axis=-1)
    return remove_gravity(acc_raw, zrow, g_mps2)


@dataclass
class StepVibration:
    """Measures of one control step."""

    seat_acc_mps2: np.ndarray  # (3,) last physics step
    seat_weighted_rms_mps2: np.ndarray  # (3,) r.m.s. of the weighted seat signal over the step
    seat_rms_mps2: np.ndarray  # (3,) unweighted seat r.m.s. over the step
    cab_rms_mps2: float  # unweighted cab-floor z r.m.s. over the step
    bed_force_n: float  # vertical force of active material on the body, last physics step
    bed_force_peak_n: float  # largest of it during the step


@dataclass
class History:
    """Per-physics-step signals of a whole episode (when recording)."""

    t_s: list = field(default_factory=list)
    acc_mps2: list = field(default_factory=list)  # (n, 6, 3)
    seat_weighted_mps2: list = field(default_factory=list)  # (n, 3)
    bed_force_n: list = field(default_factory=list)  # (n,)

    def arrays(self) -> dict[str, np.ndarray]:
        if not self.t_s:
            return {
                "t_s": np.zeros(0),
                "acc_mps2": np.zeros((0, len(SENSOR_SITES), 3)),
                "seat_weighted_mps2": np.zeros((0, 3)),
                "bed_force_n": np.zeros(0),
            }
        return {
            k: np.concatenate(getattr(self, k))
            for k in ("t_s", "acc_mps2", "seat_weighted_mps2", "bed_force_n")
        }


class VibrationMeter:
    def __init__(self, scene: LoadingScene, record: bool = False):
        m = scene.model
        self.fs_hz = 1.0 / m.opt.timestep
        self.g_mps2 = float(-m.opt.gravity[2])
        self.record = record
        self._acc_cols = (scene.acc_adr[:, None] + np.arange(3)).ravel()
        self._quat_cols = (scene.quat_adr[:, None] + np.arange(4)).ravel()
        # The measures read the seat and the cab floor only: their columns alone (the same
        # floats, gravity removed site by site); a recorded history takes every site.
        read = np.array([SEAT, CAB])
        self._read_acc_cols = (scene.acc_adr[read, None] + np.arange(3)).ravel()
        self._read_quat_cols = (scene.quat_adr[read, None] + np.arange(4)).ravel()
        self._bed_col = scene.bed_adr + 2
        self.seat = StreamingWeighting(self.fs_hz, ("Wd", "Wd", "Wk"), HEALTH_K)
        self.spine = StreamingSpineDose(self.fs_hz)
        self.reset()

    def reset(self) -> None:
        self.seat.reset()
        self.spine.reset()
        self.history = History()

    def process(self, t_s: np.ndarray, rows: np.ndarray) -> StepVibration:
        """Take the sensor rows (n, nsensordata) of one control step, sampled at ``t_s``."""
        n = rows.shape[0]
        read = gravity_free(
            rows[:, self._read_acc_cols].reshape(n, 2, 3),
            rows[:, self._read_quat_cols].reshape(n, 2, 4),
            self.g_mps2,
        )
        seat, cab_z = read[:, 0], read[:, 1, 2]
        weighted = self.seat.process(seat)
        self.spine.process(seat[:, 2])
        # The contact sensor reports the force the body exerts on the material; the
        # material pushes down on the body with the same magnitude.
        bed = rows[:, self._bed_col]
        if self.record:  # every site, for the history (the seat's and cab's the same floats)
            acc = gravity_free(
                rows[:, self._acc_cols].reshape(n, -1, 3),
                rows[:, self._quat_cols].reshape(n, -1, 4),
                self.g_mps2,
            )
            self.history.t_s.append(np.array(t_s, dtype=float))
            self.history.acc_mps2.append(acc)
            self.history.seat_weighted_mps2.append(weighted)
            self.history.bed_force_n.append(bed.copy())
        return StepVibration(
            seat_acc_mps2=seat[-1].copy(),
            seat_weighted_rms_mps2=np.sqrt(np.mean(weighted**2, axis=0)),
            seat_rms_mps2=np.sqrt(np.mean(seat**2, axis=0)),
            cab_rms_mps2=float(np.sqrt(np.mean(cab_z**2))),
            bed_force_n=float(bed[-1]),
            bed_force_peak_n=float(bed.max()),
        )

    def process_quiet(self, t0_s: float, n: int) -> None:
        """``n`` samples of a truck at rest (zero vibration) from ``t0_s`` on: the
        filters ring down on them exactly as they would on the simulated silence."""
        zeros = np.zeros((n, 3))
        weighted = self.seat.process(zeros)
        self.spine.process(zeros[:, 2])
        if self.record:
            self.history.t_s.append(t0_s + np.arange(n) / self.fs_hz)
            self.history.acc_mps2.append(np.zeros((n, len(SENSOR_SITES), 3)))
            self.history.seat_weighted_mps2.append(weighted)
            self.history.bed_force_n.append(np.zeros(n))

    # Measures since the episode start.
    @property
    def seat_aw_mps2(self) -> np.ndarray:
        """(x, y, z, total with k factors)."""
        return np.append(self.seat.aw, self.seat.aw_total)

    @property
    def seat_vdv(self) -> np.ndarray:
        """(x, y, z, total with k factors), m/s^1.75."""
        return np.append(self.seat.vdv, self.seat.vdv_total)

    @property
    def weighted_energy(self) -> float:
        """sum_i k_i^2 integral a_wi^2 dt (m^2/s^3): the exposure that a_v averages."""
        return float(np.dot(np.square(HEALTH_K), self.seat.energy))

    @property
    def spine_dose_mps2(self) -> float:
        return float(self.spine.dose_mps2)
