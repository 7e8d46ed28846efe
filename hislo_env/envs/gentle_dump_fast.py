"""GentleDumpFast-v2: the reduced-order tier, with GentleDump-v2's contract.

The action, observation, reward and info are GentleDump-v2's (`GentleDumpEnv`,
`hislo_env.envs.contract`); the simulator is `hislo_env.simulation.fast` (the MuJoCo
truck linearised on a payload grid, lumps as impulses, the heap as a cone), about three
orders of magnitude cheaper. Three ways in:

- ``gymnasium.make("hislo/GentleDumpFast-v2")``: one env (`GentleDumpFastEnv`);
- ``gymnasium.make_vec("hislo/GentleDumpFast-v2", num_envs=N,
  vectorization_mode="vector_entry_point")``: `GentleDumpFastVectorEnv`, N envs stepped
  together with array operations (next-step autoreset, Gymnasium's default);
- `hislo_env.agents.fast_vec.FastVecEnv`: the same batch as a Stable-Baselines3 ``VecEnv``.

Env ``k`` of a batch seeded with ``seed`` plays the episode that a single env reset with
``seed + k`` plays, whatever the other envs do (tests/test_fast_tier.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np

from hislo_env.config import conditions as conditions_lib
from hislo_env.config import loader
from hislo_env.config.schema import Conditions, EnvConfig, FastTierConfig
from hislo_env.envs import contract
from hislo_env.envs.contract import SEAT_TOTAL, ActionLimits, check_reset_options
from hislo_env.envs.gentle_dump import GentleDumpEnv
from hislo_env.simulation import fast as fast_sim
from hislo_env.simulation.loading import Phase, StepReport
from hislo_env.simulation.snapshot import Snapshot

_PHASES = {i: Phase(name) for i, name in enumerate(fast_sim.PHASES)}
_HEALTH_K2 = np.square(fast_sim.HEALTH_K)  # (k factors of the health guidance)^2, per axis

# The conditions the fast tier randomises: the material and the payload already in the
# truck change each episode's lumps, heap and static pose, not the linear truck. The
# ground and the truck's parameters would need the truck linearised again (about 2 s for
# the payload grid, against 0.15 s for an episode), so they are refused.
FAST_CONDITIONS = (
    "particle_density_kg_per_m3",
    "bulk_density_kg_per_m3",
    "median_diameter_m",
    "geometric_std",
    "initial_payload_kg",
)


def _refuse(names: list[str], where: str) -> None:
    if names:
        raise loader.ConfigError(
            f"{where}: GentleDumpFast-v2 does not randomise {', '.join(names)}: its linear truck is "
            "linearised from the MuJoCo truck of the configured ground and truck parameters (about 2 s "
            "per distinct truck, against 0.15 s per episode). It randomises only "
            f"{', '.join(FAST_CONDITIONS)}; randomise the others on GentleDump-v2, or make one fast env "
            "per ground (ground='soft')"
        )


def check_fast_spec(spec) -> None:
    """A randomisation spec the fast tier can draw from (errors name what it cannot)."""
    if spec is not None:
        names = [n for n in conditions_lib.NAMES if n not in FAST_CONDITIONS and getattr(spec, n) is not None]
        _refuse(names, "randomize")


def check_fast_conditions(cond: Conditions, cfg: EnvConfig) -> None:
    """Resolved conditions the fast tier can play (the others at their configured values)."""
    nominal = conditions_lib.resolve(Conditions(), cfg)
    _refuse(
        [
            n
            for n in conditions_lib.NAMES
            if n not in FAST_CONDITIONS and getattr(cond, n) != getattr(nominal, n)
        ],
        "conditions",
    )


def fast_config(fast: str | Mapping | FastTierConfig | None) -> FastTierConfig:
    """The fast tier's parameters: an embedded name or YAML path, a dict of overrides of
    the embedded default, or a config."""
    if isinstance(fast, FastTierConfig):
        return fast
    if fast is None or isinstance(fast, str):
        return loader.load("fast", fast or "default")
    if not isinstance(fast, Mapping):
        raise TypeError(
            f"fast must be a config name, path or mapping of FastTierConfig fields, got {fast!r:.80}"
        )
    base = loader.load("fast", "default").model_dump()
    unknown = set(fast) - set(base)
    if unknown:
        raise ValueError(f"unknown fast-tier parameter(s) {sorted(unknown)}; known: {sorted(base)}")
    return loader.validate("fast", {**base, **dict(fast)}, where="fast")


class _SingleSim:
    """One env of a `FastLoadingSim`, with `LoadingSim`'s interface for `GentleDumpEnv`."""

    def __init__(self, cfg: EnvConfig, fast: FastTierConfig, record: bool, conditioned: bool = False):
        max_initial = conditions_lib.max_initial_payload_kg(cfg) if conditioned else None
        self.batch = fast_sim.FastLoadingSim(cfg, fast, 1, record=record, max_initial_payload_kg=max_initial)
        self.cfg = cfg
        self.episode_material = None  # the episode's MaterialConfig (conditioned sims)
        b = self.batch
        self.shovel, self.truck = b.shovel, b.truck
        self.dipper = b.dipper_limits
        self.meter = SimpleNamespace(fs_hz=b.fs_hz, history=SimpleNamespace(arrays=lambda: b.history_of(0)))
        self.pile_max_height_m = b.pile_max_height_m
        self._k = np.array([0])

    @property
    def phase(self) -> Phase:
        return _PHASES[int(self.batch.phase[0])]

    def reset(self, rng: np.random.Generator, initial_payload_kg: float = 0.0) -> None:
        if self.episode_material is None:
            self.batch.reset_envs(self._k, [rng])
        else:
            self.batch.reset_envs(self._k, [rng], [self.episode_material], np.array([initial_payload_kg]))

    def step(self, *, rate_kg_per_s: float, height_m: float) -> StepReport:
        r = self.batch.step(self._k, np.array([rate_kg_per_s]), np.array([height_m]))
        return StepReport(
            duration_s=float(r.duration_s[0]),
            over_truck_s=float(r.over_truck_s[0]),
            spilled_kg=float(r.spilled_kg[0]),
            terminated=bool(r.terminated[0]),
            pool_waits=0,
            forced_release=bool(r.forced_release[0]),
        )

    def snapshot(self) -> Snapshot:
        # `batch_snapshot`'s fields of env 0 read as scalars (the same floats: the same
        # arrays and the same array expressions; a test holds the two equal), without
        # building its arrays for one env, which costed a fifth of a fast episode's time.
        b, k = self.batch, self._k
        t = float(b.time_s[0])
        done = not np.isnan(b.loading_done_s[0])
        aw, vdv, energy = b.seat_meter.record_summary(0)
        return Snapshot(
            time_s=t,
            pass_index=int(b.pass_index[0]),
            phase=fast_sim.PHASES[int(b.phase[0])],
            dipper_height_m=float(b.height_m[0]),
            dipper_remaining_kg=float(b.dipper_kg[0]),
            release_rate_kg_per_s=float(b.rate_kg_per_s[0]),
            time_in_pass_s=float(t - b.arrival_s[0]) if b.present[0] else 0.0,
            pile_under_door_m=float(b.pile_under_door_m(k)[0]),
            masses_kg=b.masses_of(0),
            seat_stroke_m=float(b.stroke_m[0]),
            seat_weighted_rms_mps2=b.last_w_rms[0].copy(),
            cab_rms_mps2=float(b.last_cab_rms[0]),
            seat_acc_mps2=b.last_seat_acc[0].copy(),
            bed_force_n=float(b.last_bed_n[0]),
            bed_force_peak_n=float(b.last_peak_n[0]),
            seat_aw_mps2=aw,
            seat_vdv=vdv,
            spine_dose_mps2=float(b.spine.dose_mps2[0]),
            weighted_energy=float((energy * _HEALTH_K2).sum()),
            cycle_time_s=float(b.loading_done_s[0]) if done else t,
            over_truck_s=float(b.over_truck_s[0]),
            fast_forward_s=float(b.fast_forward_s[0]),
        )


def batch_snapshot(b: fast_sim.FastLoadingSim, idx: np.ndarray) -> SimpleNamespace:
    """The `Snapshot` fields of envs ``idx`` as arrays (vector fields axis first)."""
    t = b.time_s[idx]
    present = b.present[idx]
    done = ~np.isnan(b.loading_done_s[idx])
    return SimpleNamespace(
        time_s=t,
        pass_index=b.pass_index[idx],
        phase=np.array([fast_sim.PHASES[p] for p in b.phase[idx]]),
        dipper_height_m=b.height_m[idx],
        dipper_remaining_kg=b.dipper_kg[idx],
        release_rate_kg_per_s=b.rate_kg_per_s[idx],
        time_in_pass_s=np.where(present, t - b.arrival_s[idx], 0.0),
        pile_under_door_m=b.pile_under_door_m(idx),
        masses_kg=b.masses(idx),
        seat_stroke_m=b.stroke_m[idx],
        seat_weighted_rms_mps2=b.last_w_rms[idx].T,
        cab_rms_mps2=b.last_cab_rms[idx],
        seat_acc_mps2=b.last_seat_acc[idx].T,
        bed_force_n=b.last_bed_n[idx],
        bed_force_peak_n=b.last_peak_n[idx],
        seat_aw_mps2=np.vstack((b.seat_meter.aw[idx].T, b.seat_meter.aw_total[idx])),
        seat_vdv=np.vstack((b.seat_meter.vdv[idx].T, b.seat_meter.vdv_total[idx])),
        spine_dose_mps2=b.spine.dose_mps2[idx],
        weighted_energy=(b.seat_meter.energy[idx] * np.square(fast_sim.HEALTH_K)).sum(axis=1),
        cycle_time_s=np.where(done, b.loading_done_s[idx], t),
        over_truck_s=b.over_truck_s[idx],
        fast_forward_s=b.fast_forward_s[idx],
    )


class GentleDumpFastEnv(GentleDumpEnv):
    """GentleDump-v2's contract on the reduced-order simulator (`hislo_env.simulation.fast`).

    Arguments as `GentleDumpEnv` (one config dict and/or keyword overrides of
    ``configs/env/gentle_dump.yaml``), plus ``fast``: the fast tier's parameters (an
    embedded name or YAML path of ``configs/fast``, or a dict overriding
    ``configs/fast/default.yaml``). There is nothing to render (no MuJoCo scene of the
    material): ``render_mode`` must be None. ``info["pool_waits"]`` is always 0 (the
    door never waits) and ``info["mass_loose_kg"]`` 0 (a landed lump joins the payload
    at the end of its control step).

    ``randomize`` and ``reset(options={"conditions": ...})`` as on GentleDump-v2, for the
    conditions in `FAST_CONDITIONS` (material densities, lump sizes, the initial payload;
    one linear truck, its payload grid extended to the load limit, serves them all); the
    ground and the truck parameters are refused with an error saying why. The linear
    truck's payload inertia keeps the configured bulk density (the heap's volume and the
    door's exit speed use the episode's)."""

    metadata = {"render_modes": [], "render_fps": 10}

    def __init__(
        self,
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        record: bool = False,
        fast: str | Mapping | None = None,
        **kwargs: Any,
    ):
        if render_mode is not None:
            raise NothingToRender("GentleDumpFast has nothing to render: render_mode must be None")
        self.fast_cfg = fast_config(fast)
        self._conditioned: _SingleSim | None = None
        super().__init__(config, render_mode=None, record=record, **kwargs)
        check_fast_spec(self.randomize)
        # EzPickle: keep the fast parameters too.
        self._ezpickle_kwargs = {**self._ezpickle_kwargs, "fast": self.fast_cfg.model_dump()}

    def _make_sim(self, record: bool, conditions: Conditions | None = None):
        return _SingleSim(self.cfg, self.fast_cfg, record, conditioned=conditions is not None)

    def _use_conditions(self, cond: Conditions | None) -> None:
        """One conditioned simulator serves every condition set (the material is the
        episode's, the payload the reset's)."""
        if cond is None:
            self.sim = self._base_sim
        else:
            check_fast_conditions(cond, self.cfg)
            if self._conditioned is None:
                self._conditioned = self._make_sim(self.recording, cond)
            self._conditioned.episode_material = conditions_lib.material(
                cond, loader.load("material", self.cfg.material)
            )
            self.sim = self._conditioned
        self.conditions = cond

    def render(self):
        gym.logger.warn("GentleDumpFast has nothing to render")
        return None


class NothingToRender(ValueError, TypeError):
    """A render mode given to the fast tier, which has no scene to draw. A TypeError too, as
    for an argument an env does not take: Stable-Baselines3's ``make_vec_env`` asks for
    ``render_mode="rgb_array"`` and falls back to no render mode on a TypeError."""


def make_gentle_dump_fast(
    config=None, render_mode=None, record: bool = False, fast=None, **kwargs
) -> gym.Env:
    """Registered entry point: `GentleDumpFastEnv` in the config's own TimeLimit."""
    from gymnasium.wrappers import TimeLimit

    env = GentleDumpFastEnv(config, render_mode=render_mode, record=record, fast=fast, **kwargs)
    return TimeLimit(env, max_episode_steps=env.cfg.max_episode_steps)


make_gentle_dump_fast.metadata = GentleDumpFastEnv.metadata


# ------------------------------------------------------------------------ batch
INFO_KEYS = (
    "mass_dipper_kg",
    "mass_airborne_kg",
    "mass_body_kg",
    "mass_loose_kg",
    "mass_spilled_kg",
    "mass_total_kg",
    "mass_dug_kg",
    "seat_acc_mps2",
    "seat_aw_mps2",
    "seat_vdv",
    "seat_spine_dose_mps2",
    "bed_force_n",
    "bed_force_peak_n",
    "dipper_height_m",
    "release_rate_kg_s",
    "time_s",
    "pass_index",
    "cycle_time_s",
    "over_truck_s",
    "reward_exposure",
    "reward_time",
    "reward_spill",
    "phase",
    "step_duration_s",
    "step_over_truck_s",
    "fast_forward_s",
    "pool_waits",
    "forced_release",
)


class FastBatch:
    """N fast-tier envs with GentleDump's contract, stepped together: the shared core of
    `GentleDumpFastVectorEnv` (Gymnasium) and `FastVecEnv` (Stable-Baselines3).
    Per-env episode step counts give the config's TimeLimit truncation."""

    def __init__(self, n_envs: int, config: dict | None = None, fast=None, randomize=None, **kwargs: Any):
        if config is not None and not isinstance(config, Mapping):
            raise TypeError(f"config must be a mapping of EnvConfig fields, got {config!r:.80}")
        self.cfg = loader.env_config(config, kwargs)
        self.fast_cfg = fast_config(fast)
        self.n = int(n_envs)
        self.randomize = None if randomize is None else conditions_lib.randomization_spec(randomize)
        check_fast_spec(self.randomize)
        max_initial = None if self.randomize is None else conditions_lib.max_initial_payload_kg(self.cfg)
        self.sim = fast_sim.FastLoadingSim(
            self.cfg, self.fast_cfg, self.n, max_initial_payload_kg=max_initial
        )
        self._material = loader.load("material", self.cfg.material)
        s = self.sim
        self.action_limits = ActionLimits(
            max_rate_kg_per_s=s.shovel.max_release_rate_kg_per_s,
            min_height_m=s.dipper_limits.min_height_m,
            max_height_m=s.dipper_limits.max_height_m,
            pile_clearance_m=s.shovel.pile_clearance_m,
            hoist_speed_mps=s.shovel.hoist_speed_mps,
            door_opening_time_s=s.shovel.door_opening_time_s,
        )
        self.pass_mass_kg = float(s.shovel.pass_mass_kg)
        self.sample_rate_hz = float(s.fs_hz)
        self.scales = contract.Scales(
            pass_mass_kg=self.pass_mass_kg,
            max_rate_kg_per_s=self.action_limits.max_rate_kg_per_s,
            rated_payload_kg=s.truck.setup.truck.masses.rated_payload_kg,
            n_passes=self.cfg.n_passes,
            seat_travel_m=s.truck.setup.truck.seat.travel_m,
            max_height_m=s.dipper_limits.max_height_m,
            pile_max_height_m=s.pile_max_height_m,
            episode_s=self.cfg.max_episode_steps * self.cfg.control_period_s,
        )
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        low, high = contract.observation_bounds(self.scales)
        self.single_observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.low, self.high = low, high
        self.steps = np.zeros(self.n, dtype=int)
        self.exposure = np.zeros(self.n)
        self.render_mode = None  # nothing to render (read by SB3's VecEnv)
        self.all = np.arange(self.n)

    def measure(self, snap) -> np.ndarray:
        m = self.cfg.reward.measure
        if m == "vdv":
            return snap.seat_vdv[SEAT_TOTAL]
        if m == "aw_energy":
            return snap.weighted_energy
        return snap.spine_dose_mps2

    def reset(self, idx: np.ndarray, seeds: list[int | None], conditions=None) -> tuple[np.ndarray, dict]:
        """New episodes in envs ``idx``; with ``randomize`` each env draws its conditions
        from its own generator first (env k of a batch seeded with s plays the episode of
        a single env reset with s + k), or all take the explicit ``conditions``."""
        rngs = [np.random.default_rng(s) for s in seeds]
        if conditions is not None and self.randomize is None:
            raise ValueError(
                "conditions need a batch built with randomize=... (it sizes the linear truck's "
                "payload grid for an initial payload)"
            )
        conds = None
        if self.randomize is not None:
            given = None if conditions is None else conditions_lib.conditions(conditions)
            conds = [
                conditions_lib.resolve(given or conditions_lib.draw(self.randomize, rng), self.cfg)
                for rng in rngs
            ]
            for c in conds:
                check_fast_conditions(c, self.cfg)
            self.sim.reset_envs(
                idx,
                rngs,
                [conditions_lib.material(c, self._material) for c in conds],
                np.array([c.initial_payload_kg for c in conds]),
            )
        else:
            self.sim.reset_envs(idx, rngs)
        self.steps[idx] = 0
        snap = batch_snapshot(self.sim, idx)
        self.exposure[idx] = self.measure(snap)
        zeros = np.zeros(idx.size)
        info = self._info(snap, zeros, zeros, zeros, None)
        if conds is not None:
            flat = [conditions_lib.flat(c) for c in conds]
            info.update({k: np.array([f[k] for f in flat]) for k in flat[0]})
        return contract.observation_batch(snap, self.scales, self.low, self.high), info

    def step(self, idx: np.ndarray, actions: np.ndarray):
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (idx.size, 2):
            raise ValueError(f"actions must have shape ({idx.size}, 2) (release rate, height), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("actions must be finite")
        a = np.clip(a, -1.0, 1.0)
        lim = self.action_limits
        # ActionLimits' own mapping (elementwise: the same floats as the single env's)
        rate, height = lim.rate_kg_per_s(a[:, 0]), lim.height_m(a[:, 1])
        rep = self.sim.step(idx, rate, height)
        snap = batch_snapshot(self.sim, idx)
        exposure = self.measure(snap)
        r = self.cfg.reward
        r_exp = -(exposure - self.exposure[idx]) / r.exposure_scale
        r_time = -r.time_cost_per_s * rep.over_truck_s
        r_spill = -r.spill_cost_per_t * rep.spilled_kg / 1000.0
        self.exposure[idx] = exposure
        self.steps[idx] += 1
        truncated = (self.steps[idx] >= self.cfg.max_episode_steps) & ~rep.terminated
        obs = contract.observation_batch(snap, self.scales, self.low, self.high)
        info = self._info(snap, r_exp, r_time, r_spill, rep)
        return obs, r_exp + r_time + r_spill, rep.terminated, truncated, info

    def _info(self, snap, r_exp, r_time, r_spill, rep) -> dict[str, np.ndarray]:
        n = snap.time_s.size
        info = {k: np.asarray(v, dtype=float) for k, v in snap.masses_kg.items()}
        info.update(
            seat_acc_mps2=snap.seat_acc_mps2.T.copy(),
            seat_aw_mps2=snap.seat_aw_mps2.T.copy(),
            seat_vdv=snap.seat_vdv.T.copy(),
            seat_spine_dose_mps2=snap.spine_dose_mps2,
            bed_force_n=snap.bed_force_n,
            bed_force_peak_n=snap.bed_force_peak_n,
            dipper_height_m=snap.dipper_height_m,
            release_rate_kg_s=snap.release_rate_kg_per_s,
            time_s=snap.time_s,
            pass_index=snap.pass_index,
            cycle_time_s=snap.cycle_time_s,
            over_truck_s=snap.over_truck_s,
            reward_exposure=np.asarray(r_exp, dtype=float),
            reward_time=np.asarray(r_time, dtype=float),
            reward_spill=np.asarray(r_spill, dtype=float),
            phase=snap.phase,
            step_duration_s=rep.duration_s if rep else np.zeros(n),
            step_over_truck_s=rep.over_truck_s if rep else np.zeros(n),
            fast_forward_s=snap.fast_forward_s,
            pool_waits=np.zeros(n, dtype=int),
            forced_release=rep.forced_release if rep else np.zeros(n, dtype=bool),
        )
        return info


class GentleDumpFastVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` GentleDumpFast envs stepped as one batch (Gymnasium's next-step
    autoreset: the step after an episode ended resets that env, ignores its action and
    returns its first observation with reward 0). ``info`` is Gymnasium's vector form:
    each key an array over envs, with a boolean ``_key`` mask."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self, num_envs: int = 1, config: dict | None = None, fast=None, randomize=None, **kwargs: Any
    ):
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.batch = FastBatch(num_envs, config, fast, randomize, **kwargs)
        self.num_envs = num_envs
        self.single_action_space = self.batch.single_action_space
        self.single_observation_space = self.batch.single_observation_space
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_limits = self.batch.action_limits
        self.cfg = self.batch.cfg
        self._needs_reset = np.zeros(num_envs, dtype=bool)
        self._seeds: list[int | None] = [None] * num_envs
        self._was_reset = False

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        options = check_reset_options(options, type(self).__name__)
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=None if seed is None else int(seed))
            seeds = [None if seed is None else int(seed) + k for k in range(self.num_envs)]
        else:  # one seed per env, as gymnasium's vector envs take them (None: drawn)
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have num_envs = {self.num_envs} entries, got {len(seeds)}")
            super().reset(seed=next((int(s) for s in seeds if s is not None), None))
        if any(s is None for s in seeds):  # drawn only then: the generator's later draws (autoresets) stay
            drawn = iter(int(s) for s in self.np_random.integers(0, 2**31 - 1, size=self.num_envs))
            seeds = [next(drawn) if s is None else int(s) for s in seeds]
        self._was_reset = True
        obs, info = self.batch.reset(self.batch.all, seeds, options.get("conditions"))
        self._needs_reset[:] = False
        return obs, self._merge({}, info, self.batch.all)

    def step(self, actions):
        if not self._was_reset:
            raise gym.error.ResetNeeded("GentleDumpFastVectorEnv: call reset() before step()")
        actions = np.asarray(actions)
        shape = (self.num_envs, *self.single_action_space.shape)
        if actions.shape != shape:
            raise ValueError(f"actions must have shape {shape} (one row per env), got {actions.shape}")
        obs = np.zeros((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)
        reward = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        info: dict = {}
        redo = np.flatnonzero(self._needs_reset)
        go = np.flatnonzero(~self._needs_reset)
        if go.size:
            o, r, te, tr, inf = self.batch.step(go, actions[go])
            obs[go], reward[go], terminated[go], truncated[go] = o, r, te, tr
            info = self._merge(info, inf, go)
        if redo.size:
            seeds = [int(s) for s in self.np_random.integers(0, 2**31 - 1, size=redo.size)]
            o, inf = self.batch.reset(redo, seeds)
            obs[redo] = o
            info = self._merge(info, inf, redo)
        self._needs_reset = terminated | truncated
        return obs, reward, terminated, truncated, info

    def _merge(self, info: dict, part: dict, idx: np.ndarray) -> dict:
        for k, v in part.items():
            v = np.asarray(v)
            if k not in info:
                info[k] = np.zeros(
                    (self.num_envs, *v.shape[1:]), dtype=v.dtype if v.dtype.kind != "U" else object
                )
                info["_" + k] = np.zeros(self.num_envs, dtype=bool)
            info[k][idx] = v
            info["_" + k][idx] = True
        return info
