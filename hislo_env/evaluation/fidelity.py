"""The two tiers side by side: the same policies on the same seeds of the full env
(``hislo/GentleDump-v2``) and the fast tier (``hislo/GentleDumpFast-v2``).

`POLICY_SET` is the fixed set of the issue that introduced the fast tier: impulse, three
constant settings, two lower-then-release, two feathered and random actions. `summary`
reduces an episode to the quantities the tiers are compared on (and the fit of the fast
tier's parameters, `hislo_env.cli.fit_fast`, minimises their differences on its own
seeds): seat VDV (total with the health factors, and z), seat a_w z, the largest bed
force, loading time, spillage and the return. Rows are plain dicts, so runs are kept as
JSON lines and compared or re-fitted without re-running the full env.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable

import gymnasium as gym
import mujoco
import numpy as np

from hislo_env.agents.specs import actor_from_spec
from hislo_env.evaluation.rollout import RandomActor, Step, rollout

# (label, policy spec): scripted specs as on hislo-eval's command line; "random" is
# uniformly random actions seeded with the episode's seed.
POLICY_SET: tuple[tuple[str, str], ...] = (
    ("impulse", "impulse"),
    ("constant 100 %, 3.0 m", "constant:rate_fraction=1.0,height_m=3.0"),
    ("constant 50 %, 4.5 m", "constant:rate_fraction=0.5,height_m=4.5"),
    ("constant 20 %, 1.8 m", "constant:rate_fraction=0.2,height_m=1.8"),
    ("lower-then-release 3.5 m, 100 %", "lower-then-release:height_m=3.5,rate_fraction=1.0"),
    ("lower-then-release 2.0 m, 50 %", "lower-then-release:height_m=2.0,rate_fraction=0.5"),
    ("feathered 2.0 m, 10-100 %", "feathered:height_m=2.0,start_fraction=0.1,end_fraction=1.0"),
    ("feathered 3.0 m, 20-80 %", "feathered:height_m=3.0,start_fraction=0.2,end_fraction=0.8"),
    ("random", "random"),
)

# The compared quantities, their tolerance in the acceptance (mean absolute
# relative error over the held-out episodes) and a unit for the tables.
METRICS: dict[str, tuple[float | None, str]] = {
    "seat_vdv_total": (0.10, "m/s^1.75"),
    "seat_aw_z_mps2": (0.10, "m/s^2"),
    "bed_force_peak_n": (0.20, "N"),
    "seat_vdv_z": (None, "m/s^1.75"),
    "loading_time_s": (None, "s"),
    "spilled_kg": (None, "kg"),
    "return": (None, ""),
}


def actor_for(spec: str, seed: int):
    return RandomActor(seed) if spec == "random" else actor_from_spec(spec)


def row(
    policy: str,
    seed: int,
    steps: int,
    terminated: bool,
    final_info: dict,
    peak_n: float,
    total_reward: float,
    wall_s: float,
) -> dict:
    """One episode reduced to `METRICS` (from its last info, largest bed force and return)."""
    return {
        "policy": policy,
        "seed": int(seed),
        "steps": int(steps),
        "terminated": bool(terminated),
        "seat_vdv_total": float(final_info["seat_vdv"][3]),
        "seat_vdv_z": float(final_info["seat_vdv"][2]),
        "seat_aw_z_mps2": float(final_info["seat_aw_mps2"][2]),
        "bed_force_peak_n": float(peak_n),
        "loading_time_s": float(final_info["cycle_time_s"]),
        "spilled_kg": float(final_info["mass_spilled_kg"]),
        "return": float(total_reward),
        "wall_s": float(wall_s),
        "mujoco": mujoco.__version__,  # the physics is the version's (pyproject.toml)
    }


def summary(env: gym.Env, spec: str, seed: int) -> dict:
    """Play one episode of ``spec`` from ``reset(seed)`` and reduce it to `METRICS`."""
    return summary_of(env, actor_for(spec, seed), seed, spec)


def summary_of(env: gym.Env, actor, seed: int, policy: str) -> dict:
    """`summary` of any actor (labelled ``policy``)."""
    peak = [0.0]

    def on_step(step: Step) -> None:
        peak[0] = max(peak[0], float(step.next_info["bed_force_peak_n"]))

    r = rollout(env, actor, seed, on_step=on_step)
    return row(policy, seed, r.steps, r.terminated, r.final_info, peak[0], r.total_reward, r.wall_s)


def run(
    env: gym.Env, specs: Iterable[str], seeds: Iterable[int], progress: bool = True, desc: str = ""
) -> list[dict]:
    """`summary` rows of every (policy, seed)."""
    from tqdm import tqdm

    jobs = [(s, int(k)) for s in specs for k in seeds]
    return [
        summary(env, spec, seed)
        for spec, seed in tqdm(
            jobs, desc=desc or "episodes", unit="episode", disable=not progress, file=sys.stderr
        )
    ]


def compare(full: list[dict], fast: list[dict]) -> dict:
    """Per-metric errors of the fast tier against the full env on the rows both have
    (matched by policy and seed), and the ranking of the policies by mean seat VDV."""
    from scipy.stats import spearmanr

    key = {(r["policy"], r["seed"]): r for r in fast}
    pairs = [(a, key[(a["policy"], a["seed"])]) for a in full if (a["policy"], a["seed"]) in key]
    if not pairs:
        raise ValueError("no (policy, seed) in both runs")
    out: dict = {"n_episodes": len(pairs), "metrics": {}}
    for name, (tol, unit) in METRICS.items():
        ref = np.array([a[name] for a, _ in pairs])
        val = np.array([b[name] for _, b in pairs])
        scale = np.where(np.abs(ref) > 0, np.abs(ref), np.nan)
        rel = (val - ref) / scale
        out["metrics"][name] = {
            "unit": unit,
            "tolerance": tol,
            "mean_abs_rel_error": float(np.nanmean(np.abs(rel))),
            "mean_rel_error": float(np.nanmean(rel)),
            "full_mean": float(ref.mean()),
            "fast_mean": float(val.mean()),
            "met": None if tol is None else bool(np.nanmean(np.abs(rel)) <= tol),
        }
    policies = sorted({a["policy"] for a, _ in pairs})
    per_policy = {}
    for p in policies:
        sel = [(a, b) for a, b in pairs if a["policy"] == p]
        per_policy[p] = {
            name: {
                "full": float(np.mean([a[name] for a, _ in sel])),
                "fast": float(np.mean([b[name] for _, b in sel])),
            }
            for name in METRICS
        }
        per_policy[p]["n"] = len(sel)
    # Episode by episode the tiers share a seed but not a sequence of lumps (the full env
    # draws door places between lump sizes, and retries), so per-episode errors contain both
    # tiers' seed-to-seed scatter: for independent normal scatter of relative std s1, s2 the
    # expected |difference| is sqrt(2 / pi) sqrt(s1^2 + s2^2): the floor of a model with the
    # fast tier's own scatter. One with less has a lower floor (bench/fidelity_floor.py
    # measures what any model can reach, the full env replayed with imperceptible changes among them).
    # The errors of the policies' means over the seeds are the model's own.
    for name in METRICS:
        m = out["metrics"][name]
        cv = {}
        for tier, idx in (("full", 0), ("fast", 1)):
            cvs = []
            for p in policies:
                v = np.array([pair[idx][name] for pair in pairs if pair[0]["policy"] == p])
                if v.size > 1 and abs(v.mean()) > 0:
                    cvs.append(v.std(ddof=1) / abs(v.mean()))
            cv[tier] = float(np.mean(cvs)) if cvs else float("nan")
        m["seed_cv_full"], m["seed_cv_fast"] = cv["full"], cv["fast"]
        m["scatter_floor"] = float(np.sqrt(2 / np.pi) * np.hypot(cv["full"], cv["fast"]))
        errs = [
            abs(per_policy[p][name]["fast"] / per_policy[p][name]["full"] - 1)
            for p in policies
            if per_policy[p][name]["full"] != 0
        ]
        m["policy_mean_abs_rel_error"] = float(np.mean(errs)) if errs else float("nan")
        m["policy_mean_met"] = None if m["tolerance"] is None else bool(np.mean(errs) <= m["tolerance"])
    full_vdv = [per_policy[p]["seat_vdv_total"]["full"] for p in policies]
    fast_vdv = [per_policy[p]["seat_vdv_total"]["fast"] for p in policies]
    rho = float(spearmanr(full_vdv, fast_vdv).statistic) if len(policies) > 2 else float("nan")
    out["per_policy"] = per_policy
    out["spearman_seat_vdv"] = rho
    out["ranking_met"] = bool(rho >= 0.9)
    return out


def run_fast_batch(
    specs: Iterable[str], seeds: Iterable[int], fast=None, config: dict | None = None
) -> list[dict]:
    """`summary` rows of every (policy, seed) on the fast tier, all episodes in one batch
    (`hislo_env.envs.gentle_dump_fast.FastBatch`): each env plays the episode a single
    GentleDumpFast env reset with its seed plays."""
    jobs = [(s, int(k)) for s in specs for k in seeds]
    return run_actors_fast(
        [actor_for(spec, seed) for spec, seed in jobs],
        [k for _, k in jobs],
        fast,
        config,
        [s for s, _ in jobs],
    )


def run_actors_fast(
    actors: list, seeds: list[int], fast=None, config: dict | None = None, labels: list[str] | None = None
) -> list[dict]:
    """One fast-tier episode per (actor, seed), all in one batch; `row`s (policy ``labels``)."""
    from hislo_env.envs.gentle_dump_fast import FastBatch

    jobs = [(label, int(k)) for label, k in zip(labels or ["actor"] * len(seeds), seeds, strict=True)]
    batch = FastBatch(len(jobs), config, fast)
    limits = batch.action_limits
    for a in actors:
        if hasattr(a, "check_limits"):
            a.check_limits(limits)
        if hasattr(a, "reset"):
            a.reset()
    idx = np.arange(len(jobs))
    obs, _ = batch.reset(idx, [seed for _, seed in jobs])
    total = np.zeros(len(jobs))
    peak = np.zeros(len(jobs))
    steps = np.zeros(len(jobs), dtype=int)
    final: dict[int, dict] = {}
    live = np.ones(len(jobs), dtype=bool)
    terminated = np.zeros(len(jobs), dtype=bool)
    while live.any():
        go = np.flatnonzero(live)
        actions = np.array([actors[k].act(obs[k], limits) for k in go])
        o, r, te, tr, info = batch.step(go, actions)
        obs[go] = o
        total[go] += r
        steps[go] += 1
        peak[go] = np.maximum(peak[go], info["bed_force_peak_n"])
        ended = te | tr
        for j in np.flatnonzero(ended):
            k = int(go[j])
            final[k] = {
                key: info[key][j] for key in ("seat_vdv", "seat_aw_mps2", "cycle_time_s", "mass_spilled_kg")
            }
            terminated[k] = bool(te[j])
        live[go[ended]] = False
    return [
        row(spec, seed, steps[k], terminated[k], final[k], peak[k], total[k], float("nan"))
        for k, (spec, seed) in enumerate(jobs)
    ]


def format_comparison(cmp: dict) -> str:
    """The comparison as a plain-text table (per metric, then per policy)."""
    lines = [f"fast tier vs full env, {cmp['n_episodes']} episodes (same policies and seeds)", ""]
    lines.append(
        f"{'metric':18s} {'full mean':>11s} {'fast mean':>11s} {'|err| ep.':>9s} {'floor':>6s} "
        f"{'|err| pol.':>10s} {'bias':>7s}  goal (per episode / per policy mean)"
    )
    for name, m in cmp["metrics"].items():
        goal = ""
        if m["tolerance"] is not None:
            goal = (
                f"<= {m['tolerance'] * 100:.0f} %: {'met' if m['met'] else 'NOT met'} / "
                f"{'met' if m['policy_mean_met'] else 'NOT met'}"
            )
        lines.append(
            f"{name:18s} {m['full_mean']:11.4g} {m['fast_mean']:11.4g} {m['mean_abs_rel_error'] * 100:8.1f}% "
            f"{m['scatter_floor'] * 100:5.1f}% {m['policy_mean_abs_rel_error'] * 100:9.1f}% "
            f"{m['mean_rel_error'] * 100:6.1f}%  {goal}"
        )
    lines.append(
        "|err| ep.: episode by episode (same seed); floor: what the two tiers' own seed-to-seed "
        "scatter alone gives; |err| pol.: of the policies' means over the seeds"
    )
    rho = cmp["spearman_seat_vdv"]
    lines.append(
        f"ranking of the policies by mean seat VDV: Spearman {rho:.3f} "
        f"(goal >= 0.9: {'met' if cmp['ranking_met'] else 'NOT met'})"
    )
    lines.append("")
    lines.append(
        f"{'policy':62s} {'VDV full':>8s} {'fast':>6s} {'awz full':>8s} {'fast':>6s} "
        f"{'peak MN':>7s} {'fast':>6s} {'T full':>6s} {'fast':>6s}"
    )
    for p, v in sorted(cmp["per_policy"].items(), key=lambda kv: kv[1]["seat_vdv_total"]["full"]):
        lines.append(
            f"{p[:62]:62s} {v['seat_vdv_total']['full']:8.3f} {v['seat_vdv_total']['fast']:6.3f} "
            f"{v['seat_aw_z_mps2']['full']:8.3f} {v['seat_aw_z_mps2']['fast']:6.3f} "
            f"{v['bed_force_peak_n']['full'] / 1e6:7.2f} {v['bed_force_peak_n']['fast'] / 1e6:6.2f} "
            f"{v['loading_time_s']['full']:6.1f} {v['loading_time_s']['fast']:6.1f}"
        )
    if "fast_wall_s" in cmp:
        lines.append(
            f"\nwall time: full env {cmp['full_wall_s']:.0f} s, "
            f"fast tier {cmp['fast_wall_s']:.1f} s (one core)"
        )
    return "\n".join(lines)


def plot(cmp: dict, full: list[dict], fast: list[dict], path) -> None:
    """Both tiers side by side: per-episode scatter of seat VDV, a_w z and peak force, and
    the policies' mean seat VDV on each tier."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = {(r["policy"], r["seed"]): r for r in fast}
    pairs = [(a, key[(a["policy"], a["seed"])]) for a in full if (a["policy"], a["seed"]) in key]
    labels = {spec: label for label, spec in POLICY_SET}
    policies = sorted(
        {a["policy"] for a, _ in pairs}, key=lambda p: cmp["per_policy"][p]["seat_vdv_total"]["full"]
    )
    colors = {p: plt.cm.tab10(i % 10) for i, p in enumerate(policies)}
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.8))
    for ax, (name, title, scale) in zip(
        axes[:3],
        (
            ("seat_vdv_total", "seat VDV total (m/s$^{1.75}$)", 1.0),
            ("seat_aw_z_mps2", "seat $a_w$ z (m/s$^2$)", 1.0),
            ("bed_force_peak_n", "peak bed force (MN)", 1e-6),
        ),
        strict=True,
    ):
        for p in policies:
            xs = [a[name] * scale for a, _ in pairs if a["policy"] == p]
            ys = [b[name] * scale for a, b in pairs if a["policy"] == p]
            ax.scatter(xs, ys, s=14, color=colors[p], label=labels.get(p, p))
        lo = min(min(a[name], b[name]) for a, b in pairs) * scale * 0.9
        hi = max(max(a[name], b[name]) for a, b in pairs) * scale * 1.1
        tol = cmp["metrics"][name]["tolerance"]
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
        if tol:
            ax.fill_between(
                [lo, hi], [lo * (1 - tol), hi * (1 - tol)], [lo * (1 + tol), hi * (1 + tol)], color="0.9"
            )
        m = cmp["metrics"][name]
        ax.set_title(
            f"{title}\nmean |error| {m['mean_abs_rel_error'] * 100:.1f} %, "
            f"bias {m['mean_rel_error'] * 100:+.1f} %"
        )
        ax.set_xlabel("full env (MuJoCo, contacts)")
        ax.set_ylabel("fast tier (linear truck, impulses)")
    ax = axes[3]
    y = np.arange(len(policies))
    ax.barh(
        y - 0.2, [cmp["per_policy"][p]["seat_vdv_total"]["full"] for p in policies], 0.4, label="full env"
    )
    ax.barh(
        y + 0.2, [cmp["per_policy"][p]["seat_vdv_total"]["fast"] for p in policies], 0.4, label="fast tier"
    )
    ax.set_yticks(y, [labels.get(p, p) for p in policies], fontsize=7)
    ax.set_xlabel("mean seat VDV total (m/s$^{1.75}$)")
    ax.set_title(f"policies ranked: Spearman {cmp['spearman_seat_vdv']:.2f}")
    ax.legend(fontsize=8)
    axes[0].legend(fontsize=6, loc="upper left")
    fig.suptitle(
        f"GentleDumpFast-v2 against GentleDump-v2: {cmp['n_episodes']} episodes, same policies and seeds"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
