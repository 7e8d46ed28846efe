"""What the simulator hands the env once per step: its state as a plain record, so
that the env (and anything above it) reads values, not the simulator's sub-objects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    """The simulator's state after a step (or at reset), as the env reads it."""

    time_s: float
    pass_index: int
    phase: str
    dipper_height_m: float
    dipper_remaining_kg: float
    release_rate_kg_per_s: float
    time_in_pass_s: float  # since the present pass arrived (0 with no dipper over the truck)
    pile_under_door_m: float  # material under the door above the floor
    masses_kg: dict[str, float]  # the mass ledger (info's mass_* entries)
    seat_stroke_m: float  # seat suspension position
    seat_weighted_rms_mps2: np.ndarray  # (3,) over the last step
    cab_rms_mps2: float
    seat_acc_mps2: np.ndarray  # (3,) last physics step
    bed_force_n: float  # last physics step
    bed_force_peak_n: float  # largest in the last step
    seat_aw_mps2: np.ndarray  # (4,) since the start: x, y, z, total
    seat_vdv: np.ndarray  # (4,)
    spine_dose_mps2: float
    weighted_energy: float  # sum_i k_i^2 integral a_wi^2 dt, m^2/s^3
    cycle_time_s: float
    over_truck_s: float
    fast_forward_s: float
