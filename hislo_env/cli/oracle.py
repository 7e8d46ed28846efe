"""hislo-oracle: per seed, the best open-loop pass schedule (CMA-ES on the fast tier),
verified on the full env: the benchmark's upper bound and the reference of the normalised
score (0 = impulse, 100 = oracle).

    hislo-oracle --seeds 1000 1001 ... --json docs/results/oracle.json

For each seed it prints the oracle's return, seat VDV and loading time on both tiers
against impulse's. The search starts from impulse and from the best scripted schedules
(lower-then-release, feathered), so it cannot end below them on the fast tier.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main(argv=None) -> int:
    import gymnasium as gym
    import mujoco
    from tqdm import tqdm

    import hislo_env
    from hislo_env.envs.contract import ActionLimits
    from hislo_env.evaluation.oracle import impulse_u, pass_u
    from hislo_env.evaluation.results import write_json

    ap = argparse.ArgumentParser(prog="hislo-oracle", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1000, 1020)))
    ap.add_argument("--generations", type=int, default=25)
    ap.add_argument("--popsize", type=int, default=12)
    ap.add_argument("--no-verify", action="store_true", help="skip the full-env episode of each schedule")
    ap.add_argument(
        "--across",
        type=int,
        nargs="+",
        default=None,
        help="instead: one schedule for all of these (fit) seeds, checked on --seeds of the full env",
    )
    ap.add_argument(
        "--refine-full",
        type=int,
        default=0,
        metavar="N",
        help="then refine each seed's schedule on the full env with N CMA-ES generations (popsize 6)",
    )
    ap.add_argument(
        "--objective",
        choices=("return", "vdv"),
        default="return",
        help="return: the env's return (the normalised score's 100); vdv: the lowest seat VDV within "
        "--time-budget of impulse's loading time on the seed (the benchmark's bar)",
    )
    ap.add_argument(
        "--time-budget",
        type=float,
        default=0.10,
        help="with --objective vdv: the loading time allowed over impulse's, a fraction (0.10)",
    )
    ap.add_argument("--workers", type=int, default=1, help="seeds searched in parallel processes")
    ap.add_argument(
        "--rows",
        type=Path,
        default=None,
        help="append each seed's result to this JSONL as it is done, and skip the seeds already in it",
    )
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    if not (0.0 <= args.time_budget < 10.0):
        ap.error(f"--time-budget must be a fraction in [0, 10), got {args.time_budget}")
    if args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    if args.generations < 1 or args.popsize < 4:
        ap.error("--generations must be >= 1 and --popsize >= 4")
    full_env = gym.make(hislo_env.ENV_ID)
    n_passes = full_env.unwrapped.cfg.n_passes
    limits = ActionLimits.of(full_env)
    # Scripted starting points (u per pass: height, descent, start rate, end rate)
    starts = [
        np.tile(pass_u(limits, h, d, a, b), n_passes)
        for h, d, a, b in (
            (3.5, 1.0, 1.0, 1.0),  # lower-then-release 3.5 m
            (2.0, 1.0, 0.5, 0.5),  # lower-then-release 2 m, 50 %
            (2.0, 0.0, 0.1, 1.0),  # feathered 2 m
            (4.5, 0.0, 0.5, 0.5),  # constant 50 %, 4.5 m
            (3.0, 0.0, 1.0, 1.0),  # constant 100 %, 3 m
            (3.0, 0.0, 0.2, 0.8),  # feathered 3 m, 20-80 %
            (limits.min_height_m, 0.0, 0.2, 0.2),  # constant 20 %, 1.8 m
        )
    ]
    # Low first pass only (the first lumps on the bare floor set most of the VDV; the pile
    # cushions the later passes): lower-then-release 3.5 m / 2.5 m for pass 1, impulse after.
    for h in (3.5, 2.5):
        first = pass_u(limits, h, 1.0, 1.0, 1.0)
        starts.append(np.concatenate([first, *([impulse_u(1)] * (n_passes - 1))]))
    # (every scripted policy of the benchmark set is a start: on the tier it searches, the
    # oracle is then at least as good as each of them on every seed)
    if args.across:
        return _across(args, full_env, n_passes, limits, starts)
    t0 = time.perf_counter()
    # Every seed's result is appended to --rows as it finishes: a long run that is stopped
    # keeps its seeds, and the same command continues with the seeds not yet done.
    done: dict[int, dict] = {}
    if args.rows and args.rows.is_file():
        for line in args.rows.read_text().splitlines():
            if line.strip():
                res = json.loads(line)
                budget = args.time_budget if args.objective == "vdv" else None
                if "search_objective" in res and (res["search_objective"], res["search_time_budget"]) != (
                    args.objective,
                    budget,
                ):
                    ap.error(
                        f"--rows {args.rows}: seed {res['seed']} was searched with --objective "
                        f"{res['search_objective']} (time budget {res['search_time_budget']}), this run asks "
                        f"for {args.objective} ({budget}): use another rows file"
                    )
                done[int(res["seed"])] = res
        print(f"{len(done)} seeds already in {args.rows}: {sorted(done)}", file=sys.stderr)
    jobs = [(seed, args, starts) for seed in args.seeds if seed not in done]

    def keep(res: dict) -> None:
        done[int(res["seed"])] = res
        if args.rows:
            with open(args.rows, "a") as fh:
                fh.write(json.dumps(res) + "\n")

    global _FULL_ENV
    _FULL_ENV = full_env  # this process's seeds reuse it (spawned workers build their own)
    if args.workers > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(args.workers) as pool:
            for res in tqdm(
                pool.imap(_one_seed, jobs), total=len(jobs), desc="oracle", unit="seed", file=sys.stderr
            ):
                keep(res)
    else:
        for j in tqdm(jobs, desc="oracle", unit="seed", file=sys.stderr):
            keep(_one_seed(j))
    results = [done[s] for s in args.seeds]
    wall = time.perf_counter() - t0
    print(
        f"{'seed':>5s} {'tier':5s} {'oracle R':>9s} {'impulse R':>9s} {'VDV':>6s} {'imp VDV':>7s} "
        f"{'T s':>6s} {'imp T':>6s}"
    )
    for res in results:
        tiers = [("fast", res["fast"], res["impulse_fast"])]
        if "full" in res:
            tiers.append(("full", res["full"], res["impulse_full"]))
        for name, o, imp in tiers:
            print(
                f"{res['seed']:5d} {name:5s} {o['return']:9.3f} {imp['return']:9.3f} "
                f"{o['seat_vdv_total']:6.3f} {imp['seat_vdv_total']:7.3f} "
                f"{o['loading_time_s']:6.1f} {imp['loading_time_s']:6.1f}"
            )
    summary = {}
    for name in ("fast", "full"):
        if name not in results[0]:
            continue
        o = np.array([r[name]["return"] for r in results])
        i = np.array([r[f"impulse_{name}"]["return"] for r in results])
        v = np.array([r[name]["seat_vdv_total"] for r in results])
        vi = np.array([r[f"impulse_{name}"]["seat_vdv_total"] for r in results])
        ti = np.array([r[f"impulse_{name}"]["loading_time_s"] for r in results])
        t = np.array([r[name]["loading_time_s"] for r in results])
        summary[name] = {
            "oracle_return": float(o.mean()),
            "impulse_return": float(i.mean()),
            "vdv_saved_fraction": float(np.mean(1 - v / vi)),
            "loading_time_change_fraction": float(np.mean(t / ti - 1)),
            "seeds_within_time_budget": int(np.sum(t <= (1 + args.time_budget) * ti + 1e-9)),
        }
        print(
            f"{name}: oracle return {o.mean():.3f} (impulse {i.mean():.3f}); seat VDV "
            f"{100 * np.mean(1 - v / vi):.1f} % below impulse at "
            f"{100 * np.mean(t / ti - 1):+.1f} % loading time"
        )
    print(f"{len(results)} seeds in {wall:.0f} s")
    if args.json:
        write_json(
            args.json,
            {
                "seeds": args.seeds,
                "objective": args.objective,
                "time_budget_fraction": args.time_budget if args.objective == "vdv" else None,
                "generations": args.generations,
                "popsize": args.popsize,
                "refine_full_generations": args.refine_full,
                "results": results,
                "summary": summary,
                "wall_s": wall,
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


_FULL_ENV = None


def _one_seed(job) -> dict:
    """Search one seed (fast tier, then optionally refined on the full env) and verify it."""
    import gymnasium as gym

    import hislo_env
    from hislo_env.envs.contract import ActionLimits
    from hislo_env.evaluation import fidelity, oracle

    global _FULL_ENV
    seed, args, starts = job
    t0 = time.perf_counter()
    if _FULL_ENV is None:  # one full env per process, reused over its seeds
        _FULL_ENV = gym.make(hislo_env.ENV_ID)
    full_env = _FULL_ENV
    n_passes = full_env.unwrapped.cfg.n_passes
    limits = ActionLimits.of(full_env)
    impulse_fast = fidelity.run_fast_batch(["impulse"], [seed])[0]
    objective = oracle.episode_return
    if args.objective == "vdv":
        objective = oracle.vdv_within(args.time_budget, impulse_fast["loading_time_s"])
    res = oracle.search(seed, n_passes, args.generations, args.popsize, starts=starts, objective=objective)
    res["impulse_fast"] = impulse_fast
    verify = not args.no_verify or args.refine_full
    if verify:
        res["impulse_full"] = fidelity.summary(full_env, "impulse", seed)
    if args.refine_full:
        # CMA-ES on the full env itself, from the fast tier's schedule (and the scripted starts)
        full_objective = oracle.episode_return
        if args.objective == "vdv":
            full_objective = oracle.vdv_within(args.time_budget, res["impulse_full"]["loading_time_s"])
        ref = oracle.search(
            seed,
            n_passes,
            args.refine_full,
            6,
            sigma0=0.15,
            starts=[np.array(res["u"]), *starts],
            evaluate=oracle.full_env_evaluator(full_env),
            x0=np.array(res["u"]),
            objective=full_objective,
        )
        res["fast_u"], res["u"], res["refined_evaluations"] = res["u"], ref["u"], ref["evaluations"]
        res["full"] = ref["fast"]  # the row of the refined schedule, played on the full env
    res["schedule"] = oracle.Schedule(np.array(res["u"]), n_passes).describe(limits)
    if verify and not args.refine_full:
        schedule = oracle.Schedule(np.array(res["u"]), n_passes)
        res["full"] = fidelity.summary_of(full_env, schedule, seed, "oracle")
    res["seed_wall_s"] = time.perf_counter() - t0
    res["search_objective"] = args.objective
    res["search_time_budget"] = args.time_budget if args.objective == "vdv" else None
    return res


def _across(args, full_env, n_passes, limits, starts) -> int:
    """The best seed-independent schedule on the fit seeds (fast tier), then on the held-out
    seeds of the full env against impulse."""
    import mujoco
    from tqdm import tqdm

    from hislo_env.evaluation import fidelity, oracle
    from hislo_env.evaluation.results import write_json

    t0 = time.perf_counter()
    res = oracle.search_across(args.across, n_passes, args.generations, args.popsize, starts=starts)
    schedule = oracle.Schedule(np.array(res["u"]), n_passes)
    rows = []
    for seed in tqdm(args.seeds, desc="full env", unit="seed", file=sys.stderr):
        own = fidelity.summary_of(full_env, schedule, seed, "best schedule")
        imp = fidelity.summary(full_env, "impulse", seed)
        rows.append(
            {
                "seed": seed,
                **{k: own[k] for k in ("return", "seat_vdv_total", "loading_time_s")},
                **{f"impulse_{k}": imp[k] for k in ("return", "seat_vdv_total", "loading_time_s")},
            }
        )
    mean = {k: float(np.mean([row[k] for row in rows])) for k in rows[0] if k != "seed"}
    print("schedule per pass:", schedule.describe(limits))
    print(
        f"fast tier, fit seeds {args.across}: mean return {res['fast_mean_return']:.3f} "
        f"({res['episodes']} episodes)"
    )
    print(
        f"full env, {len(rows)} held-out seeds: return {mean['return']:.3f} "
        f"(impulse {mean['impulse_return']:.3f}), "
        f"seat VDV {mean['seat_vdv_total']:.3f} (impulse {mean['impulse_seat_vdv_total']:.3f}), loading time "
        f"{mean['loading_time_s']:.1f} s (impulse {mean['impulse_loading_time_s']:.1f} s)"
    )
    if args.json:
        write_json(
            args.json,
            {
                "fit_seeds": args.across,
                "seeds": args.seeds,
                "search": res,
                "schedule": schedule.describe(limits),
                "rows": rows,
                "mean": mean,
                "wall_s": time.perf_counter() - t0,
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
