"""GentleDump-v2: dump shovel passes into a haul truck gently, without losing time."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from hislo_env.config import conditions as conditions_lib
from hislo_env.config import loader
from hislo_env.config.schema import Conditions, EnvConfig
from hislo_env.envs import contract
from hislo_env.envs.contract import OBSERVATION_NAMES, SEAT_TOTAL, ActionLimits, check_reset_options
from hislo_env.simulation.loading import LoadingSim, Phase
from hislo_env.simulation.snapshot import Snapshot

__all__ = ["OBSERVATION_NAMES", "SEAT_TOTAL", "GentleDumpEnv", "default_config", "make_gentle_dump"]


def default_config() -> dict[str, Any]:
    """The embedded default configuration (configs/env/gentle_dump.yaml) as a dict."""
    return loader.load("env", "gentle_dump").model_dump()


def _check_display() -> None:
    """render_mode='human' opens a GLFW window; without a display GLFW's failure ends
    the whole process (nothing to catch), so refuse here with a Python exception."""
    import os
    import sys

    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise gym.error.DependencyNotInstalled(
            "render_mode='human' needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); on a "
            "headless machine use render_mode='rgb_array' with MUJOCO_GL=egl (or osmesa), e.g. hislo-video"
        )


def make_gentle_dump(
    config: dict[str, Any] | None = None, render_mode: str | None = None, record: bool = False, **kwargs: Any
) -> gym.Env:
    """The registered entry point: `GentleDumpEnv` inside a TimeLimit of the
    configuration's own ``max_episode_steps``.

    The config is the one source of the episode length: ``gym.make(id,
    config={"max_episode_steps": 5})`` truncates after 5 steps (the registry entry
    has no limit of its own, which would override it), and ``env.spec.max_episode_steps``
    reports it. ``gym.make``'s own ``max_episode_steps`` argument adds a second, outer
    TimeLimit; it can only shorten an episode."""
    from gymnasium.wrappers import TimeLimit

    env = GentleDumpEnv(config, render_mode=render_mode, record=record, **kwargs)
    return TimeLimit(env, max_episode_steps=env.cfg.max_episode_steps)


class GentleDumpEnv(gym.Env, EzPickle):
    """A rope shovel dumps passes of frozen oil sand into an empty CAT 793D on frozen
    ground; the agent sets the dipper's release rate and door height and is scored by
    the operator's ISO 2631 whole-body vibration and the time the shovel spends over
    the truck.

    **Episode.** The first pass arrives over the truck (door shut, at the top height).
    The agent acts every ``control_period_s`` (0.1 s) while a dipper is over the
    truck. When the dipper is empty it swings away and the next pass arrives after the
    swing-dig-swing time (35 s); those seconds are simulated inside the step that
    emptied the dipper (the lumps still land, the truck still rings), because there is
    nothing to control. After the last pass the episode runs until the truck has
    settled and then *terminates*. Truncation is the TimeLimit wrapper's, after the
    config's ``max_episode_steps`` (1000 control steps by default); ``gym.make`` and
    `make_gentle_dump` apply it. ``step()`` before the first ``reset()`` raises
    ``gymnasium.error.ResetNeeded``.

    **Action** ``Box(-1, 1, (2,), float32)``: (release-rate command, height command).
    Both are mapped linearly: rate in [0, 50 t/s] (the door follows at most from shut to
    full in 0.5 s), door height above the body floor in [1.8, 6.31 m] (the dipper moves
    at most 1.0 m/s and stays 1.8 m, the largest lump plus 0.3 m, above the material
    under it). Actions outside the
    box are clipped; NaN, infinite or wrongly shaped actions raise ``ValueError``.

    **Observation** ``Box(float32, (16,))``, see ``OBSERVATION_NAMES``: dipper height,
    fill and flow, payload and airborne fractions, pass progress, time in pass, pile
    under the door, the last step's ISO-weighted seat r.m.s. (x, y, z) and cab-floor
    r.m.s. (z), a_v and VDV since the start, the last step's peak bed force and the seat
    suspension position. Bounds are physical where they exist; vibration, dose and
    force are clipped at 100 m/s^2, VDV 1000 m/s^1.75 and 100 MN, which no loading
    reaches in practice.

    **Reward** = exposure + time + spill, each term in ``info`` (they add up exactly):

    - exposure = -(increase of the measure in this step) / ``exposure_scale``. Measure
      ``"vdv"`` (default): the seat VDV total value with the health factors 1.4, 1.4, 1
      (m/s^1.75), so an episode's exposure return is -VDV/scale; ``"aw_energy"``:
      sum_i k_i^2 integral a_wi^2 dt (m^2/s^3); ``"iso2631_5"``: the ISO 2631-5:2018 spine
      dose D_z (m/s^2).
    - time = -``time_cost_per_s`` x seconds the dipper spent over the truck in the step.
    - spill = -``spill_cost_per_t`` x tonnes of material spilled in the step.

    **Info** (every step; docs/environment.md has the table with units): ``mass_dug_kg``,
    ``mass_dipper_kg``, ``mass_airborne_kg``, ``mass_body_kg``,
    ``mass_spilled_kg``, ``mass_total_kg`` (= dug; the four add up to it),
    ``mass_loose_kg``, ``seat_acc_mps2`` (gravity removed, seat frame, last physics step),
    ``seat_aw_mps2`` and ``seat_vdv`` (x, y, z, total with the health factors, since the
    start), ``seat_spine_dose_mps2``, ``bed_force_n`` and ``bed_force_peak_n`` (vertical
    force of the loose material on the body: last physics step, largest in the step),
    ``dipper_height_m``, ``release_rate_kg_s``, ``time_s``, ``pass_index``,
    ``cycle_time_s`` (loading time: from the first arrival until the last pass left the
    dipper, or until now), ``over_truck_s`` and ``step_over_truck_s`` (since reset, in this
    step), the reward terms ``reward_exposure``,
    ``reward_time``, ``reward_spill``, and ``phase``, ``step_duration_s``,
    ``fast_forward_s``, ``pool_waits``, ``forced_release`` (the pass time limit opened
    the door fully in this step: a pass still in the dipper ``pass_time_limit_s`` after
    its arrival is released at the maximum rate, whatever the rate command).

    **Arguments.** One config dict (Ray's convention) and/or keyword arguments
    (Gymnasium's), both overriding the embedded ``configs/env/gentle_dump.yaml`` with
    the keys of ``EnvConfig`` (``n_passes``, ``ground``, ``reward={"measure": ...}``,
    ...); unknown keys and bad values raise an error naming them. ``render_mode``:
    ``"rgb_array"`` or ``"human"``. ``record=True`` keeps the per-physics-step signals in
    ``env.unwrapped.history()`` for evaluation.

    **Domain randomisation.** ``randomize`` (a shipped name such as ``"default"``, i.e.
    ``configs/randomize/default.yaml``, a YAML path, a dict or a
    `hislo_env.config.schema.RandomizationSpec`) draws each episode's conditions
    (material densities and lump sizes, payload already in the truck, ground, suspension,
    tires, seat) from the env's ``np_random`` at ``reset``: the same seed gives the same
    conditions and the same episode. ``reset(options={"conditions": {...}})`` sets them
    explicitly (a condition left out keeps the configured value), with or without
    ``randomize``. The scene is recompiled from the episode's configs when they change
    (the initial payload is written at reset). Such episodes add ``condition_<name>``
    entries (and ``condition_ground_youngs_modulus_pa``) to the reset's info and
    ``mass_initial_kg`` to every info (then ``mass_total_kg`` = dug + initial);
    ``env.unwrapped.conditions`` holds the episode's. Without either, episodes are those
    of the configured env, bit for bit.

    **Version history.** v1 (hislo_env 0.2): lumps carry their own inertia (v0 gave every
    lump the inertia of the largest one, 3,622 kg, while gravity pulled on its real mass;
    lumps sank at 1-4 m/s^2 and hit the body with several times their mass), the payload
    is a body welded to the dump body (its collision tree stays where it was compiled),
    MuJoCo pinned to 4.1.0. Every number changed; v0 is no longer registered.
    v0 (hislo_env 0.1): first release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        record: bool = False,
        randomize: Any = None,
        **kwargs: Any,
    ):
        EzPickle.__init__(self, config, render_mode, record, randomize=randomize, **kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        if render_mode == "human":
            _check_display()
        if config is not None and not isinstance(config, Mapping):
            raise TypeError(
                "GentleDump config must be a mapping of EnvConfig fields (e.g. "
                f"{{'n_passes': 1}}), got {type(config).__name__} {config!r:.80}"
            )
        if not isinstance(record, bool):
            raise TypeError(f"record must be True or False, got {record!r}")
        self.cfg: EnvConfig = loader.env_config(config, kwargs)
        self.render_mode = render_mode
        self.randomize = None if randomize is None else conditions_lib.randomization_spec(randomize)
        self.sim = self._base_sim = self._make_sim(record)
        self._sims: dict[Conditions, Any] = {}  # the scenes of recent conditions, oldest first
        self.conditions: Conditions | None = None
        # The contract, published for policies and evaluations (they need not know the simulator).
        d = self.sim.dipper
        self.action_limits = ActionLimits(
            max_rate_kg_per_s=self.sim.shovel.max_release_rate_kg_per_s,
            min_height_m=d.min_height_m,
            max_height_m=d.max_height_m,
            pile_clearance_m=self.sim.shovel.pile_clearance_m,
            hoist_speed_mps=self.sim.shovel.hoist_speed_mps,
            door_opening_time_s=self.sim.shovel.door_opening_time_s,
        )
        self.pass_mass_kg = float(self.sim.shovel.pass_mass_kg)
        self.sample_rate_hz = float(self.sim.meter.fs_hz)  # of history() and the measures
        self.recording = bool(record)
        self.scales = contract.Scales(
            pass_mass_kg=self.pass_mass_kg,
            max_rate_kg_per_s=self.action_limits.max_rate_kg_per_s,
            rated_payload_kg=self.sim.truck.setup.truck.masses.rated_payload_kg,
            n_passes=self.cfg.n_passes,
            seat_travel_m=self.sim.truck.setup.truck.seat.travel_m,
            max_height_m=d.max_height_m,
            pile_max_height_m=self.sim.pile_max_height_m,
            episode_s=self.cfg.max_episode_steps * self.cfg.control_period_s,
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        low, high = contract.observation_bounds(self.scales)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._renderer: mujoco.Renderer | None = None
        self._render_data: mujoco.MjData | None = None
        self._viewer = None

    def _make_sim(self, record: bool, conditions: Conditions | None = None):
        """The simulator behind the contract (the fast tier has its own), compiled from
        the configs as ``conditions`` change them (all but the initial payload)."""
        sim = LoadingSim(self.cfg, record=record, conditions=conditions)
        # The human viewer reads the scene's data between steps as it is; the truck twin
        # (`hislo_env.simulation.twin`) leaves the pile, the dipper and the parked lumps'
        # poses of the scene's data as they were while it steps the truck.
        sim.use_twin = self.render_mode != "human"
        return sim

    # How many scenes of earlier conditions are kept for reuse (held-out evaluation
    # plays several seeds per condition set).
    SCENE_CACHE = 4

    def _episode_conditions(self, options: dict[str, Any] | None) -> Conditions | None:
        """This episode's conditions: explicit ones from ``options``, else drawn from the
        spec with the env's generator, else None (the configured env)."""
        explicit = check_reset_options(options, type(self).__name__).get("conditions")
        if explicit is not None:
            cond = conditions_lib.conditions(explicit)
        elif self.randomize is not None:
            cond = conditions_lib.draw(self.randomize, self.np_random)
        else:
            return None
        return conditions_lib.resolve(cond, self.cfg)

    def _use_conditions(self, cond: Conditions | None) -> None:
        """Switch to the scene of ``cond`` (built the first time it is needed)."""
        if cond is None:
            sim = self._base_sim
        else:
            key = cond.model_copy(update={"initial_payload_kg": None})
            sim = self._sims.pop(key, None) or self._make_sim(self.recording, key)
            self._sims[key] = sim
            if len(self._sims) > self.SCENE_CACHE:
                self._sims.pop(next(iter(self._sims)))
        if sim is not self.sim:
            self.close()  # a renderer or viewer shows the previous scene's model
            self.sim = sim
        self.conditions = cond

    # --------------------------------------------------------------- gymnasium
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._was_reset = True
        cond = self._episode_conditions(options)
        self._use_conditions(cond)
        if cond is None:
            self.sim.reset(self.np_random)
        else:
            self.sim.reset(self.np_random, cond.initial_payload_kg)
        snap = self.sim.snapshot()
        self._exposure = self._measure(snap)
        obs, info = self._observation(snap), self._info(snap, 0.0, 0.0, 0.0, None)
        if cond is not None:
            info.update(conditions_lib.flat(cond))
            info["condition_ground_youngs_modulus_pa"] = float(self.sim.truck.setup.ground.youngs_modulus_pa)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if not self._needs_reset_checked():
            raise gym.error.ResetNeeded("GentleDump: call reset() before step()")
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"action must be 2 numbers (release rate, height) in [-1, 1], got {action!r:.80}"
            ) from None
        if a.shape != (2,):
            raise ValueError(
                "Action dimension mismatch: the action must have shape (2,) "
                f"(release rate, height), got shape {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        a = np.clip(a, -1.0, 1.0)
        limits = self.action_limits
        rep = self.sim.step(
            rate_kg_per_s=limits.rate_kg_per_s(float(a[0])), height_m=limits.height_m(float(a[1]))
        )
        snap = self.sim.snapshot()
        exposure = self._measure(snap)
        r_cfg = self.cfg.reward
        r_exposure = -(exposure - self._exposure) / r_cfg.exposure_scale
        r_time = -r_cfg.time_cost_per_s * rep.over_truck_s
        r_spill = -r_cfg.spill_cost_per_t * rep.spilled_kg / 1000.0
        self._exposure = exposure
        reward = float(r_exposure + r_time + r_spill)
        obs = self._observation(snap)
        info = self._info(snap, r_exposure, r_time, r_spill, rep)
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(rep.terminated), False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                try:
                    self._renderer = mujoco.Renderer(self.sim.model, height=480, width=640)
                except mujoco.FatalError as err:  # no OpenGL context (a headless machine)
                    raise gym.error.DependencyNotInstalled(
                        f"render_mode='rgb_array' could not create an OpenGL context ({err}). On a "
                        "headless machine set MUJOCO_GL=egl (or osmesa) before Python starts, e.g. "
                        "MUJOCO_GL=egl python train.py; hislo-video does so by itself"
                    ) from err
            # Draw a copy brought up to date by the kinematics: the scene's data may hold
            # the pile's and the dipper's poses of before the truck twin's last steps.
            if self._render_data is None:
                self._render_data = mujoco.MjData(self.sim.model)
            mujoco.mj_copyData(self._render_data, self.sim.model, self.sim.data)
            mujoco.mj_kinematics(self.sim.model, self._render_data)
            self._renderer.update_scene(self._render_data, camera="loading")
            self._draw_flying(self._renderer.scene)
            return self._renderer.render()
        if self._viewer is None:
            from mujoco import viewer

            self._viewer = viewer.launch_passive(self.sim.model, self.sim.data)
        self._viewer.sync()
        return None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # ---------------------------------------------------------------- helpers
    def _draw_flying(self, scene: mujoco.MjvScene) -> None:
        """Lumps in free flight are not MuJoCo bodies yet: draw them as extra spheres."""
        pos, radii = self.sim.material.flying_positions(float(self.sim.data.time))
        rgba = self.sim.model.geom_rgba[self.sim.scene.lump_geom[0]].astype(np.float32)
        for p, r in zip(pos, radii, strict=True):
            if scene.ngeom >= scene.maxgeom:
                break
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                mujoco.mjtGeom.mjGEOM_SPHERE,
                np.array([r, r, r]),
                p,
                np.eye(3).flatten(),
                rgba,
            )
            scene.ngeom += 1

    def history(self) -> dict[str, np.ndarray]:
        """Per-physics-step signals of the episode so far (``record=True``)."""
        return self.sim.meter.history.arrays()

    def _measure(self, snap: Snapshot) -> float:
        measure = self.cfg.reward.measure
        if measure == "vdv":
            return float(snap.seat_vdv[SEAT_TOTAL])
        if measure == "aw_energy":
            return snap.weighted_energy
        return snap.spine_dose_mps2

    def _observation(self, snap: Snapshot) -> np.ndarray:
        return contract.observation(
            snap, self.scales, self.observation_space.low, self.observation_space.high
        )

    def _info(self, snap: Snapshot, r_exposure, r_time, r_spill, rep) -> dict[str, Any]:
        """The info dict; ``rep`` is the step's StepReport (None at reset: nothing happened yet)."""
        info: dict[str, Any] = dict(snap.masses_kg)
        info.update(
            seat_acc_mps2=np.asarray(snap.seat_acc_mps2, dtype=float).copy(),
            seat_aw_mps2=snap.seat_aw_mps2,  # the snapshot's own copies
            seat_vdv=snap.seat_vdv,
            seat_spine_dose_mps2=snap.spine_dose_mps2,
            bed_force_n=float(snap.bed_force_n),
            bed_force_peak_n=float(snap.bed_force_peak_n),
            dipper_height_m=float(snap.dipper_height_m),
            release_rate_kg_s=float(snap.release_rate_kg_per_s),
            time_s=snap.time_s,
            pass_index=snap.pass_index,
            cycle_time_s=snap.cycle_time_s,
            over_truck_s=snap.over_truck_s,
            reward_exposure=float(r_exposure),
            reward_time=float(r_time),
            reward_spill=float(r_spill),
            phase=snap.phase,
            step_duration_s=float(rep.duration_s) if rep else 0.0,
            step_over_truck_s=float(rep.over_truck_s) if rep else 0.0,
            fast_forward_s=snap.fast_forward_s,
            pool_waits=int(rep.pool_waits) if rep else 0,
            forced_release=bool(rep.forced_release) if rep else False,
        )
        return info

    def _needs_reset_checked(self) -> bool:
        """True once reset() has run (the env is built with an episode in memory, but
        Gymnasium's contract is reset first; stepping before it is a caller's bug)."""
        return getattr(self, "_was_reset", False)

    @property
    def done(self) -> bool:
        return self.sim.phase is Phase.DONE


make_gentle_dump.metadata = GentleDumpEnv.metadata  # gym.make reads the render modes from the entry point
