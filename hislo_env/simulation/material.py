"""Material as discrete lumps: sizes, emission, settling into the truck, spilling, and
the mass ledger that says where every kilogram is.

Life of a lump: launched at the dipper door with a size, mass, position and velocity ->
in free flight (computed in closed form: nothing acts on it but gravity, so there is
nothing to integrate) -> inserted into MuJoCo as a free body (a parked pool body is
woken) about a metre above whatever lies under it -> hitting, bouncing, piling (contacts)
-> either *settled* in the body or *spilled*:

- settled: once it moves at less than ``settle_speed_mps`` relative to the body at
  ``settle_checks`` consecutive checks (one per control period) while inside the body,
  it joins the body's rigid payload (its
  mass, centre of mass and sphere inertia; its small remaining momentum relative to
  the body is handed to the body as an impulse, so momentum is conserved) and its bulk
  volume is added to the pile columns; the free body is parked again for reuse;
- spilled: a lump that falls outside the body below its rim, or reaches the ground, is
  parked and counted as spilled.

With ``absorb=False`` settled lumps stay free bodies to the end: the full-contact model
that the absorption shortcut is validated against.

Ledger (kg): dug + initial = in dipper + airborne + in body + spilled, exactly, at every
check; "in body" is the initial payload (material already in the truck at the start, 0
unless the episode's conditions set one) plus the absorbed payload plus the loose lumps
inside the body volume.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from hislo_env.config.schema import MaterialConfig
from hislo_env.model.impulse import velocity_jump
from hislo_env.model.layout import RigidPart
from hislo_env.model.runtime import sphere_inertia_kg_m2
from hislo_env.model.scene import LoadingScene
from hislo_env.model.truck_mjcf import MATERIAL_CONTYPE, SURFACE_CONTYPE
from hislo_env.simulation.pile import LUMP_GAP_M, Pile


def sphere_mass_kg(diameter_m: float | np.ndarray, density_kg_per_m3: float) -> float | np.ndarray:
    return density_kg_per_m3 * np.pi / 6.0 * np.asarray(diameter_m) ** 3


def sphere_diameter_m(mass_kg: float, density_kg_per_m3: float) -> float:
    return float((6.0 * mass_kg / (np.pi * density_kg_per_m3)) ** (1.0 / 3.0))


class LumpSizer:
    """Draws lump diameters from the material's clipped log-normal distribution and
    makes the masses of one pass add up exactly to the pass mass: when what would be
    left after the next lump is less than the smallest lump, the next lump takes it all
    (so every lump is at least ``min_diameter_m``)."""

    def __init__(self, material: MaterialConfig):
        self.material = material
        self.min_mass_kg = float(sphere_mass_kg(material.min_diameter_m, material.particle_density_kg_per_m3))

    def draw(self, rng: np.random.Generator, remaining_kg: float) -> tuple[float, float]:
        """(mass_kg, radius_m) of the next lump out of ``remaining_kg``."""
        mat = self.material
        d = float(
            np.clip(
                mat.median_diameter_m * mat.geometric_std ** rng.standard_normal(),
                mat.min_diameter_m,
                mat.max_diameter_m,
            )
        )
        mass = float(sphere_mass_kg(d, mat.particle_density_kg_per_m3))
        if remaining_kg - mass < self.min_mass_kg:
            mass = remaining_kg
        return mass, sphere_diameter_m(mass, mat.particle_density_kg_per_m3) / 2.0


@dataclass
class Lump:
    slot: int
    mass_kg: float
    radius_m: float
    pass_index: int
    emitted_s: float
    slow_checks: int = 0
    trace: LumpRecord | None = None  # its record, when the material model traces lumps


@dataclass
class LumpRecord:
    """One lump's life for a study of what spills (`MaterialModel.lump_trace`): where and
    when it entered the physics (truck frame at the design pose, m; s), its size, the material
    in the body then (kg: the ledger's "in body", as `masses`), and its outcome: "settled",
    "spilled" (with the truck-frame point where it was found outside the body, m) or "loose"
    (still moving when the episode ended)."""

    t_s: float
    x_m: float
    y_m: float
    z_m: float
    vz_mps: float
    mass_kg: float
    radius_m: float
    pass_index: int
    body_kg: float
    outcome: str = "loose"
    spill_point_m: tuple[float, float, float] | None = None


@dataclass(eq=False)
class FlyingLump:
    """A lump between the door and its insertion into the physics: free fall."""

    mass_kg: float
    radius_m: float
    pass_index: int
    t0_s: float
    p0_m: np.ndarray
    v0_mps: np.ndarray
    insert_s: float

    def state(self, t_s: float, g_mps2: float) -> tuple[np.ndarray, np.ndarray]:
        tau = t_s - self.t0_s
        return (
            self.p0_m + self.v0_mps * tau - np.array([0.0, 0.0, 0.5 * g_mps2 * tau * tau]),
            self.v0_mps - np.array([0.0, 0.0, g_mps2 * tau]),
        )


@dataclass
class Ledger:
    """Where the dug material is (kg)."""

    dug_kg: float = 0.0
    initial_kg: float = 0.0  # in the body at the start (domain randomisation's initial payload)
    dipper_kg: float = 0.0
    absorbed_kg: float = 0.0
    spilled_kg: float = 0.0
    pile_overflow_m3: float = 0.0  # bulk volume that found no pile column
    insert_lifts: int = 0  # insertions raised out of the pile's height field
    insert_lift_m: float = 0.0  # their summed lift
    absorbed_count: int = 0
    spilled_count: int = 0
    emitted_count: int = 0
    by_pass_spilled_kg: dict[int, float] = field(default_factory=dict)


class MaterialModel:
    """The lump pool of one scene and the bookkeeping of the material."""

    def __init__(
        self,
        scene: LoadingScene,
        data: mujoco.MjData,
        pile: Pile,
        absorb: bool = True,
        settle_speed_mps: float = 0.3,
        settle_checks: int = 1,
    ):
        self.scene = scene
        self.model = scene.model
        self.data = data
        self.pile = pile
        self.absorb = absorb
        self.settle_speed_mps = settle_speed_mps
        self.settle_checks = settle_checks
        # A list to append a `LumpRecord` of every lump woken (None: not traced). Recording
        # only reads the state: the episode is the same with or without it.
        self.lump_trace: list[LumpRecord] | None = None
        self.material = scene.material
        self.truck = scene.truck
        # Report the initial payload in the ledger (an env built with conditions).
        self.track_initial = False
        g = self.truck.setup.truck.geometry
        # Body volume in the truck frame at the design pose (x from tail to canopy front).
        self._inside_x = (g.body_tail_x_m - 0.2, g.body_canopy_front_x_m + 0.2)
        self._inside_y = g.body_inside_width_m / 2 + 0.3
        self._rim_z = g.body_side_top_z_m
        self._pivot = self.truck.layout.body_pivot_m
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        self.active: dict[int, Lump] = {}
        self.flying: list[FlyingLump] = []
        self._flight: tuple[np.ndarray, ...] | None = None  # `flying` as arrays, rebuilt when it changes
        self._active_cache: tuple | None = None  # `active` as arrays (`active_arrays`)
        self.free_slots = list(range(self.scene.n_lumps))
        self.ledger = Ledger()
        self.payload: RigidPart | None = None
        for slot in range(self.scene.n_lumps):
            self._park(slot)
        self.pile.reset()
        self.truck.write_payload(self.scene.runtime, None)

    def preload(self, payload: RigidPart) -> None:
        """Material already in the body at the start, at rest: part of the rigid payload
        (the pile columns hold its volume, `Pile.fill`) and of the ledger's body mass."""
        self.payload = payload
        self.ledger.initial_kg = payload.mass_kg
        self.truck.write_payload(self.scene.runtime, payload)

    def load_pass(self, mass_kg: float) -> None:
        """A new pass fills the dipper (it has been dug)."""
        self.ledger.dug_kg += mass_kg
        self.ledger.dipper_kg += mass_kg

    # --------------------------------------------------------------- emission
    def launch(self, lump: FlyingLump) -> None:
        """A lump leaves the dipper door: from now on it is airborne."""
        self.flying.append(lump)
        self._flight = None
        self.ledger.dipper_kg -= lump.mass_kg
        self.ledger.emitted_count += 1

    def flying_states(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World positions, velocities and radii of the flying lumps at ``t_s``, in the
        order of ``flying``: `FlyingLump.state` of all of them at once (the same floats)."""
        if not self.flying:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        if self._flight is None:
            fl = self.flying
            self._flight = (
                np.array([f.p0_m for f in fl]),
                np.array([f.v0_mps for f in fl]),
                np.array([f.t0_s for f in fl]),
                np.array([f.radius_m for f in fl]),
            )
        p0, v0, t0, radii = self._flight
        g = float(-self.model.opt.gravity[2])
        tau = t_s - t0
        pos = p0 + v0 * tau[:, None]
        pos[:, 2] -= 0.5 * g * tau * tau
        vel = v0.copy()
        vel[:, 2] -= g * tau
        return pos, vel, radii

    def flying_positions(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        pos, _, radii = self.flying_states(t_s)
        return pos, radii

    def insert(self, flying: FlyingLump, t_s: float) -> bool:
        """Hand a flying lump to the physics at time ``t_s``; False if no pool body is free."""
        pos, vel = flying.state(t_s, float(-self.model.opt.gravity[2]))
        lift = self._lift_above_pile(pos, flying.radius_m)
        if lift > 0.0:
            # The truck frame's z axis is the body's: lift along it.
            pos = pos + lift * self.data.xmat[self.scene.body_id].reshape(3, 3)[:, 2]
        if not self.emit(pos, vel, flying.mass_kg, flying.radius_m, flying.pass_index):
            return False  # retried at a later substep: nothing counted yet
        if lift > 0.0:
            self.ledger.insert_lifts += 1
            self.ledger.insert_lift_m += lift
        self.flying.remove(flying)
        self._flight = None
        return True

    def _lift_above_pile(self, pos: np.ndarray, radius: float) -> float:
        """How far the insertion point must rise so its sphere clears the pile columns (m, 0 if it does).

        The settled pile is a height field of 0.6 m columns that grows when lumps are
        absorbed and slumps to the angle of repose, so it can rise under a lump that is
        still in flight between two checks. A sphere created inside a column would be
        shot out by the contact solver; instead it starts on top of the column (same
        velocity, mass and momentum). `Ledger.insert_lifts` counts these corrections."""
        local = self.to_truck_frame(pos)[0]
        column = self.pile.height_under(float(local[0]), float(local[1]), radius, radius)
        lift = self.pile.grid.floor_z_m + column + radius + LUMP_GAP_M - float(local[2])
        return lift if column > 0.0 and lift > 0.0 else 0.0

    def emit(
        self,
        position_m: np.ndarray,
        velocity_mps: np.ndarray,
        mass_kg: float,
        radius_m: float,
        pass_index: int,
    ) -> bool:
        """Wake a parked lump as a free body; False if the pool is exhausted. (Lumps
        launched at the door reach this through `insert`; their mass left the dipper
        at launch.)"""
        if not self.free_slots:
            return False
        slot = self.free_slots.pop(0)
        d, sc = self.data, self.scene
        body, geom, qadr, dadr = sc.lump_body[slot], sc.lump_geom[slot], sc.lump_qpos[slot], sc.lump_dof[slot]
        sc.runtime.set_sphere(body, geom, mass_kg, radius_m)
        sc.runtime.set_collision(geom, MATERIAL_CONTYPE, MATERIAL_CONTYPE | SURFACE_CONTYPE)
        sc.runtime.set_gravcomp(body, 0.0)
        d.qpos[qadr : qadr + 3] = position_m
        d.qpos[qadr + 3 : qadr + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[dadr : dadr + 3] = velocity_mps
        d.qvel[dadr + 3 : dadr + 6] = 0.0
        record = None
        if self.lump_trace is not None:
            local = self.to_truck_frame(np.asarray(position_m, dtype=float))[0]
            body_kg = self.masses()["mass_body_kg"]
            record = LumpRecord(
                float(d.time), *map(float, local), float(velocity_mps[2]), float(mass_kg), float(radius_m),
                int(pass_index), body_kg,
            )  # fmt: skip
            self.lump_trace.append(record)
        self.active[slot] = Lump(slot, mass_kg, radius_m, pass_index, float(d.time), trace=record)
        return True

    def positions(self, slots: np.ndarray) -> np.ndarray:
        """World positions of lumps, from their free-joint coordinates (current even
        for a lump emitted since the last kinematics pass)."""
        return self.data.qpos[self.scene.lump_qpos[slots][:, None] + np.arange(3)]

    def active_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Slots (n,), free-joint position addresses (n, 3) and radii (n,) of the active
        lumps, in the order of ``active``. Kept while the same lumps are active: the door
        asks at every retry, the checks every control period, and the lumps change far
        less often (the cache holds the Lump objects it was built from, so a lump that
        left and a new one in its slot never look alike)."""
        lumps = tuple(self.active.values())
        if self._active_cache is None or self._active_cache[0] != lumps:
            slots = np.fromiter(self.active, dtype=int, count=len(lumps))
            radii = np.fromiter((lump.radius_m for lump in lumps), dtype=float, count=len(lumps))
            qpos_index = self.scene.lump_qpos[slots][:, None] + np.arange(3)
            # Shared by every caller until the lumps change: read them, never write them.
            self._active_cache = (lumps, slots, qpos_index, radii)
        return self._active_cache[1:]

    def active_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions and radii of the active lumps."""
        if not self.active:
            return np.zeros((0, 3)), np.zeros(0)
        _, qpos_index, radii = self.active_arrays()
        return self.data.qpos[qpos_index], radii

    # ------------------------------------------------------------ body frame
    def to_truck_frame(self, points_m: np.ndarray) -> np.ndarray:
        """World points -> truck frame at the design pose, riding with the dump body."""
        b = self.scene.body_id
        rot = self.data.xmat[b].reshape(3, 3)
        return (np.atleast_2d(points_m) - self.data.xpos[b]) @ rot + self._pivot

    def _inside(self, local: np.ndarray) -> np.ndarray:
        return (
            (local[:, 0] > self._inside_x[0])
            & (local[:, 0] < self._inside_x[1])
            & (np.abs(local[:, 1]) < self._inside_y)
        )

    # ---------------------------------------------------------------- checks
    def update(self) -> None:
        """Classify the active lumps: spill the ones outside the body, absorb the
        settled ones (one payload update for all of them)."""
        if not self.active:
            self._grow_pile(np.zeros((0, 3)), np.zeros(0))
            return
        slots, qpos_index, radii = self.active_arrays()
        pos = self.data.qpos[qpos_index]
        local = self.to_truck_frame(pos)
        inside = self._inside(local)
        spilled = (~inside & (local[:, 2] < self._rim_z)) | (pos[:, 2] < radii + 0.05)
        for s, at in zip(slots[spilled], local[spilled], strict=True):
            lump = self.active.pop(int(s))
            if lump.trace is not None:
                lump.trace.outcome, lump.trace.spill_point_m = "spilled", tuple(map(float, at))
            self.ledger.spilled_kg += lump.mass_kg
            self.ledger.spilled_count += 1
            self.ledger.by_pass_spilled_kg[lump.pass_index] = (
                self.ledger.by_pass_spilled_kg.get(lump.pass_index, 0.0) + lump.mass_kg
            )
            self._park(int(s))
        keep = ~spilled
        if not self.absorb:
            return
        slots, pos, local, radii = slots[keep], pos[keep], local[keep], radii[keep]
        if slots.size == 0:
            self._grow_pile(np.zeros((0, 3)), np.zeros(0))
            return
        v_rel = self._velocity_relative_to_body(slots, pos)
        slow = (np.linalg.norm(v_rel, axis=1) < self.settle_speed_mps) & inside[keep]
        ready = []
        for k, s in enumerate(slots):
            lump = self.active[int(s)]
            lump.slow_checks = lump.slow_checks + 1 if slow[k] else 0
            if lump.slow_checks >= self.settle_checks:
                ready.append(k)
        if ready:
            self._absorb(slots[ready], pos[ready], local[ready], v_rel[ready])
        remaining = np.ones(len(slots), dtype=bool)
        remaining[ready] = False
        self._grow_pile(local[remaining], radii[remaining])

    def _grow_pile(self, active_local: np.ndarray, active_radii: np.ndarray) -> None:
        """Let the pile columns rise, below every free body and every flying lump."""
        fp, fr = self.flying_positions(float(self.data.time))
        if fr.size:
            active_local = np.concatenate((active_local, self.to_truck_frame(fp)))
            active_radii = np.concatenate((active_radii, fr))
        self.pile.grow(active_local, active_radii)

    def _velocity_relative_to_body(self, slots: np.ndarray, pos: np.ndarray) -> np.ndarray:
        vel6 = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self.scene.body_id, vel6, 0)
        body_point_v = vel6[3:] + np.cross(vel6[:3], pos - self.data.xpos[self.scene.body_id])
        lump_v = self.data.qvel[self.scene.lump_dof[slots][:, None] + np.arange(3)]
        return lump_v - body_point_v

    def _absorb(self, slots: np.ndarray, pos: np.ndarray, local: np.ndarray, v_rel: np.ndarray) -> None:
        parts = [] if self.payload is None else [self.payload]
        impulses = []
        for s, p_world, p_local, dv in zip(slots, pos, local, v_rel, strict=True):
            lump = self.active.pop(int(s))
            if lump.trace is not None:
                lump.trace.outcome = "settled"
            inertia = sphere_inertia_kg_m2(lump.mass_kg, lump.radius_m) * np.eye(3)
            parts.append(RigidPart(lump.mass_kg, p_local.copy(), inertia))
            overflow = self.pile.add(
                float(p_local[0]),
                float(p_local[1]),
                lump.radius_m,
                lump.mass_kg / self.material.bulk_density_kg_per_m3,
            )
            self.ledger.pile_overflow_m3 += overflow
            self.ledger.absorbed_kg += lump.mass_kg
            self.ledger.absorbed_count += 1
            impulses.append((lump.mass_kg * dv, p_world.copy()))
            self._park(int(s))
        self.payload = RigidPart.combine(parts)
        self.truck.write_payload(self.scene.runtime, self.payload)
        # Hand the lumps' remaining momentum relative to the body to the body.
        mujoco.mj_forward(self.model, self.data)
        self.data.qvel[:] += velocity_jump(self.model, self.data, self.scene.body_id, impulses)

    def _park(self, slot: int) -> None:
        d, sc = self.data, self.scene
        body, geom, qadr, dadr = sc.lump_body[slot], sc.lump_geom[slot], sc.lump_qpos[slot], sc.lump_dof[slot]
        sc.runtime.set_collision(geom, 0, 0)
        sc.runtime.set_gravcomp(body, 1.0)
        d.qpos[qadr : qadr + 3] = sc.park_position(slot)
        d.qpos[qadr + 3 : qadr + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[dadr : dadr + 6] = 0.0
        if slot not in self.free_slots:
            self.free_slots.append(slot)

    # ---------------------------------------------------------------- ledger
    def masses(self) -> dict[str, float]:
        """The ledger at this instant (kg)."""
        ledger = self.ledger
        airborne = float(sum(f.mass_kg for f in self.flying))
        loose = 0.0
        if self.active:
            pos, _ = self.active_positions()
            inside = self._inside(self.to_truck_frame(pos))
            masses = np.array([lump.mass_kg for lump in self.active.values()])
            loose = float(masses[inside].sum())
            airborne += float(masses[~inside].sum())
        body = ledger.initial_kg + ledger.absorbed_kg + loose
        out = {
            "mass_dipper_kg": ledger.dipper_kg,
            "mass_airborne_kg": airborne,
            "mass_body_kg": body,
            "mass_loose_kg": loose,
            "mass_spilled_kg": ledger.spilled_kg,
            "mass_total_kg": ledger.dipper_kg + airborne + body + ledger.spilled_kg,
            "mass_dug_kg": ledger.dug_kg,
        }
        if self.track_initial:
            out["mass_initial_kg"] = ledger.initial_kg  # total = dug + initial
        return out
