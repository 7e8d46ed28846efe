"""How much of the oracle's lead survives a change of its schedule too small to matter?

The oracle (``hislo-oracle``, docs/results/oracle_v2_rows.jsonl) picked, for each held-out
seed, the best of ~170 evaluated schedules by that seed's full-env return. An episode is a
deterministic function of its seed and actions, but where the lumps bounce is chaotic in
them: a schedule tuned to one seed can be tuned to its bounces (which lumps stay in the
body), and the best of many chaotic draws is biased upward (the winner's curse). Both are
knowledge no policy has. This bench separates them from what the schedule does on
purpose: each policy's schedule is played on its seed unchanged and ``--perturbations``
times with every one of its numbers moved by a Gaussian of ``--sigma`` (in the schedule's
[0, 1] units, reflected at the bounds; 0.002 is 9 mm of door height, 0.2 % of the release
rate and of the descent before opening: below what a shovel operator, or the dipper's
hoist, can hold).

Policies, on the same seeds and with the same perturbation draws per seed:
- the oracle's own schedule of each seed;
- ``constant 100 %, 3 m`` (the best seed-blind schedule found: bench/oracle_transfer.py,
  bench/seed_blind_search.py);
- impulse (the score's 0).

What it reports: per policy the unperturbed and the perturbed mean returns; the oracle's
lead over constant before and after the perturbation (paired by seed, with its standard
error); the within-seed scatter of a return under imperceptible changes (the pooled
standard deviation of the perturbed returns); and the seat VDV and loading time likewise.
With ``--agent MODEL`` a trained model is played too, its two action outputs moved by a
fixed offset of the same size per episode, and compared with constant and the oracle.
The JSON also holds scores of the means against the perturbed means as 0 and 100
(``perturbed_anchors``), but the text does not quote them: the perturbed gap between
the oracle and impulse is 0.27 on average with a per-seed scatter as large, so such a
score turns on which seeds happen to have a gap. The paired differences are the robust
figures. The shipped score (`hislo_env.evaluation.scores`) is not changed by this bench.

Each episode is appended to ``--rows`` as it finishes; the same command continues with the
episodes not yet there.

    python bench/oracle_chaos.py --rows docs/results/oracle_chaos_rows.jsonl \\
        --json docs/results/oracle_chaos.json --txt docs/results/oracle_chaos.txt \\
        --figure docs/figures/oracle_chaos.png
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import seed_blind_search as sbs  # noqa: E402
from oracle_transfer import _score_of_means  # noqa: E402
from seed_blind_recheck import paired  # noqa: E402

POLICIES = ("oracle", sbs.CONSTANT_LABEL, "impulse")
AGENT = "agent"  # --agent: a trained model, its two action outputs offset per episode
_AGENT: dict = {}  # the agent of a pool worker process


class OffsetActor:
    """A policy whose actions are moved by a fixed ``offset`` in [0, 1] units of each action
    (reflected at the bounds, as `perturb`): the agent's counterpart of a perturbed schedule."""

    def __init__(self, policy, offset: np.ndarray):
        self.policy, self.offset = policy, np.asarray(offset, dtype=float)

    def reset(self) -> None:
        self.policy.reset()

    def act(self, obs, limits) -> np.ndarray:
        a = np.asarray(self.policy.act(obs, limits), dtype=float)
        if not self.offset.any():
            return a.astype(np.float32)
        return (2.0 * _reflect(0.5 * (a + 1.0) + self.offset) - 1.0).astype(np.float32)


def _reflect(v: np.ndarray) -> np.ndarray:
    """``v`` reflected into [0, 1] at its bounds (for moves smaller than the interval)."""
    v = np.where(v > 1.0, 2.0 - v, v)
    return np.where(v < 0.0, -v, v)


def perturb(u: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """``u`` plus a Gaussian of ``sigma`` per entry, reflected into [0, 1] (an entry at a
    bound moves inward by the draw's magnitude, so every entry moves)."""
    if not 0.0 < sigma < 0.5:
        raise ValueError(f"sigma must be in (0, 0.5) schedule units, got {sigma!r}")
    return _reflect(np.asarray(u, dtype=float) + sigma * rng.standard_normal(np.shape(u)))


def draw_rng(seed: int, k: int, policy_index: int) -> np.random.Generator:
    """The perturbation draw of episode (seed, k) for a policy: fixed by them, so a resumed
    or repeated run plays the same schedules."""
    return np.random.default_rng([seed, k, policy_index])


def jobs_of(
    schedules: dict[str, dict[int, np.ndarray]],
    seeds: list[int],
    k_max: int,
    sigma: float,
    agent: bool = False,
):
    """(policy, seed, k, u) of every episode: k = 0 unperturbed, 1..k_max perturbed; for the
    agent, u is the offset of its two actions (zero for k = 0)."""
    out = []
    for seed in seeds:
        for p_index, policy in enumerate(POLICIES):
            base = schedules[policy][seed]
            for k in range(k_max + 1):
                u = base if k == 0 else perturb(base, sigma, draw_rng(seed, k, p_index))
                out.append((policy, seed, k, u))
        if agent:
            for k in range(k_max + 1):
                rng = draw_rng(seed, k, len(POLICIES))
                out.append((AGENT, seed, k, np.zeros(2) if k == 0 else sigma * rng.standard_normal(2)))
    return out


def _init_worker(agent_path: str | None) -> None:
    sbs._init_worker()
    if agent_path:
        from hislo_env.agents.learned import LearnedPolicy

        _AGENT["policy"] = LearnedPolicy.load(agent_path)


def _episode(job):
    policy, seed, k, u, n_passes = job
    if policy == AGENT:
        from hislo_env.evaluation.fidelity import summary_of

        r = summary_of(sbs._ENV["env"], OffsetActor(_AGENT["policy"], u), seed, AGENT)
        r = {key: r[key] for key in sbs.KEEP}
    else:
        r = sbs._episode((list(map(float, u)), n_passes, seed))
    return {"policy": policy, "seed": seed, "k": k, "u": list(map(float, u)), **r}


def analyse(rows: list[dict], seeds: list[int], k_max: int, agent: bool = False) -> dict:
    """The figures of the episodes ``rows`` (see the module docstring)."""
    policies = (*POLICIES, AGENT) if agent else POLICIES
    col = {s: i for i, s in enumerate(seeds)}
    M = {
        key: {p: np.full((len(seeds), k_max + 1), np.nan) for p in policies}
        for key in ("return", "spilled_kg", "seat_vdv_total", "loading_time_s")
    }
    for r in rows:
        if r["seed"] in col and r["k"] <= k_max and r["policy"] in policies:
            for key, table in M.items():
                table[r["policy"]][col[r["seed"]], r["k"]] = r[key]
    R, S = M["return"], M["spilled_kg"]
    if any(np.isnan(v).any() for v in R.values()):
        raise ValueError("not every episode has been run")
    unpert = {p: R[p][:, 0] for p in policies}
    pert = {p: R[p][:, 1:].mean(axis=1) for p in policies}
    out: dict = {"policies": {}}
    for p in policies:
        resid = R[p][:, 1:] - R[p][:, 1:].mean(axis=1, keepdims=True)
        out["policies"][p] = {
            "mean_return_unperturbed": float(unpert[p].mean()),
            "mean_return_perturbed": float(pert[p].mean()),
            "change_se": float((pert[p] - unpert[p]).std(ddof=1) / np.sqrt(len(seeds))),
            "within_seed_std": float(np.sqrt((resid**2).sum() / (resid.size - len(seeds)))),
            "mean_spilled_kg_unperturbed": float(S[p][:, 0].mean()),
            "mean_spilled_kg_perturbed": float(S[p][:, 1:].mean()),
            "returns": R[p].tolist(),
            "spilled_kg": S[p].tolist(),
            "episodes_changed_by_perturbation": int((R[p][:, 1:] != R[p][:, :1]).sum()),
        }
        for key in ("seat_vdv_total", "loading_time_s"):
            A = M[key][p]
            res = A[:, 1:] - A[:, 1:].mean(axis=1, keepdims=True)
            out["policies"][p][key] = {
                "unperturbed": float(A[:, 0].mean()),
                "perturbed": float(A[:, 1:].mean()),
                "within_seed_std": float(np.sqrt((res**2).sum() / (res.size - len(seeds)))),
                "values": A.tolist(),
            }
    c = sbs.CONSTANT_LABEL

    def lead(a, b):
        mean, se = paired(a, b)
        return {"mean": mean, "se": se}

    out["oracle_lead_over_constant"] = {
        "unperturbed": lead(unpert["oracle"], unpert[c]),
        "perturbed": lead(pert["oracle"], pert[c]),
    }
    if agent:
        out["agent_lead_over_constant"] = {
            "unperturbed": lead(unpert[AGENT], unpert[c]),
            "perturbed": lead(pert[AGENT], pert[c]),
        }
        out["agent_lead_over_oracle"] = {
            "unperturbed": lead(unpert[AGENT], unpert["oracle"]),
            "perturbed": lead(pert[AGENT], pert["oracle"]),
        }
        out["agent_score_of_means"] = {
            "unperturbed_anchors": _score_of_means(unpert[AGENT], unpert["impulse"], unpert["oracle"]),
            "perturbed_anchors": _score_of_means(pert[AGENT], pert["impulse"], pert["oracle"]),
        }
    out["oracle_gain_over_impulse"] = {
        "unperturbed": lead(unpert["oracle"], unpert["impulse"]),
        "perturbed": lead(pert["oracle"], pert["impulse"]),
    }
    out["constant_score_of_means"] = {
        "unperturbed_anchors": _score_of_means(unpert[c], unpert["impulse"], unpert["oracle"]),
        "perturbed_anchors": _score_of_means(pert[c], pert["impulse"], pert["oracle"]),
    }
    out["oracle_share_kept"] = float(
        (pert["oracle"] - pert["impulse"]).mean() / (unpert["oracle"] - unpert["impulse"]).mean()
    )
    return out


def table(res: dict, seeds: list[int], k_max: int, sigma: float, span_m: float) -> str:
    c = sbs.CONSTANT_LABEL
    lines = [
        f"The oracle's schedules under imperceptible changes: full env, seeds {seeds[0]}-{seeds[-1]}, "
        f"{k_max} perturbations per policy and seed (sigma {sigma:g} of the schedule's units: "
        f"{1000 * sigma * span_m:.0f} mm of door height, {100 * sigma:.1f} % of the rate), this machine.",
        "",
        f"{'policy':22s} {'return, as found':>16s} {'perturbed':>10s} {'change':>16s} "
        f"{'scatter in a seed':>17s} {'spill t':>13s}",
    ]
    for p in res["policies"]:
        q = res["policies"][p]
        ch = q["mean_return_perturbed"] - q["mean_return_unperturbed"]
        lines.append(
            f"{p:22s} {q['mean_return_unperturbed']:16.3f} {q['mean_return_perturbed']:10.3f} "
            f"{ch:+9.3f} ± {q['change_se']:.3f} {q['within_seed_std']:17.3f} "
            f"{q['mean_spilled_kg_unperturbed'] / 1e3:5.2f} -> {q['mean_spilled_kg_perturbed'] / 1e3:4.2f}"
        )
    lines += [
        "",
        f"{'policy':22s} {'seat VDV, as found':>18s} {'perturbed':>10s} {'scatter':>8s} "
        f"{'loading s, as found':>20s} {'perturbed':>10s} {'scatter':>8s}",
    ]
    for p in res["policies"]:
        v, t = res["policies"][p]["seat_vdv_total"], res["policies"][p]["loading_time_s"]
        lines.append(
            f"{p:22s} {v['unperturbed']:18.3f} {v['perturbed']:10.3f} {v['within_seed_std']:8.3f} "
            f"{t['unperturbed']:20.2f} {t['perturbed']:10.2f} {t['within_seed_std']:8.2f}"
        )
    lo, gi = res["oracle_lead_over_constant"], res["oracle_gain_over_impulse"]
    lines += [
        "",
        f"oracle's lead over {c}: {lo['unperturbed']['mean']:+.3f} ± {lo['unperturbed']['se']:.3f} as found, "
        f"{lo['perturbed']['mean']:+.3f} ± {lo['perturbed']['se']:.3f} perturbed (paired by seed)",
    ]
    if "agent_lead_over_constant" in res:
        la = res["agent_lead_over_constant"]
        lines.append(
            f"agent's lead over {c}: {la['unperturbed']['mean']:+.3f} ± {la['unperturbed']['se']:.3f} "
            f"as found, {la['perturbed']['mean']:+.3f} ± {la['perturbed']['se']:.3f} with its actions "
            "offset (paired by seed)"
        )
        lo2, sc = res["agent_lead_over_oracle"], res["agent_score_of_means"]
        lines.append(
            f"agent's lead over the oracle: {lo2['unperturbed']['mean']:+.3f} ± "
            f"{lo2['unperturbed']['se']:.3f} as found, {lo2['perturbed']['mean']:+.3f} ± "
            f"{lo2['perturbed']['se']:.3f} both perturbed; agent's score of the means against the "
            f"oracle as found: {sc['unperturbed_anchors']:.0f}"
        )
    lines += [
        f"oracle's gain over impulse: {gi['unperturbed']['mean']:+.3f} as found, "
        f"{gi['perturbed']['mean']:+.3f} perturbed: {100 * res['oracle_share_kept']:.0f} % kept",
        f"{c}'s score of the means against the oracle as found: "
        f"{res['constant_score_of_means']['unperturbed_anchors']:.0f}",
    ]
    return "\n".join(lines) + "\n"


def figure(res: dict, seeds: list[int], path: Path) -> None:
    """Per seed: each policy's return as found (a large marker) and under the perturbations
    (small dots), and the same for the seat VDV: the oracle's return lead is the large
    markers', its VDV lead survives in the dots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"oracle": "tab:red", sbs.CONSTANT_LABEL: "tab:blue", "impulse": "0.4", AGENT: "tab:green"}
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    x = np.arange(len(seeds))
    for row, (ax, key, label) in enumerate(
        zip(axes, ("returns", "seat_vdv_total"), ("return", "seat VDV, m/s^1.75"), strict=True)
    ):
        n = len(res["policies"])
        for j, p in enumerate(res["policies"]):
            q = res["policies"][p]
            A = np.asarray(q[key] if key == "returns" else q[key]["values"])
            dx = (j - (n - 1) / 2) * 0.66 / n
            ax.scatter(
                np.repeat(x + dx, A.shape[1] - 1), A[:, 1:].ravel(), s=9, color=colors[p], alpha=0.45, lw=0
            )
            ax.scatter(
                x + dx,
                A[:, 0],
                s=46,
                color=colors[p],
                marker="D",
                edgecolor="k",
                lw=0.5,
                label=f"{p}: as found" if row == 0 else None,
            )
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower left", fontsize=8, ncol=3)
    axes[0].set_title(
        "Full env, each policy as found (diamonds) and with its schedule moved by 9 mm / 0.2 % (dots)"
    )
    axes[1].set_xticks(x, [str(s) for s in seeds], rotation=60, fontsize=8)
    axes[1].set_xlabel("held-out seed")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--oracle-rows", type=Path, default=Path("docs/results/oracle_v2_rows.jsonl"))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1000, 1020)))
    ap.add_argument("--perturbations", type=int, default=4)
    ap.add_argument("--sigma", type=float, default=0.002, help="in the schedule's [0, 1] units")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rows", type=Path, default=None, help="append every episode here; resume from it")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--txt", type=Path, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument(
        "--agent",
        type=Path,
        default=None,
        help="also a trained model (.zip, with its VecNormalize), its two actions offset per episode",
    )
    args = ap.parse_args(argv)
    if args.agent is not None and not args.agent.is_file():
        ap.error(f"--agent {args.agent}: no such model file")
    if args.perturbations < 2:
        ap.error(f"--perturbations must be >= 2 (a scatter needs two), got {args.perturbations}")
    import gymnasium as gym
    import mujoco

    import hislo_env
    from hislo_env.evaluation.oracle import impulse_u
    from hislo_env.evaluation.results import write_json

    env = gym.make(hislo_env.ENV_ID)
    limits, n_passes = env.unwrapped.action_limits, env.unwrapped.cfg.n_passes
    env.close()
    oracle_u: dict[int, np.ndarray] = {}
    for r in sbs._load_rows(args.oracle_rows):
        oracle_u[int(r["seed"])] = np.asarray(r["u"], dtype=float)  # the last row of a seed wins
    missing = [s for s in args.seeds if s not in oracle_u]
    if missing:
        ap.error(f"no oracle schedule in {args.oracle_rows} for seeds {missing}")
    schedules = {
        "oracle": oracle_u,
        sbs.CONSTANT_LABEL: {s: sbs.constant_u(limits, n_passes) for s in args.seeds},
        "impulse": {s: impulse_u(n_passes) for s in args.seeds},
    }
    agent = args.agent is not None
    jobs = jobs_of(schedules, list(args.seeds), args.perturbations, args.sigma, agent)
    done = {(r["policy"], r["seed"], r["k"]): r for r in sbs._load_rows(args.rows)}
    planned = {j[:3]: j[3] for j in jobs}
    for key, r in done.items():  # a resumed run must be the same experiment
        u = planned.get(key)
        if u is not None and not np.allclose(r["u"], u, rtol=0, atol=1e-12):
            ap.error(f"{args.rows} holds episode {key} with another schedule (other --sigma or oracle rows?)")
    todo = [(*j, n_passes) for j in jobs if j[:3] not in done]
    print(f"{len(done)} episodes in {args.rows}, {len(todo)} to run", file=sys.stderr)
    t0 = time.perf_counter()
    if todo:
        from tqdm import tqdm

        init = (str(args.agent) if agent else None,)
        with mp.get_context("spawn").Pool(args.workers, initializer=_init_worker, initargs=init) as pool:
            for r in tqdm(
                pool.imap_unordered(_episode, todo), total=len(todo), unit="episode", file=sys.stderr
            ):
                done[(r["policy"], r["seed"], r["k"])] = r
                if args.rows:
                    with open(args.rows, "a") as fh:
                        fh.write(json.dumps(r) + "\n")
    wall = time.perf_counter() - t0
    res = analyse(list(done.values()), list(args.seeds), args.perturbations, agent)
    span = limits.max_height_m - limits.min_height_m
    text = table(res, list(args.seeds), args.perturbations, args.sigma, span)
    episode_wall = sum(float(r["wall_s"]) for r in done.values())
    text += (
        f"{len(done)} episodes, {episode_wall:.0f} s of episode wall time (each on one worker); this command "
        f"ran {len(todo)} of them in {wall:.0f} s on {args.workers} workers; MuJoCo {mujoco.__version__}\n"
    )
    print(text, end="")
    if args.txt:
        args.txt.write_text(text)
    if args.figure:
        figure(res, list(args.seeds), args.figure)
        print(f"wrote {args.figure}")
    if args.json:
        write_json(
            args.json,
            {
                "env_id": hislo_env.ENV_ID,
                "seeds": list(args.seeds),
                "perturbations": args.perturbations,
                "sigma": args.sigma,
                "sigma_height_m": args.sigma * span,
                "oracle_rows": str(args.oracle_rows),
                "agent": str(args.agent) if agent else None,
                **res,
                "wall_s_this_run": wall,
                "episode_wall_s": episode_wall,
                "workers": args.workers,
                "command": " ".join(["python", "bench/oracle_chaos.py", *(argv or sys.argv[1:])]),
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
