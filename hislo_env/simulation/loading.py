"""The loading cycle: passes arrive, the dipper dumps them, lumps fall, the truck rings.

`LoadingSim` owns the scene's MuJoCo data and steps it one control period at a time.
A pass arrives over the truck with a full dipper at its top height (spotted over the
payload centre, give or take ``spot_noise_m``); while it is there the controller sets the
release rate and the door height. When the dipper is empty it swings away, and the
next pass arrives ``swing_dig_swing_s`` later; meanwhile the physics runs on (the last
lumps land and settle, the truck rings down) without asking the controller, which has
nothing to control. After the last pass the simulation runs until the truck has
settled: no loose material left and the seat's 1 s r.m.s. below
``settled_seat_rms_mps2``, or ``settle_time_limit_s`` at the latest.

Every physics step is sampled: the sensor rows go to `VibrationMeter`, and lumps are
emitted at the physics step their mass has flowed through the door.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass
from enum import Enum

import mujoco
import numpy as np

from hislo_env.config import conditions as conditions_lib
from hislo_env.config import loader
from hislo_env.config.schema import Conditions, EnvConfig
from hislo_env.measurement.vibration import StepVibration, VibrationMeter
from hislo_env.model.layout import Box, RigidPart, box_part
from hislo_env.model.scene import LoadingScene
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.simulation import _kernels
from hislo_env.simulation.dipper import Dipper, DoorPlan
from hislo_env.simulation.material import FlyingLump, LumpSizer, MaterialModel
from hislo_env.simulation.pile import LUMP_GAP_M, Pile
from hislo_env.simulation.snapshot import Snapshot
from hislo_env.simulation.twin import QuietTwin

# Free fall hands over to the physics this far above the material under a lump ...
INSERT_HEIGHT_M = 1.0
# ... counting loose lumps within this distance of its path as if they were this much
# higher: how far a loose lump moves in one control period (when it is checked again).
BOUNCE_ALLOWANCE_M = 1.0
# Loose lumps whose bottom is within this of the pile columns under them lie on the heap.
HEAP_LAYER_M = 2.0
# A loose lump whose acceleration is within this of gravity is in free fall itself:
# falling with the stream, it cannot be hit from above.
FREE_FALL_TOLERANCE_MPS2 = 0.5
# A lump that found the door opening full tries again this many physics steps later.
DOOR_RETRY_STEPS = 2
# Random places tried in the door opening before the lump waits.
DOOR_CANDIDATES = 12
# Below these the truck counts as at rest (joint speeds in m/s or rad/s).
QUIET_SPEED = 1e-4
QUIET_ACCELERATION_MPS2 = 1e-3


class Phase(Enum):
    DUMPING = "dumping"
    AWAY = "away"
    SETTLING = "settling"
    DONE = "done"


@dataclass
class StepReport:
    """What one control step did (the automatic away/settling time included)."""

    duration_s: float
    over_truck_s: float
    spilled_kg: float
    terminated: bool
    pool_waits: int  # physics steps a due lump waited for a free place or pool slot
    forced_release: bool = False  # the pass time limit overrode the rate command


class LoadingSim:
    """One loading scene and its cycle. ``conditions`` (`hislo_env.config.conditions`)
    change the material, ground and truck the scene is compiled from; the initial payload
    is `reset`'s (the compiled model does not depend on it)."""

    def __init__(self, cfg: EnvConfig, record: bool = False, conditions: Conditions | None = None):
        self.cfg = cfg
        self.conditions = conditions
        c = conditions or Conditions()
        setup = TruckSetup.default(cfg.truck, c.ground or cfg.ground, cfg.operator, cfg.simulation)
        setup = dataclasses.replace(setup, truck=conditions_lib.truck(c, setup.truck))
        self.truck = TruckModel(setup)
        self.material_cfg = conditions_lib.material(c, loader.load("material", cfg.material))
        self.shovel = loader.load("shovel", cfg.shovel)
        self.scene = LoadingScene(self.truck, self.material_cfg, self.shovel, cfg.n_lumps)
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self.n_sub = max(1, int(round(cfg.control_period_s / self.dt)))
        self.pile = Pile(self.scene)
        self.material = MaterialModel(
            self.scene, self.data, self.pile, cfg.absorb_settled, cfg.settle_speed_mps
        )
        self.material.track_initial = conditions is not None
        self._initial_states: dict[float, tuple[np.ndarray, RigidPart, np.ndarray]] = {}
        self.sizer = LumpSizer(self.material_cfg)
        self.meter = VibrationMeter(self.scene, record)
        self.qpos0 = self.model.qpos0.copy()
        self.qpos0[: self.truck.model.nq] = self.truck.empty_qpos
        self.floor_z_m = self._design_floor_z()
        self.dipper = Dipper(self.shovel, self.material_cfg, self.floor_z_m)
        self._rows = np.zeros((self.n_sub, self.model.nsensordata))
        self.twin = QuietTwin(self.scene)
        self.use_twin = True  # False steps the whole scene throughout (the same episodes, slower)
        self._seat_qadr = int(self.model.jnt_qposadr[self.model.joint("seat_z").id])
        self.rng = np.random.default_rng(0)
        self.reset(self.rng)

    @property
    def pile_max_height_m(self) -> float:
        """Highest the settled pile can stand above the floor (the observation's bound)."""
        return float(self.scene.pile_grid.max_height_m)

    def _design_floor_z(self) -> float:
        data = mujoco.MjData(self.model)
        data.qpos[:] = self.qpos0
        mujoco.mj_kinematics(self.model, data)
        return float(data.site("body_floor_center").xpos[2])

    def initial_state(self, payload_kg: float) -> tuple[np.ndarray, RigidPart, np.ndarray]:
        """Material already in the truck, at rest: the pile's column heights (a cone at
        the angle of repose on the payload centre), the rigid payload they make at the
        bulk density (each column a box), and the truck's static pose carrying it."""
        if payload_kg not in self._initial_states:
            grid, bulk = self.pile.grid, self.material_cfg.bulk_density_kg_per_m3
            heights = self.pile.cone(payload_kg / bulk, self.truck.layout.payload_cg_x_m)
            cx, cy = grid.centers()
            dx, dy = np.diff(grid.x_edges_m)[0], np.diff(grid.y_edges_m)[0]
            ix, iy = np.nonzero(heights > 0.0)
            volumes = heights[ix, iy] * grid.cell_area_m2
            parts = [
                box_part(Box("column", (cx[i], cy[j], grid.floor_z_m + h / 2), (dx, dy, h)), payload_kg * v)
                for i, j, h, v in zip(ix, iy, heights[ix, iy], volumes / volumes.sum(), strict=True)
            ]
            combined = RigidPart.combine(parts)
            part = RigidPart(float(payload_kg), combined.com_m, combined.inertia_kg_m2)
            self.truck.set_payload(part)
            try:
                qpos = self.truck.static_pose()
            finally:
                self.truck.set_payload(None)
            self._initial_states[payload_kg] = (heights, part, qpos)
        return self._initial_states[payload_kg]

    # ----------------------------------------------------------------- reset
    def reset(self, rng: np.random.Generator, initial_payload_kg: float = 0.0) -> None:
        """A new episode drawing from ``rng``, with ``initial_payload_kg`` of material
        already in the body at rest (in the payload, the pile and the ledger; the truck
        starts in its static pose carrying it)."""
        self.rng = rng
        # Episodes change the model (lump sizes and masses, pile columns, the payload,
        # contact bits): an episode must not depend on the ones before it.
        self.scene.runtime.restore()
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.qpos0
        initial = self.initial_state(initial_payload_kg) if initial_payload_kg > 0 else None
        if initial is not None:
            self.data.qpos[: self.truck.model.nq] = initial[2]
        self.material.reset()
        self.twin.reset()
        if initial is not None:
            self.pile.fill(initial[0])
            self.material.preload(initial[1])
        self.meter.reset()
        self.dipper.reset()
        self.pass_index = 0
        self.phase = Phase.DUMPING
        self.pass_arrival_s = 0.0
        self.over_truck_s = 0.0
        self.fast_forward_s = 0.0
        self.loading_done_s: float | None = None
        self.pass_over_truck_s: list[float] = []
        self._recent_seat = deque(maxlen=max(1, int(round(1.0 / (self.n_sub * self.dt)))))
        # What the last step measured, for the snapshot (nothing yet at reset).
        self._last_vibration = StepVibration(np.zeros(3), np.zeros(3), np.zeros(3), 0.0, 0.0, 0.0)
        self._last_peak_n = 0.0
        mujoco.mj_forward(self.model, self.data)
        self._arrive()
        # The dipper (a mocap body) was placed after the forward pass: update the
        # kinematics so that the first rendered frame and the positions show it.
        mujoco.mj_kinematics(self.model, self.data)

    def _arrive(self) -> None:
        spot = np.array(
            [self.truck.layout.payload_cg_x_m, 0.0]
        ) + self.shovel.spot_noise_m * self.rng.uniform(-1, 1, size=2)
        self.material.load_pass(self.shovel.pass_mass_kg)
        self.dipper.arrive(spot)
        self.pass_arrival_s = float(self.data.time)
        self._place_dipper()

    def _place_dipper(self) -> None:
        mid = self.scene.dipper_mocap
        if self.dipper.present:
            self.data.mocap_pos[mid] = (*self.dipper.spot_m, self.floor_z_m + self.dipper.height_m)
        else:
            self.data.mocap_pos[mid] = (self.dipper.spot_m[0], 25.0, self.floor_z_m + self.dipper.height_m)

    # -------------------------------------------------------------- stepping
    @property
    def dipper_remaining_kg(self) -> float:
        return self.material.ledger.dipper_kg

    def door_floor_limit_m(self) -> float:
        """Lowest door height above the floor the material under the door allows."""
        half = np.array([self.shovel.door_length_m, self.shovel.door_width_m]) / 2
        local = self.material.to_truck_frame(np.array([*self.dipper.spot_m, self.floor_z_m]))[0]
        pile = self.pile.height_under(local[0], local[1], half[0], half[1])
        loose = 0.0
        pos, radii = self._heap_lumps()
        if radii.size:
            under = np.all(np.abs(pos[:, :2] - self.dipper.spot_m) < half + radii[:, None], axis=1)
            if np.any(under):
                loose = float(np.max(pos[under, 2] + radii[under]) - self.floor_z_m)
        return max(pile, loose) + self.shovel.pile_clearance_m

    def step(self, *, rate_kg_per_s: float, height_m: float) -> StepReport:
        """One control step with the commanded release rate (kg/s, in [0, the maximum])
        and door height above the floor (m). The measures of the step are in `snapshot`."""
        if self.phase is Phase.DONE:
            raise RuntimeError("the episode is over: call reset()")
        if not 0.0 <= rate_kg_per_s <= self.shovel.max_release_rate_kg_per_s:  # NaN fails too
            raise ValueError(
                f"rate_kg_per_s = {rate_kg_per_s!r} is outside "
                f"[0, {self.shovel.max_release_rate_kg_per_s:g}] kg/s "
                "(LoadingSim.step takes SI commands; the env maps its [-1, 1] actions with ActionLimits)"
            )
        spilled_before = self.material.ledger.spilled_kg
        # The shovel's patience: past the pass time limit the door opens fully whatever
        # the command (the height stays the agent's).
        forced = float(self.data.time) - self.pass_arrival_s >= self.cfg.pass_time_limit_s
        if forced:
            rate_kg_per_s = self.shovel.max_release_rate_kg_per_s
        plan = self.dipper.plan(
            rate_kg_per_s, height_m, self.door_floor_limit_m(), self.dipper_remaining_kg, self.n_sub, self.dt
        )
        start = float(self.data.time)
        vib, waits = self._advance(plan)
        over = self.n_sub * self.dt
        self.over_truck_s += over
        peak = vib.bed_force_peak_n
        terminated = False
        if self.dipper_remaining_kg <= 1e-9 and self.dipper.pending is None:
            self.pass_over_truck_s.append(float(self.data.time) - self.pass_arrival_s)
            self.dipper.leave()
            self._place_dipper()
            if self.pass_index + 1 < self.cfg.n_passes:
                self.phase = Phase.AWAY
                arrival = self.pass_arrival_s + self.pass_over_truck_s[-1] + self.shovel.swing_dig_swing_s
                vib, p = self._idle_until(lambda: float(self.data.time) >= arrival - 1e-9, arrival)
                peak = max(peak, p)
                self.pass_index += 1
                self.phase = Phase.DUMPING
                self._arrive()
            else:
                self.loading_done_s = float(self.data.time)
                self.phase = Phase.SETTLING
                limit = float(self.data.time) + self.cfg.settle_time_limit_s
                vib, p = self._idle_until(lambda: self._settled() or float(self.data.time) >= limit)
                peak = max(peak, p)
                self.phase = Phase.DONE
                terminated = True
        self._last_vibration, self._last_peak_n = vib, peak
        return StepReport(
            duration_s=float(self.data.time) - start,
            over_truck_s=over,
            spilled_kg=self.material.ledger.spilled_kg - spilled_before,
            terminated=terminated,
            pool_waits=waits,
            forced_release=forced,
        )

    def snapshot(self) -> Snapshot:
        """The state after the last step (or the reset), as the env reads it."""
        d, meter, vib = self.dipper, self.meter, self._last_vibration
        t = float(self.data.time)
        return Snapshot(
            time_s=t,
            pass_index=int(self.pass_index),
            phase=self.phase.value,
            dipper_height_m=d.height_m,
            dipper_remaining_kg=self.dipper_remaining_kg,
            release_rate_kg_per_s=d.rate_kg_per_s,
            time_in_pass_s=t - self.pass_arrival_s if d.present else 0.0,
            pile_under_door_m=max(self.door_floor_limit_m() - self.shovel.pile_clearance_m, 0.0),
            masses_kg=self.material.masses(),
            seat_stroke_m=float(self.data.qpos[self._seat_qadr]),
            seat_weighted_rms_mps2=vib.seat_weighted_rms_mps2,
            cab_rms_mps2=vib.cab_rms_mps2,
            seat_acc_mps2=vib.seat_acc_mps2,
            bed_force_n=vib.bed_force_n,
            bed_force_peak_n=self._last_peak_n,
            seat_aw_mps2=meter.seat_aw_mps2.copy(),
            seat_vdv=meter.seat_vdv.copy(),
            spine_dose_mps2=meter.spine_dose_mps2,
            weighted_energy=meter.weighted_energy,
            cycle_time_s=self.loading_time_s(),
            over_truck_s=float(self.over_truck_s),
            fast_forward_s=float(self.fast_forward_s),
        )

    def loading_time_s(self) -> float:
        """From the first pass's arrival until the last pass left the dipper (or now)."""
        return self.loading_done_s if self.loading_done_s is not None else float(self.data.time)

    def _settled(self) -> bool:
        if self.material.active and self.cfg.absorb_settled:
            return False
        if self.material.active:
            slots = np.fromiter(self.material.active, dtype=int)
            pos = self.material.positions(slots)
            if (
                np.max(np.linalg.norm(self.material._velocity_relative_to_body(slots, pos), axis=1))
                >= self.cfg.settle_speed_mps
            ):
                return False
        return (
            len(self._recent_seat) == self._recent_seat.maxlen
            and float(np.sqrt(np.mean(self._recent_seat))) < self.cfg.settled_seat_rms_mps2
        )

    def _idle_until(self, done, until_s: float | None = None) -> tuple[StepVibration, float]:
        """Run control periods with the door shut until ``done()``; returns the last
        period's vibration and the largest bed force seen. With ``until_s`` (the next
        pass's arrival), a truck that has come to rest with no material moving is
        fast-forwarded there (`_quiet`)."""
        peak = 0.0
        vib = None
        while vib is None or not done():
            if until_s is not None and vib is not None and self._quiet(vib):
                n = int(round((until_s - float(self.data.time)) / self.dt))
                if n > 0:
                    self.meter.process_quiet(float(self.data.time), n)
                    self.data.time += n * self.dt
                    self.fast_forward_s += n * self.dt
                continue
            vib, _ = self._advance(None)
            peak = max(peak, vib.bed_force_peak_n)
        return vib, peak

    def _quiet(self, vib: StepVibration) -> bool:
        """At rest: nothing in flight or loose, the truck's joints slower than
        QUIET_SPEED, the seat's last-period r.m.s. below QUIET_ACCELERATION. Stepping a
        system at rest with no input leaves it at rest, so the physics can be skipped;
        the ISO filters still receive the (zero) samples of the skipped time."""
        if self.material.flying or self.material.active:
            return False
        truck_dofs = self.truck.model.nv
        return (
            float(np.max(np.abs(self.data.qvel[:truck_dofs]))) < QUIET_SPEED
            and float(np.max(vib.seat_rms_mps2)) < QUIET_ACCELERATION_MPS2
        )

    def _advance(self, plan: DoorPlan | None) -> tuple[StepVibration, int]:
        """Step the physics one control period: lumps leave the door when ``plan`` has
        let their mass through, and enter the physics when their free fall brings them
        near the material or the floor under them; the sensors are sampled at every
        physics step."""
        m, d, rows = self.model, self.data, self._rows
        n, dt = self.n_sub, self.dt
        t0 = float(d.time)
        t = t0 + dt * np.arange(n)
        self._waits = 0
        if plan is not None:
            self._released = self.dipper.released_kg + np.cumsum(plan.rate_kg_per_s) * dt
            # Mass through the door before substep i is released[i-1]; substep 0 sees what came earlier.
            self._released_before = np.concatenate(([self.dipper.released_kg], self._released[:-1]))
            self._emitted = 0.0
        self._plan = plan
        if self.material.flying:
            self._refresh_insert_times(t0)
        twin = self.twin if self.use_twin else None
        next_event = self._events(0, t0)
        step, sensordata = mujoco.mj_step, d.sensordata
        for i in range(n):
            if i >= next_event:
                if twin is not None and twin.active:  # events read and write the scene's data
                    twin.leave(d)
                next_event = self._events(i, t0)
            if twin is not None:
                # With no lump in the physics the scene's step is the truck's alone: the
                # twin takes it at the truck's cost, with the same floats (`twin`).
                if twin.can_step(d, bool(self.material.active)):
                    if not twin.active:
                        twin.enter(d)
                    rows[i] = twin.step()
                    continue
                if twin.active:
                    twin.leave(d)
            step(m, d)
            rows[i] = sensordata
        if twin is not None and twin.active:
            twin.leave(d)
        if plan is not None:
            self.dipper.released_kg = float(self._released[-1] - self._emitted)
            self._place_dipper()
        vib = self.meter.process(t, rows)
        self._recent_seat.append(float(vib.seat_rms_mps2[2] ** 2))
        self.material.update()
        return vib, self._waits

    # ------------------------------------------------------------------ events
    def _events(self, i: int, t0: float) -> int:
        """Launch the lumps due at the door and insert the flying lumps due at
        substep ``i``; return the substep of the next event (n if none this period)."""
        n, dt = self.n_sub, self.dt
        t = t0 + i * dt
        nxt = n
        if self._plan is not None:
            while True:
                due = self._next_door_lump(i)
                if due > i:
                    nxt = min(nxt, due)
                    break
                if not self._launch(i, t):
                    self._waits += 1
                    nxt = min(nxt, i + DOOR_RETRY_STEPS)
                    break
        if self.material.flying:
            for fl in [f for f in self.material.flying if f.insert_s <= t + 1e-12]:
                if not self._insert(fl, t):
                    self._waits += 1
                    nxt = min(nxt, i + 1)
            pending = [f.insert_s for f in self.material.flying if f.insert_s > t + 1e-12]
            if pending:
                nxt = min(nxt, i + max(1, int(np.ceil((min(pending) - t) / dt - 1e-9))))
        return nxt

    def _next_door_lump(self, start: int) -> int:
        """First substep (>= start) at whose start the door has let the next lump out."""
        if self.dipper_remaining_kg <= 1e-9:
            return self.n_sub
        if self.dipper.pending is None:
            self.dipper.pending = self.sizer.draw(self.rng, self.dipper_remaining_kg)
        mass = self.dipper.pending[0]
        before = self._released_before[start:] - self._emitted
        hits = np.flatnonzero(before >= mass * (1 - 1e-12))
        return start + int(hits[0]) if hits.size else self.n_sub

    def _occupied(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions and radii of every lump in the scene at time ``t`` (free bodies
        and flying lumps)."""
        pa, ra = self.material.active_positions()
        pf, rf = self.material.flying_positions(t)
        return np.concatenate((pa, pf)), np.concatenate((ra, rf))

    def _first_clear(self, xy: np.ndarray, z: float, radius: float, t: float) -> int:
        """Index of the first candidate centre (xy[k], z) of a lump of ``radius`` clear of
        every lump in the scene at time ``t`` by LUMP_GAP_M, or -1 if none. A door held shut
        by the stream retries every DOOR_RETRY_STEPS steps (some ten times a lump at the
        full rate): compiled (`_kernels.first_clear`), one call instead of numpy's dozen,
        the same decisions as `_first_clear_numpy`."""
        if _kernels.first_clear is None:
            return self._first_clear_numpy(xy, z, radius, t)
        pos, radii = self._occupied(t)
        return _kernels.first_clear(xy, z, pos, radii, radius, LUMP_GAP_M)

    def _first_clear_numpy(self, xy: np.ndarray, z: float, radius: float, t: float) -> int:
        """`_first_clear` in numpy (the reference of the compiled form): all candidates
        against all lumps at once."""
        pos, radii = self._occupied(t)
        if not radii.size:
            return 0
        centres = np.column_stack((xy, np.full(len(xy), z)))
        clear = np.all(
            np.linalg.norm(centres[:, None, :] - pos[None, :, :], axis=2) > radii + radius + LUMP_GAP_M,
            axis=1,
        )
        return int(np.argmax(clear)) if clear.any() else -1

    def _launch(self, i: int, t: float) -> bool:
        """The pending lump leaves the door at the start of substep ``i``, at a free
        place in the opening; False if there is none, or if every body of the lump pool
        is already in use or promised to a lump in flight (the door then waits: the
        pool is sized so that this does not happen with the default parameters, and
        `StepReport.pool_waits` counts it)."""
        if len(self.material.flying) + len(self.material.active) >= self.scene.n_lumps:
            return False
        mass, radius = self.dipper.pending
        plan = self._plan
        z = self.floor_z_m + plan.height_m[i] - radius - LUMP_GAP_M
        # DOOR_CANDIDATES random places in the opening, tried in order: the first one clear
        # of every other lump is taken.
        xy = self.dipper.candidate_positions(self.rng, radius, DOOR_CANDIDATES)
        k = self._first_clear(xy, z, radius, t)
        if k < 0:
            return False
        centre = np.array([xy[k, 0], xy[k, 1], z])
        rate = float(plan.rate_kg_per_s[i])
        velocity = np.array([0.0, 0.0, plan.hoist_speed_mps[i] - self.dipper.exit_speed_mps(rate)])
        fall = float(self._fall_times(centre[None], velocity[None], np.array([radius]))[0])
        self.material.launch(FlyingLump(mass, radius, self.pass_index, t, centre, velocity, t + fall))
        self._emitted += mass
        self.dipper.pending = None
        return True

    def _heap_lumps(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions and radii of the loose lumps that lie on the heap: not in free
        fall (a lump in free fall accelerates at exactly g; one inserted since the last
        physics step has no acceleration of its own yet and is falling), and with its
        bottom within HEAP_LAYER_M of the pile columns under it (lumps knocking into
        each other up in the stream are not part of the heap)."""
        pa, ra = self.material.active_positions()
        if ra.size == 0:
            return pa, ra
        slots = self.material.active_arrays()[0]
        acc = self.data.qacc[self.scene.lump_dof[slots][:, None] + np.arange(3)] - self.model.opt.gravity
        fresh = (
            np.array([self.material.active[int(k)].emitted_s for k in slots])
            >= float(self.data.time) - 0.5 * self.dt
        )
        la = self.material.to_truck_frame(pa)
        ground = self.pile.heights_at(la[:, 0], la[:, 1])
        on_heap = la[:, 2] - ra - (self.truck.setup.truck.geometry.body_floor_z_m + ground) < HEAP_LAYER_M
        keep = (np.linalg.norm(acc, axis=1) > FREE_FALL_TOLERANCE_MPS2) & ~fresh & on_heap
        return pa[keep], ra[keep]

    def _surfaces_under_z(self, points: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Height (world z) of the highest material under falling lumps at ``points``:
        the pile columns under each and the heap's loose lumps near its path."""
        local = self.material.to_truck_frame(points)
        tops = np.array(
            [
                self.pile.height_under(x, y, r, r)
                for (x, y, _), r in zip(local.tolist(), radii.tolist(), strict=True)
            ]
        )
        tops = self.floor_z_m + tops
        pa, ra = self._heap_lumps()
        if ra.size:
            horizontal = np.linalg.norm(points[:, None, :2] - pa[None, :, :2], axis=2)
            near = (pa[None, :, 2] < points[:, None, 2]) & (
                horizontal < ra[None, :] + radii[:, None] + BOUNCE_ALLOWANCE_M
            )
            lump_top = np.where(near, pa[None, :, 2] + ra[None, :] + BOUNCE_ALLOWANCE_M, -np.inf).max(axis=1)
            tops = np.maximum(tops, lump_top)
        return tops

    def _fall_times(self, p0: np.ndarray, v0: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Time until each free-falling lump is INSERT_HEIGHT_M above the material
        under it (0 if it already is that low)."""
        drop = p0[:, 2] - (self._surfaces_under_z(p0, radii) + radii + INSERT_HEIGHT_M)
        g = float(-self.model.opt.gravity[2])
        vz = -v0[:, 2]  # downward speed
        return np.where(drop > 0.0, (-vz + np.sqrt(vz * vz + 2.0 * g * np.maximum(drop, 0.0))) / g, 0.0)

    def _insert(self, fl: FlyingLump, t: float) -> bool:
        """Hand a flying lump to the physics; False if no pool body is free."""
        return self.material.insert(fl, t)

    def _refresh_insert_times(self, t: float) -> None:
        """Bring insertions forward when the material has risen since a lump's launch
        (checked every control period; the insertion height leaves room for how far a
        bouncing lump rises in one)."""
        fall = self._fall_times(*self.material.flying_states(t))
        for fl, dt_fall in zip(self.material.flying, fall.tolist(), strict=True):
            fl.insert_s = min(fl.insert_s, t + dt_fall)
