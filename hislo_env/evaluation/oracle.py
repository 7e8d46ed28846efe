"""An upper bound for GentleDump: for each seed, the best open-loop pass schedule found by
CMA-ES (the ``cma`` package, Hansen's reference implementation: derivative-free, robust to
the noise-like roughness of an episode's return in its parameters, and needing no
gradient through the simulator), searched on the fast tier and verified on the full env.

It knows the seed, so it is an oracle, not a policy: it says how much return (seat VDV,
loading time, spillage at the env's prices) a schedule of this family *can* reach on each
episode. The family (`Schedule`) has four numbers per pass: the door height to lower to,
how far down (a fraction of the way from the top) the door waits before opening, and the
release rate at the start and at the end of the pass (a linear ramp over the pass's mass,
as ``feathered``). It contains impulse (height at the top, no wait, full rate), every
``constant`` with a full ramp and ``lower-then-release`` and ``feathered``, so on each seed
the oracle is at least as good as those on the tier it searched (up to the search's luck).

The normalised score of a policy on a seed is 100 (R - R_impulse) / (R_oracle - R_impulse):
0 is the dissertation's impulse dumping, 100 the oracle of that seed (`normalised_score`).

The search maximises the env's return by default; `vdv_within` makes it minimise the seat
VDV under a loading-time budget instead (the benchmark's bar: how much VDV *can* be saved
within +10 % of impulse's loading time on this seed?).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hislo_env.envs.contract import OBSERVATION_NAMES, ActionLimits

_HEIGHT = OBSERVATION_NAMES.index("dipper_height_m")
_FILL = OBSERVATION_NAMES.index("dipper_fill")
_PASS = OBSERVATION_NAMES.index("pass_fraction")
N_PER_PASS = 4  # height, descent before opening, start rate, end rate (all in [0, 1])


@dataclass
class Schedule:
    """An open-loop schedule: ``u`` holds N_PER_PASS numbers in [0, 1] per pass."""

    u: np.ndarray
    n_passes: int

    def __post_init__(self) -> None:
        self.u = np.clip(np.asarray(self.u, dtype=float).reshape(self.n_passes, N_PER_PASS), 0.0, 1.0)
        self._opened = [False] * self.n_passes

    def reset(self) -> None:
        self._opened = [False] * self.n_passes

    def describe(self, limits: ActionLimits) -> list[dict[str, float]]:
        out = []
        for h, d, a, b in self.u:
            height = limits.min_height_m + h * (limits.max_height_m - limits.min_height_m)
            out.append(
                {
                    "height_m": float(height),
                    "open_below_m": float(limits.max_height_m - d * (limits.max_height_m - height)),
                    "start_fraction": float(a),
                    "end_fraction": float(b),
                }
            )
        return out

    def act(self, obs: np.ndarray, limits: ActionLimits) -> np.ndarray:
        k = min(int(round(float(obs[_PASS]) * self.n_passes)), self.n_passes - 1)
        h, d, a, b = self.u[k]
        height = limits.min_height_m + h * (limits.max_height_m - limits.min_height_m)
        open_below = limits.max_height_m - d * (limits.max_height_m - height)
        fill = float(np.clip(obs[_FILL], 0.0, 1.0))
        if not self._opened[k] and (float(obs[_HEIGHT]) <= open_below + 0.05 or fill < 1.0):
            self._opened[k] = True
        rate = (a + (b - a) * (1.0 - fill)) * limits.max_rate_kg_per_s if self._opened[k] else 0.0
        return limits.action(rate, height)


def pass_u(
    limits: ActionLimits, height_m: float, descent: float, start_fraction: float, end_fraction: float
) -> np.ndarray:
    """One pass's `Schedule` numbers for a scripted policy: the door height ``height_m`` as its
    fraction of the door's range, the descent before opening (0 opens at the top, 1 at the
    height) and the release rate's fractions at the pass's start and end."""
    if not limits.min_height_m <= height_m <= limits.max_height_m:
        raise ValueError(
            f"height_m = {height_m!r} is outside the door's range "
            f"[{limits.min_height_m}, {limits.max_height_m}] m"
        )
    span = limits.max_height_m - limits.min_height_m
    return np.array([(height_m - limits.min_height_m) / span, descent, start_fraction, end_fraction])


def impulse_u(n_passes: int) -> np.ndarray:
    """The schedule of impulse dumping (top height, no wait, full rate)."""
    return np.tile([1.0, 0.0, 1.0, 1.0], n_passes)


def episode_return(row: dict) -> float:
    """The default objective: the env's return."""
    return float(row["return"])


def vdv_within(budget_fraction: float, impulse_time_s: float) -> Callable[[dict], float]:
    """An objective for the VDV bar: minus the seat VDV within ``(1 + budget_fraction) *
    impulse_time_s`` of loading time; beyond it, below every schedule within it (-100, a
    seat VDV no episode reaches) and falling with the excess time (10 per 1 %), so that the
    rank-based search first walks into the budget and then down in VDV. The best is the
    lowest-VDV schedule within the budget whenever one was found."""
    if not (0.0 <= budget_fraction < 10.0):
        raise ValueError(f"budget_fraction must be in [0, 10), got {budget_fraction!r}")
    if not (impulse_time_s > 0.0):
        raise ValueError(f"impulse_time_s must be positive, got {impulse_time_s!r}")
    limit = (1.0 + budget_fraction) * impulse_time_s

    def objective(row: dict) -> float:
        over = (float(row["loading_time_s"]) - limit) / impulse_time_s
        vdv = float(row["seat_vdv_total"])
        return -vdv if over <= 0.0 else -100.0 - 1000.0 * over - vdv

    return objective


def _strategy(dim: int, x0, sigma0: float, popsize: int, generations: int, rng_seed: int):
    """CMA-ES in the unit box of the schedule parameters, from ``x0`` (the centre by default)."""
    import cma

    x0 = np.full(dim, 0.5) if x0 is None else np.clip(np.asarray(x0, dtype=float), 0.0, 1.0)
    options = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": rng_seed + 1, "verbose": -9}
    options["maxiter"] = generations
    return cma.CMAEvolutionStrategy(x0, sigma0, options)


def search(
    seed: int,
    n_passes: int,
    generations: int = 25,
    popsize: int = 12,
    sigma0: float = 0.3,
    fast=None,
    config: dict | None = None,
    starts: list[np.ndarray] | None = None,
    rng_seed: int = 0,
    evaluate=None,
    x0: np.ndarray | None = None,
    objective: Callable[[dict], float] = episode_return,
) -> dict:
    """CMA-ES over the schedule of one seed's episode, on the fast tier (each generation's
    population in one batch) or with ``evaluate(actors, seeds) -> rows`` (e.g. the full
    env, `full_env_evaluator`), from ``x0`` (the centre of the box by default), maximising
    ``objective(row)`` (the return by default, `vdv_within` for the VDV bar). Returns the
    best parameters, its row and its objective value."""
    from hislo_env.evaluation.fidelity import run_actors_fast

    if evaluate is None:

        def evaluate(actors, seeds):
            return run_actors_fast(actors, seeds, fast, config)

    run_actors = evaluate
    es = _strategy(n_passes * N_PER_PASS, x0, sigma0, popsize, generations, rng_seed)
    # Start the population from the known scripted optima too (the search then cannot end
    # below them): impulse and any given starting schedules are evaluated first.
    best_u, best_row = None, None
    seeded = [impulse_u(n_passes)] + list(starts or [])
    rows = run_actors([Schedule(u, n_passes) for u in seeded], [seed] * len(seeded))
    best_value = -np.inf
    for u, row in zip(seeded, rows, strict=True):
        if (value := objective(row)) > best_value:
            best_u, best_row, best_value = np.asarray(u, dtype=float), row, value
    evaluations = len(seeded)
    while not es.stop():
        xs = es.ask()
        rows = run_actors([Schedule(x, n_passes) for x in xs], [seed] * len(xs))
        values = [objective(r) for r in rows]
        es.tell(xs, [-v for v in values])
        evaluations += len(xs)
        for x, row, v in zip(xs, rows, values, strict=True):
            if v > best_value:
                best_u, best_row, best_value = np.asarray(x, dtype=float), row, v
    return {
        "seed": int(seed),
        "u": best_u.tolist(),
        "fast": best_row,
        "objective": float(best_value),
        "evaluations": evaluations,
    }


def normalised_score(returns: np.ndarray, impulse: np.ndarray, oracle: np.ndarray) -> np.ndarray:
    """100 (R - R_impulse) / (R_oracle - R_impulse), per seed (arrays over seeds)."""
    returns, impulse, oracle = (np.asarray(v, dtype=float) for v in (returns, impulse, oracle))
    gap = oracle - impulse  # seeds where the oracle is no better than impulse get NaN
    return 100.0 * (returns - impulse) / np.where(gap > 0, gap, np.nan)


def search_across(
    seeds: list[int],
    n_passes: int,
    generations: int = 15,
    popsize: int = 10,
    sigma0: float = 0.3,
    fast=None,
    config: dict | None = None,
    starts: list[np.ndarray] | None = None,
    rng_seed: int = 0,
) -> dict:
    """CMA-ES over one schedule for all of ``seeds`` (the mean return on the fast tier):
    the best seed-independent schedule of the family, a policy (it knows no seed), to be
    checked on held-out seeds of the full env."""
    from hislo_env.evaluation.fidelity import run_actors_fast

    def mean_returns(us: list[np.ndarray]) -> list[float]:
        actors = [Schedule(u, n_passes) for u in us for _ in seeds]
        rows = run_actors_fast(actors, [s for _ in us for s in seeds], fast, config)
        r = np.array([row["return"] for row in rows]).reshape(len(us), len(seeds))
        return r.mean(axis=1).tolist()

    seeded = [impulse_u(n_passes)] + list(starts or [])
    values = mean_returns(seeded)
    best = int(np.argmax(values))
    best_u, best_value = np.asarray(seeded[best], dtype=float), values[best]
    es = _strategy(n_passes * N_PER_PASS, None, sigma0, popsize, generations, rng_seed)
    evaluations = len(seeded) * len(seeds)
    while not es.stop():
        xs = es.ask()
        vals = mean_returns(xs)
        es.tell(xs, [-v for v in vals])
        evaluations += len(xs) * len(seeds)
        k = int(np.argmax(vals))
        if vals[k] > best_value:
            best_u, best_value = np.asarray(xs[k], dtype=float), vals[k]
    return {"u": best_u.tolist(), "fast_mean_return": float(best_value), "episodes": evaluations}


def full_env_evaluator(env):
    """``evaluate`` for `search` on the full env: one episode per (actor, seed), in turn."""
    from hislo_env.evaluation.fidelity import summary_of

    def evaluate(actors, seeds):
        return [summary_of(env, actor, seed, "schedule") for actor, seed in zip(actors, seeds, strict=True)]

    return evaluate
