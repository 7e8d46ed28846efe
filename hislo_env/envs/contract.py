"""The env's contract: what an agent, a policy or an evaluation may rely on.

- `ActionLimits`: the physical ranges behind the normalised action (release rate,
  door height) and the one place that maps between them and ``[-1, 1]``; the env
  publishes its own as ``env.unwrapped.action_limits``.
- `OBSERVATIONS`: the observation table, one row per entry: name, bounds and how the
  value is read from the step's `Snapshot` (the simulator's state as the env sees it).
- `SEAT_TOTAL`: the index of the total value in the (x, y, z, total) info vectors.

Nothing here reaches into the simulator: `Snapshot` is what `LoadingSim.snapshot()`
hands over once per step, and `Scales` the constants of the configuration that turn it
into fractions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hislo_env.simulation.snapshot import Snapshot

SEAT_TOTAL = 3  # index of the total value (health k factors) in the x, y, z, total info vectors

# Bounds for values with no physical limit: no loading reaches them in practice; values
# beyond are clipped (documented in GentleDumpEnv).
MAX_ACCELERATION_MPS2 = 100.0
MAX_VDV = 1000.0
MAX_FORCE_MN = 100.0


@dataclass(frozen=True)
class ActionLimits:
    """The command ranges of the env's shovel.

    The action is ``(u_rate, u_height)`` in ``[-1, 1]^2``, mapped linearly: ``u_rate = -1``
    is a shut door, ``+1`` ``max_rate_kg_per_s``; ``u_height`` spans
    ``[min_height_m, max_height_m]`` above the body floor. The door follows the rate
    command at most from shut to full in ``door_opening_time_s``, the dipper moves at
    most ``hoist_speed_mps`` and stays ``pile_clearance_m`` above the material under it.
    """

    max_rate_kg_per_s: float
    min_height_m: float
    max_height_m: float
    pile_clearance_m: float
    hoist_speed_mps: float
    door_opening_time_s: float

    @staticmethod
    def of(env) -> ActionLimits:
        """The limits an env publishes (any wrapper around a GentleDump env)."""
        return env.unwrapped.action_limits

    def rate_kg_per_s(self, u_rate: float) -> float:
        """Action component in [-1, 1] -> commanded release rate, kg/s."""
        return 0.5 * (u_rate + 1.0) * self.max_rate_kg_per_s

    def height_m(self, u_height: float) -> float:
        """Action component in [-1, 1] -> commanded door height above the floor, m."""
        return self.min_height_m + 0.5 * (u_height + 1.0) * (self.max_height_m - self.min_height_m)

    def action(self, rate_kg_per_s: float, height_m: float) -> np.ndarray:
        """Physical command -> the env's action (float32, clipped to the box)."""
        u_rate = 2.0 * rate_kg_per_s / self.max_rate_kg_per_s - 1.0
        u_height = 2.0 * (height_m - self.min_height_m) / (self.max_height_m - self.min_height_m) - 1.0
        return np.clip(np.array([u_rate, u_height], dtype=np.float32), -1.0, 1.0)


@dataclass(frozen=True)
class Scales:
    """Configuration constants the observation is expressed in."""

    pass_mass_kg: float
    max_rate_kg_per_s: float
    rated_payload_kg: float
    n_passes: int
    seat_travel_m: float
    max_height_m: float  # the dipper's top door height above the floor
    pile_max_height_m: float  # the highest pile column
    episode_s: float  # max_episode_steps x control period


@dataclass(frozen=True)
class ObservationTerm:
    name: str
    low: Callable[[Scales], float]
    high: Callable[[Scales], float]
    value: Callable[[Snapshot, Scales], float]
    doc: str


def _zero(_: Scales) -> float:
    return 0.0


def _one(_: Scales) -> float:
    return 1.0


def _const(x: float) -> Callable[[Scales], float]:
    return lambda _: x


_ACC = _const(MAX_ACCELERATION_MPS2)

OBSERVATIONS: tuple[ObservationTerm, ...] = (
    ObservationTerm(
        "dipper_height_m",
        _zero,
        lambda s: s.max_height_m,
        lambda n, s: n.dipper_height_m,
        "door height above the body floor",
    ),
    ObservationTerm(
        "dipper_fill",
        _zero,
        _one,
        lambda n, s: n.dipper_remaining_kg / s.pass_mass_kg,
        "material still in the dipper / pass mass",
    ),
    ObservationTerm(
        "release_rate_fraction",
        _zero,
        _one,
        lambda n, s: n.release_rate_kg_per_s / s.max_rate_kg_per_s,
        "door flow / maximum flow",
    ),
    ObservationTerm(
        "payload_fraction",
        _zero,
        lambda s: s.n_passes * s.pass_mass_kg / s.rated_payload_kg,
        lambda n, s: n.masses_kg["mass_body_kg"] / s.rated_payload_kg,
        "material in the truck / rated payload",
    ),
    ObservationTerm(
        "airborne_fraction",
        _zero,
        _one,
        lambda n, s: n.masses_kg["mass_airborne_kg"] / s.pass_mass_kg,
        "material between door and truck / pass mass",
    ),
    ObservationTerm(
        "pass_fraction", _zero, _one, lambda n, s: n.pass_index / s.n_passes, "pass index / number of passes"
    ),
    ObservationTerm(
        "time_in_pass_s",
        _zero,
        lambda s: s.episode_s,
        lambda n, s: n.time_in_pass_s,
        "time the dipper has been over the truck this pass",
    ),
    ObservationTerm(
        "pile_under_door_m",
        _zero,
        lambda s: s.pile_max_height_m,
        lambda n, s: n.pile_under_door_m,
        "material under the door, above the floor",
    ),
    ObservationTerm(
        "seat_weighted_rms_x_mps2",
        _zero,
        _ACC,
        lambda n, s: n.seat_weighted_rms_mps2[0],
        "ISO-weighted seat r.m.s. over the last step (Wd)",
    ),
    ObservationTerm(
        "seat_weighted_rms_y_mps2", _zero, _ACC, lambda n, s: n.seat_weighted_rms_mps2[1], "(Wd)"
    ),
    ObservationTerm(
        "seat_weighted_rms_z_mps2", _zero, _ACC, lambda n, s: n.seat_weighted_rms_mps2[2], "(Wk)"
    ),
    ObservationTerm(
        "cab_floor_rms_z_mps2",
        _zero,
        _ACC,
        lambda n, s: n.cab_rms_mps2,
        "unweighted cab floor z r.m.s. over the last step",
    ),
    ObservationTerm(
        "seat_aw_total_mps2",
        _zero,
        _ACC,
        lambda n, s: n.seat_aw_mps2[SEAT_TOTAL],
        "a_v since the episode start, health factors",
    ),
    ObservationTerm(
        "seat_vdv_total",
        _zero,
        _const(MAX_VDV),
        lambda n, s: n.seat_vdv[SEAT_TOTAL],
        "VDV since the episode start, health factors, m/s^1.75",
    ),
    ObservationTerm(
        "bed_force_peak_mn",
        _zero,
        _const(MAX_FORCE_MN),
        lambda n, s: n.bed_force_peak_n / 1e6,
        "largest force of material on the body in the last step",
    ),
    ObservationTerm(
        "seat_stroke_fraction",
        _const(-2.0),
        _const(2.0),
        lambda n, s: n.seat_stroke_m / s.seat_travel_m,
        "seat suspension position / its travel",
    ),
)

OBSERVATION_NAMES: tuple[str, ...] = tuple(term.name for term in OBSERVATIONS)


def observation_bounds(scales: Scales) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation box, float32."""
    low = np.array([term.low(scales) for term in OBSERVATIONS], dtype=np.float32)
    high = np.array([term.high(scales) for term in OBSERVATIONS], dtype=np.float32)
    return low, high


def observation(snapshot: Snapshot, scales: Scales, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The observation of a snapshot, clipped to the box, float32."""
    obs = np.array([term.value(snapshot, scales) for term in OBSERVATIONS], dtype=np.float64)
    return np.clip(obs, low, high).astype(np.float32)


def observation_batch(snapshots, scales: Scales, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """`observation` of many envs at once: ``snapshots`` has the `Snapshot` fields as
    arrays over envs (vectors with the axis first, e.g. ``seat_vdv`` (4, n_envs)); returns
    (n_envs, 16) float32, each row what `observation` gives for that env."""
    obs = np.array(
        [np.broadcast_to(term.value(snapshots, scales), snapshots.time_s.shape) for term in OBSERVATIONS],
        dtype=np.float64,
    )
    return np.clip(obs.T, low, high).astype(np.float32)


RESET_OPTIONS = ("conditions",)  # what reset(options=...) reads, on both tiers and the vector envs


def check_reset_options(options, where: str) -> dict:
    """``reset(options=...)`` as a dict, refusing keys nothing reads (a misspelt key would
    otherwise change nothing, silently)."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"{where}: reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        hint = (
            " (time_cost_per_s is read by the preference-conditioned wrapper, "
            "hislo_env.envs.preference.PreferenceConditioned)"
            if "time_cost_per_s" in unknown
            else ""
        )
        raise ValueError(f"{where}: unknown reset option(s) {unknown}; known: {list(RESET_OPTIONS)}{hint}")
    return options
