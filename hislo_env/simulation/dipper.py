"""The shovel's dipper over the truck: hoist height, bottom-door release, lump emission.

Release model (an emitter at the door, no lumps are simulated inside the dipper):

- the agent commands a release rate R_cmd (kg/s) in [0, R_max]; the door's flow follows
  it with a slew limit of R_max / ``door_opening_time_s`` (the door does not slam from
  shut to wide open in one step);
- the door opening phi in [0, 1] that carries a flow R follows the Beverloo law of
  granular discharge through an orifice, R proportional to phi^2.5; the material leaves
  the open area phi A_door with the speed v = R / (rho_bulk phi A_door), downward, plus
  the dipper's own hoist velocity. At the maximum rate and the default door this is
  about 2 m/s;
- mass released by the door becomes a lump when it reaches the next lump's mass (sizes
  drawn by `LumpSizer`); the lump appears with its top at the door, at a random place
  in the door opening that no other lump occupies. If none is free, it waits: the door
  cannot discharge faster than lumps clear it.

Height: the agent commands the door height above the body floor in
[min_height, max_height]; the dipper moves toward it at most at ``hoist_speed_mps`` and
never lower than ``pile_clearance_m`` above the material under the door.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hislo_env.config.schema import MaterialConfig, ShovelConfig
from hislo_env.simulation.pile import LUMP_GAP_M


@dataclass
class DoorPlan:
    """Door flow and hoist motion over the substeps of one control step."""

    rate_kg_per_s: np.ndarray  # (n,) flow during each substep
    height_m: np.ndarray  # (n,) door height above the floor at the start of each substep
    hoist_speed_mps: np.ndarray  # (n,) vertical dipper speed during each substep


class Dipper:
    """State of the dipper during one pass."""

    def __init__(self, shovel: ShovelConfig, material: MaterialConfig, floor_z_m: float):
        self.shovel = shovel
        self.material = material
        self.floor_z_m = floor_z_m
        self.max_height_m = shovel.max_door_height_above_ground_m - floor_z_m
        self.min_height_m = shovel.min_height_above_floor_m
        if self.max_height_m <= self.min_height_m:
            raise ValueError(
                f"max_door_height_above_ground_m = {shovel.max_door_height_above_ground_m} leaves no room "
                f"above the floor at {floor_z_m:.2f} m for min_height_above_floor_m = {self.min_height_m}"
            )
        # A lump leaves the door with its top at the door: the door must stay a lump's
        # diameter above whatever is under it, or lumps would start inside it.
        for name in ("min_height_above_floor_m", "pile_clearance_m"):
            value = getattr(shovel, name)
            if value < material.max_diameter_m + LUMP_GAP_M:
                raise ValueError(
                    f"shovel {name} = {value} m is less than the largest lump (material "
                    f"max_diameter_m = {material.max_diameter_m} m) plus the {LUMP_GAP_M} m launch gap: "
                    "lumps could not leave the door without starting inside the material"
                )
        self.door_area_m2 = shovel.door_length_m * shovel.door_width_m
        self.reset()

    def reset(self) -> None:
        self.present = False
        self.height_m = self.max_height_m
        self.rate_kg_per_s = 0.0
        self.spot_m = np.zeros(2)
        self.released_kg = 0.0  # released by the door but not yet a lump
        self.pending: tuple[float, float] | None = None  # (mass, radius) of the next lump

    def arrive(self, spot_m: np.ndarray) -> None:
        """A full dipper arrives over the truck at its top height, door shut."""
        self.present = True
        self.height_m = self.max_height_m
        self.rate_kg_per_s = 0.0
        self.spot_m = np.asarray(spot_m, dtype=float)
        self.released_kg = 0.0
        self.pending = None

    def leave(self) -> None:
        self.present = False
        self.rate_kg_per_s = 0.0
        self.released_kg = 0.0
        self.pending = None

    def plan(
        self, rate_cmd: float, height_cmd: float, floor_limit_m: float, remaining_kg: float, n: int, dt: float
    ) -> DoorPlan:
        """Door flow and height over the next ``n`` substeps of ``dt`` s, and advance
        the dipper's state to the end of them. ``floor_limit_m`` is the lowest door
        height the material under the door allows; ``remaining_kg`` what the dipper
        still holds (not yet emitted as lumps)."""
        slew = self.shovel.max_release_rate_kg_per_s / max(self.shovel.door_opening_time_s, dt)
        steps = np.arange(1, n + 1)
        rate = self.rate_kg_per_s + np.clip(
            rate_cmd - self.rate_kg_per_s, -slew * dt * steps, slew * dt * steps
        )
        # The dipper holds what it holds: no flow beyond the remaining mass.
        room = max(remaining_kg - self.released_kg, 0.0)
        cum = np.cumsum(rate) * dt
        rate = np.where(cum <= room, rate, np.maximum(0.0, room - (cum - rate * dt)) / dt)
        target = float(np.clip(max(height_cmd, floor_limit_m), self.min_height_m, self.max_height_m))
        move = np.clip(
            target - self.height_m,
            -self.shovel.hoist_speed_mps * dt * steps,
            self.shovel.hoist_speed_mps * dt * steps,
        )
        heights_end = self.height_m + move
        heights_start = np.concatenate(([self.height_m], heights_end[:-1]))
        speed = (heights_end - heights_start) / dt
        self.rate_kg_per_s = float(rate[-1]) if n else self.rate_kg_per_s
        self.height_m = float(heights_end[-1]) if n else self.height_m
        return DoorPlan(rate, heights_start, speed)

    def opening(self, rate_kg_per_s: float) -> float:
        """Door opening phi in [0, 1] that carries ``rate_kg_per_s`` (Beverloo, R ~ phi^2.5)."""
        return float((rate_kg_per_s / self.shovel.max_release_rate_kg_per_s) ** 0.4)

    def exit_speed_mps(self, rate_kg_per_s: float) -> float:
        """Speed of the material leaving the door opening (continuity of the bulk flow)."""
        phi = self.opening(rate_kg_per_s)
        if phi <= 0.0:
            return 0.0
        return rate_kg_per_s / (self.material.bulk_density_kg_per_m3 * phi * self.door_area_m2)

    def candidate_positions(self, rng: np.random.Generator, radius_m: float, n: int) -> np.ndarray:
        """``n`` random places (n x 2, world x, y) for a lump's centre in the door opening,
        with the lump inside it (z is set by the caller from the door height)."""
        half = np.maximum(np.array([self.shovel.door_length_m, self.shovel.door_width_m]) / 2 - radius_m, 0.0)
        return self.spot_m + half * rng.uniform(-1.0, 1.0, size=(n, 2))
