"""GentleDump-v1: dump shovel passes into a haul truck gently, without losing time."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from hislo_env.config import loader
from hislo_env.config.schema import EnvConfig
from hislo_env.simulation.loading import LoadingSim, Phase

OBSERVATION_NAMES = (
    "dipper_height_m",            # door height above the body floor
    "dipper_fill",                # material still in the dipper / pass mass
    "release_rate_fraction",      # door flow / maximum flow
    "payload_fraction",           # material in the truck / rated payload
    "airborne_fraction",          # material between door and truck / pass mass
    "pass_fraction",              # pass index / number of passes
    "time_in_pass_s",             # time the dipper has been over the truck this pass
    "pile_under_door_m",          # material under the door, above the floor
    "seat_weighted_rms_x_mps2",   # ISO-weighted seat r.m.s. over the last step (Wd)
    "seat_weighted_rms_y_mps2",   # (Wd)
    "seat_weighted_rms_z_mps2",   # (Wk)
    "cab_floor_rms_z_mps2",       # unweighted cab floor z r.m.s. over the last step
    "seat_aw_total_mps2",         # a_v since the episode start, health factors
    "seat_vdv_total",             # VDV since the episode start, health factors, m/s^1.75
    "bed_force_peak_mn",          # largest force of material on the body in the last step
    "seat_stroke_fraction",       # seat suspension position / its travel
)  # fmt: skip


MAX_ACCELERATION_MPS2 = 100.0
MAX_VDV = 1000.0
SEAT_TOTAL = 3  # index of the total value (health k factors) in the x, y, z, total info vectors
MAX_FORCE_MN = 100.0


def default_config() -> dict[str, Any]:
    """The embedded default configuration (configs/env/gentle_dump.yaml) as a dict."""
    return loader.load("env", "gentle_dump").model_dump()


def _check_display() -> None:
    """render_mode='human' opens a GLFW window; without a display GLFW's failure ends
    the whole process (nothing to catch), so refuse here with a Python exception."""
    import os
    import sys

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise gym.error.DependencyNotInstalled(
            "render_mode='human' needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); on a headless machine "
            "use render_mode='rgb_array' with MUJOCO_GL=egl (or osmesa), e.g. hislo-video"
        )


def make_gentle_dump(config: dict[str, Any] | None = None, render_mode: str | None = None, record: bool = False,
                     **kwargs: Any) -> gym.Env:  # fmt: skip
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


def _merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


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
    full in 0.5 s), door height above the body floor in [1.8, 6.25 m] (the dipper moves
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

    **Info** (every step): ``mass_dipper_kg``, ``mass_airborne_kg``, ``mass_body_kg``,
    ``mass_spilled_kg``, ``mass_total_kg`` (= dug; the four add up to it),
    ``mass_loose_kg``, ``seat_acc_mps2`` (gravity removed, seat frame, last physics step),
    ``seat_aw_mps2`` and ``seat_vdv`` (x, y, z, total with the health factors, since the
    start), ``seat_spine_dose_mps2``, ``bed_force_n`` and ``bed_force_peak_n`` (vertical
    force of the loose material on the body: last physics step, largest in the step),
    ``dipper_height_m``, ``release_rate_kg_s``, ``time_s``, ``pass_index``,
    ``cycle_time_s`` (loading time: from the first arrival until the last pass left the
    dipper, or until now), ``over_truck_s``, the reward terms ``reward_exposure``,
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

    **Version history.** v1 (hislo_env 0.2): lumps carry their own inertia (v0 gave every
    lump the inertia of the largest one, 3,622 kg, while gravity pulled on its real mass;
    lumps sank at 1-4 m/s^2 and hit the body with several times their mass), the payload
    is a body welded to the dump body (its collision tree stays where it was compiled),
    MuJoCo pinned to 4.1.0. Every number changed; v0 is no longer registered.
    v0 (hislo_env 0.1): first release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, config: dict[str, Any] | None = None, render_mode: str | None = None, record: bool = False, **kwargs: Any):
        EzPickle.__init__(self, config, render_mode, record, **kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        if render_mode == "human":
            _check_display()
        if config is not None and not isinstance(config, Mapping):
            raise TypeError(f"GentleDump config must be a mapping of EnvConfig fields (e.g. {{'n_passes': 1}}), got {type(config).__name__} {config!r:.80}")
        if not isinstance(record, bool):
            raise TypeError(f"record must be True or False, got {record!r}")
        merged = _merge(_merge(default_config(), dict(config or {})), kwargs)
        self.cfg: EnvConfig = loader.validate("env", merged, where="GentleDump config")
        self.render_mode = render_mode
        self.sim = LoadingSim(self.cfg, record=record)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = self._observation_space()
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        self._last: dict[str, Any] = {}

    # --------------------------------------------------------------- gymnasium
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._was_reset = True
        self.sim.reset(self.np_random)
        self._exposure = self._measure()
        self._spilled_kg = 0.0
        self._last = {"seat_weighted_rms": np.zeros(3), "cab_rms": 0.0, "bed_peak": 0.0, "bed": 0.0, "seat_acc": np.zeros(3)}
        obs, info = self._observation(), self._info(0.0, 0.0, 0.0, None)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if not self._needs_reset_checked():
            raise gym.error.ResetNeeded("GentleDump: call reset() before step()")
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be 2 numbers (release rate, height) in [-1, 1], got {action!r:.80}") from None
        if a.shape != (2,):
            raise ValueError(f"Action dimension mismatch: the action must have shape (2,) (release rate, height), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        a = np.clip(a, -1.0, 1.0)
        rep = self.sim.step(float(a[0]), float(a[1]))
        vib = rep.vibration
        self._last = {"seat_weighted_rms": vib.seat_weighted_rms_mps2, "cab_rms": vib.cab_rms_mps2,
                      "bed_peak": rep.bed_force_peak_n, "bed": vib.bed_force_n, "seat_acc": vib.seat_acc_mps2}  # fmt: skip
        exposure = self._measure()
        r_cfg = self.cfg.reward
        r_exposure = -(exposure - self._exposure) / r_cfg.exposure_scale
        r_time = -r_cfg.time_cost_per_s * rep.over_truck_s
        r_spill = -r_cfg.spill_cost_per_t * rep.spilled_kg / 1000.0
        self._exposure = exposure
        reward = float(r_exposure + r_time + r_spill)
        obs = self._observation()
        info = self._info(r_exposure, r_time, r_spill, rep)
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(rep.terminated), False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.sim.model, height=480, width=640)
            self._renderer.update_scene(self.sim.data, camera="loading")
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
            mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([r, r, r]), p, np.eye(3).flatten(), rgba)
            scene.ngeom += 1

    def _observation_space(self) -> gym.spaces.Box:
        """Physical bounds where they exist (heights, fractions, the payload of all
        passes, the time limit); for vibration and force, bounds no loading reaches in
        practice (100 m/s^2, VDV 1000 m/s^1.75, 100 MN), values beyond are clipped."""
        sim, d = self.sim, self.sim.dipper
        all_passes = self.cfg.n_passes * sim.shovel.pass_mass_kg / sim.truck.setup.truck.masses.rated_payload_kg
        episode_s = self.cfg.max_episode_steps * self.cfg.control_period_s
        acc, vdv, force_mn = MAX_ACCELERATION_MPS2, MAX_VDV, MAX_FORCE_MN
        high = [d.max_height_m, 1.0, 1.0, all_passes, 1.0, 1.0, episode_s, sim.scene.pile_grid.max_height_m,
                acc, acc, acc, acc, acc, vdv, force_mn, 2.0]  # fmt: skip
        low = np.zeros(len(OBSERVATION_NAMES))
        low[-1] = -2.0
        return gym.spaces.Box(low.astype(np.float32), np.array(high, dtype=np.float32), dtype=np.float32)

    def history(self) -> dict[str, np.ndarray]:
        """Per-physics-step signals of the episode so far (``record=True``)."""
        return self.sim.meter.history.arrays()

    def _measure(self) -> float:
        meter = self.sim.meter
        measure = self.cfg.reward.measure
        if measure == "vdv":
            return float(meter.seat_vdv[SEAT_TOTAL])
        if measure == "aw_energy":
            return meter.weighted_energy
        return meter.spine_dose_mps2

    def _observation(self) -> np.ndarray:
        sim, d = self.sim, self.sim.dipper
        m = sim.material.masses()
        pass_kg = sim.shovel.pass_mass_kg
        seat_adr = sim.model.jnt_qposadr[sim.model.joint("seat_z").id]
        over_pass = float(sim.data.time) - sim.pass_arrival_s if d.present else 0.0
        last = self._last
        obs = np.array(
            [
                d.height_m, sim.dipper_remaining_kg / pass_kg, d.rate_kg_per_s / sim.shovel.max_release_rate_kg_per_s,
                m["mass_body_kg"] / sim.truck.setup.truck.masses.rated_payload_kg, m["mass_airborne_kg"] / pass_kg,
                sim.pass_index / self.cfg.n_passes, over_pass, max(sim.door_floor_limit_m() - sim.shovel.pile_clearance_m, 0.0),
                *last["seat_weighted_rms"], last["cab_rms"], float(sim.meter.seat_aw_mps2[SEAT_TOTAL]), float(sim.meter.seat_vdv[SEAT_TOTAL]),
                last["bed_peak"] / 1e6, float(sim.data.qpos[seat_adr]) / sim.truck.setup.truck.seat.travel_m,
            ],
            dtype=np.float64,
        )  # fmt: skip
        lo, hi = self.observation_space.low, self.observation_space.high
        return np.clip(obs, lo, hi).astype(np.float32)

    def _info(self, r_exposure, r_time, r_spill, rep) -> dict[str, Any]:
        """The info dict; ``rep`` is the step's StepReport (None at reset: nothing happened yet)."""
        sim = self.sim
        info: dict[str, Any] = dict(sim.material.masses())
        info.update(
            seat_acc_mps2=np.asarray(self._last["seat_acc"], dtype=float).copy(),
            seat_aw_mps2=sim.meter.seat_aw_mps2.copy(),
            seat_vdv=sim.meter.seat_vdv.copy(),
            seat_spine_dose_mps2=sim.meter.spine_dose_mps2,
            bed_force_n=float(self._last["bed"]),
            bed_force_peak_n=float(self._last["bed_peak"]),
            dipper_height_m=float(sim.dipper.height_m),
            release_rate_kg_s=float(sim.dipper.rate_kg_per_s),
            time_s=float(sim.data.time),
            pass_index=int(sim.pass_index),
            cycle_time_s=sim.loading_time_s(),
            over_truck_s=float(sim.over_truck_s),
            reward_exposure=float(r_exposure),
            reward_time=float(r_time),
            reward_spill=float(r_spill),
            phase=sim.phase.value,
            step_duration_s=float(rep.duration_s) if rep else 0.0,
            step_over_truck_s=float(rep.over_truck_s) if rep else 0.0,
            fast_forward_s=float(sim.fast_forward_s),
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
