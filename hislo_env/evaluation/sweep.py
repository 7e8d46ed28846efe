"""Sweeps of scripted-policy parameters: parallel episodes, Pareto front of seat VDV vs
loading time, and the savings against the impulse baseline.

Every grid point is run on the same seeds (common random numbers), in parallel on the
local cores with one env per worker process (or as Ray Tune trials). The policies are
closed-loop on the pile and the dipper state, and the lumps are inserted at the door by
Python between physics steps, so `mujoco.rollout` (open-loop controls on a fixed model)
cannot run them.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from hislo_env.envs.contract import SEAT_TOTAL

# A default grid over every scripted family (47 points): heights are door heights above
# the body floor in m (within the default shovel's 1.8-6.31 m range), rates fractions of the
# maximum release rate.
DEFAULT_GRID: dict[str, dict[str, list[float]]] = {
    "impulse": {},
    "constant": {"rate_fraction": [0.1, 0.25, 0.5, 1.0], "height_m": [1.8, 3.0, 4.5, 6.25]},
    "lower-then-release": {"height_m": [1.8, 2.5, 3.5, 4.5], "rate_fraction": [0.25, 0.5, 1.0]},
    "feathered": {
        "height_m": [1.8, 3.0, 4.5],
        "start_fraction": [0.05, 0.15, 0.3],
        "end_fraction": [0.5, 1.0],
    },
}
QUICK_GRID: dict[str, dict[str, list[float]]] = {
    "impulse": {},
    "constant": {"rate_fraction": [0.25, 1.0], "height_m": [1.8, 6.25]},
    "lower-then-release": {"height_m": [1.8], "rate_fraction": [1.0]},
    "feathered": {"height_m": [1.8], "start_fraction": [0.1], "end_fraction": [1.0]},
}
CYCLE_ALLOWANCES = (0.05, 0.10, 0.20)


@dataclass(frozen=True)
class Point:
    policy: str
    params: dict[str, float] = field(default_factory=dict)

    @property
    def label(self) -> str:
        if not self.params:
            return self.policy
        return self.policy + "(" + ", ".join(f"{k}={v:g}" for k, v in self.params.items()) + ")"


def grid_points(grid: dict[str, dict[str, list[float]]]) -> list[Point]:
    points = []
    for policy, axes in grid.items():
        names = list(axes)
        for combo in itertools.product(*(axes[n] for n in names)):
            points.append(Point(policy, dict(zip(names, map(float, combo), strict=True))))
    return points


@dataclass
class Outcome:
    point: Point
    seed: int
    seat_vdv_total: float
    cycle_time_s: float
    over_truck_s: float
    total_reward: float
    spilled_kg: float
    bed_force_peak_n: float
    steps: int
    wall_s: float


_WORKER: dict[str, Any] = {}  # the env of a ProcessPool worker process (built once per worker)


def _init_worker(overrides: dict[str, Any]) -> None:
    from hislo_env.envs import make_gentle_dump

    _WORKER["env"] = make_gentle_dump(overrides)


def run_point(env: Any, point: Point, seed: int) -> Outcome:
    """One episode of ``point`` on ``seed``, played on ``env`` (reset by the episode)."""
    from hislo_env.agents import make_policy
    from hislo_env.evaluation.episode import run_episode

    ep = run_episode(env, make_policy(point.policy, **point.params), seed)
    info = ep.final_info
    peak = max(r["bed_force_peak_n"] for r in ep.step_records)
    return Outcome(
        point,
        seed,
        float(info["seat_vdv"][SEAT_TOTAL]),
        float(info["cycle_time_s"]),
        float(info["over_truck_s"]),
        ep.total_reward,
        float(info["mass_spilled_kg"]),
        peak,
        ep.steps,
        ep.wall_s,
    )


def _job(args: tuple[Point, int]) -> Outcome:
    return run_point(_WORKER["env"], *args)


def run_local(
    points: Sequence[Point],
    seeds: Sequence[int],
    overrides: dict[str, Any],
    workers: int,
    progress: Callable[[Outcome], None] | None = None,
) -> list[Outcome]:
    from hislo_env.envs import make_gentle_dump

    jobs = [(p, s) for p in points for s in seeds]
    out = []
    if workers <= 1:
        env = make_gentle_dump(overrides)
        try:
            for job in jobs:
                out.append(run_point(env, *job))
                if progress:
                    progress(out[-1])
        finally:
            env.close()
        return out
    with ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(overrides,)) as pool:
        for outcome in pool.map(_job, jobs):
            out.append(outcome)
            if progress:
                progress(outcome)
    return out


def run_ray(
    points: Sequence[Point], seeds: Sequence[int], overrides: dict[str, Any], address: str | None = None
) -> list[Outcome]:
    """The same episodes as Ray Tune trials (one trial per grid point, all seeds in it)."""
    import ray
    from ray import tune

    os.environ.setdefault("RAY_CHDIR_TO_TRIAL_DIR", "0")  # relative config paths stay valid in trials
    ray.init(address=address, ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)

    def trainable(config: dict[str, Any]) -> dict[str, Any]:
        from hislo_env.envs import make_gentle_dump

        point = Point(config["policy"], dict(config["params"]))
        env = make_gentle_dump(overrides)  # one model compile per trial, shared by its seeds
        try:
            results = [asdict(run_point(env, point, s)) for s in seeds]
        finally:
            env.close()
        for r in results:
            r.pop("point")
        return {"outcomes": results}

    space = {"point": tune.grid_search([{"policy": p.policy, "params": p.params} for p in points])}
    # No concurrency cap: Ray schedules one trial per free CPU of the whole cluster.
    tuner = tune.Tuner(lambda cfg: trainable(cfg["point"]), param_space=space)
    grid = tuner.fit()
    if grid.errors:
        raise RuntimeError(f"{len(grid.errors)} Ray Tune trial(s) failed; first error: {grid.errors[0]}")
    out = []
    for result in grid:
        cfg = result.config["point"]
        point = Point(cfg["policy"], dict(cfg["params"]))
        for r in result.metrics["outcomes"]:
            out.append(Outcome(point, **r))
    return out


@dataclass
class Summary:
    point: Point
    n: int
    seat_vdv_total: float
    seat_vdv_std: float
    cycle_time_s: float
    cycle_time_std: float
    total_reward: float
    spilled_kg: float
    bed_force_peak_n: float
    pareto: bool = False

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["point"] = {"policy": self.point.policy, "params": self.point.params, "label": self.point.label}
        return d


def summarise(outcomes: Iterable[Outcome]) -> list[Summary]:
    groups: dict[str, list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault(o.point.label, []).append(o)
    out = []
    for items in groups.values():
        vdv = np.array([o.seat_vdv_total for o in items])
        cyc = np.array([o.cycle_time_s for o in items])
        ddof = 1 if len(items) > 1 else 0  # sample standard deviation, as hislo-eval
        out.append(
            Summary(
                items[0].point,
                len(items),
                float(vdv.mean()),
                float(vdv.std(ddof=ddof)),
                float(cyc.mean()),
                float(cyc.std(ddof=ddof)),
                float(np.mean([o.total_reward for o in items])),
                float(np.mean([o.spilled_kg for o in items])),
                float(np.mean([o.bed_force_peak_n for o in items])),
            )
        )
    mark_pareto(out)
    return sorted(out, key=lambda s: s.cycle_time_s)


def mark_pareto(summaries: list[Summary]) -> None:
    """A point is on the front when no other point has both lower (or equal) mean seat
    VDV and lower (or equal) mean loading time, one of them strictly."""
    for s in summaries:
        s.pareto = not any(
            (o.seat_vdv_total <= s.seat_vdv_total and o.cycle_time_s <= s.cycle_time_s)
            and (o.seat_vdv_total < s.seat_vdv_total or o.cycle_time_s < s.cycle_time_s)
            for o in summaries
        )


def savings(
    summaries: Sequence[Summary], allowances: Sequence[float] = CYCLE_ALLOWANCES, reference: str = "impulse"
) -> list[dict]:
    """For each allowance: the lowest-VDV point whose loading time is at most
    (1 + allowance) x the reference's, and its VDV saving against the reference."""
    ref = next((s for s in summaries if s.point.label == reference), None)
    if ref is None:
        raise ValueError(f"the sweep has no {reference!r} point to compare with")
    rows = []
    for a in allowances:
        budget = (1.0 + a) * ref.cycle_time_s
        feasible = [s for s in summaries if s.cycle_time_s <= budget]
        best = min(feasible, key=lambda s: s.seat_vdv_total)
        rows.append(
            {
                "allowance": a,
                "cycle_budget_s": budget,
                "best": best.point.label,
                "best_params": best.point.params,
                "best_policy": best.point.policy,
                "seat_vdv_total": best.seat_vdv_total,
                "cycle_time_s": best.cycle_time_s,
                "vdv_saving_fraction": 1.0 - best.seat_vdv_total / ref.seat_vdv_total,
            }
        )
    return rows


def best_by_reward(summaries: Sequence[Summary], policy: str | None = None) -> Summary:
    pool = [s for s in summaries if policy is None or s.point.policy == policy]
    if not pool:
        raise ValueError(f"the sweep has no {policy!r} point")
    return max(pool, key=lambda s: s.total_reward)


def short_label(point: Point) -> str:
    """A compact label for plots: C(rate, height), LTR(height, rate), F(height, start->end)."""
    p = point.params
    if point.policy == "constant":
        return f"C r={p['rate_fraction']:g} h={p['height_m']:g}"
    if point.policy == "lower-then-release":
        return f"LTR h={p['height_m']:g} r={p.get('rate_fraction', 1.0):g}"
    if point.policy == "feathered":
        return f"F h={p['height_m']:g} {p['start_fraction']:g}->{p['end_fraction']:g}"
    return point.label


def plot_front(summaries: Sequence[Summary], out: str, title: str = "Scripted dumping policies") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    families = sorted({s.point.policy for s in summaries})
    markers = dict(zip(families, "o^sDvP", strict=False))
    ref = next((s for s in summaries if s.point.label == "impulse"), None)
    for k, fam in enumerate(families):
        pts = [s for s in summaries if s.point.policy == fam]
        ax.errorbar(
            [s.cycle_time_s for s in pts],
            [s.seat_vdv_total for s in pts],
            yerr=[s.seat_vdv_std for s in pts],
            fmt=markers[fam],
            color=f"C{k}",
            ms=6,
            alpha=0.8,
            capsize=2,
            ls="none",
            label=fam,
        )
    front = sorted((s for s in summaries if s.pareto), key=lambda s: s.cycle_time_s)
    ax.step(
        [s.cycle_time_s for s in front],
        [s.seat_vdv_total for s in front],
        where="post",
        color="k",
        lw=1.5,
        label="Pareto front",
    )
    seen = set()
    for k, s in enumerate(front):
        key = (round(s.cycle_time_s, 1), round(s.seat_vdv_total, 2))
        if key in seen:  # policies that behave identically (e.g. heights the door never reaches)
            continue
        seen.add(key)
        ax.annotate(
            short_label(s.point),
            (s.cycle_time_s, s.seat_vdv_total),
            fontsize=7,
            xytext=(6, 8 if k % 2 else -12),
            textcoords="offset points",
            arrowprops={"arrowstyle": "-", "color": "0.5", "lw": 0.5},
        )
    if ref is not None:
        for a in CYCLE_ALLOWANCES:
            ax.axvline((1 + a) * ref.cycle_time_s, color="0.6", ls=":", lw=1)
            ax.text(
                (1 + a) * ref.cycle_time_s,
                ax.get_ylim()[1],
                f"+{a:.0%}",
                fontsize=7,
                va="top",
                ha="right",
                color="0.4",
            )
    ax.set_xlabel("loading time (first arrival to last pass out of the dipper), s")
    fig.text(
        0.01,
        0.005,
        "C = constant(rate fraction, height m); LTR = lower-then-release(height, rate); "
        "F = feathered(height, start -> end rate fraction)",
        fontsize=7,
        color="0.35",
    )
    ax.set_ylabel("seat VDV total, health k factors, m/s$^{1.75}$")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    fig.savefig(out, dpi=130)
    plt.close(fig)


def parse_grid(policy: str, specs: Sequence[str]) -> dict[str, dict[str, list[float]]]:
    """``--grid rate_fraction=0.1,0.5`` pairs for one policy."""
    axes: dict[str, list[float]] = {}
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or not key:
            raise ValueError(f"--grid expects NAME=V1,V2,..., got {spec!r}")
        try:
            axes[key] = [float(v) for v in values.split(",") if v.strip()]
        except ValueError:
            raise ValueError(f"--grid {key}: {values!r} is not a list of numbers") from None
        if not axes[key]:
            raise ValueError(f"--grid {key}: no values")
    return {policy: axes}
