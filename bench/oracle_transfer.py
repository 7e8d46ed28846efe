"""How much of the oracle's lead is knowledge of the seed? Each held-out seed's oracle
schedule u_i (``hislo-oracle --refine-full``, docs/results/oracle_v2.json) is played on every
held-out seed j of the full env: the matrix R[i, j] of returns. Its diagonal is the oracle
itself (it should reproduce the oracle's own return); off the diagonal the schedule meets
another seed's bounces, which it cannot have been tuned to.

From the matrix:

1. per seed j, the oracle's own return (score 100) against the mean over i != j of the
   transferred schedules' return and normalised score, and their spillage;
2. a seed-blind ceiling by leave-one-out: for each j the schedule u_i (i != j) with the best
   mean return over the seeds k != j, scored on j (no knowledge of j is used to pick it);
3. the single best schedule over all the seeds (in-sample: chosen and scored on the same seeds);
4. the oracle's spillage on its own seed against on the other seeds.

Each episode is appended to ``--rows`` as it finishes; the same command continues with the
(schedule, seed) pairs not yet there. The episodes run schedule by schedule (all the seeds j
of schedule i, then the next i), so a partial run is a subset of whole rows of the matrix.

    python bench/oracle_transfer.py --rows docs/results/oracle_transfer_rows.jsonl \\
        --json docs/results/oracle_transfer.json --txt docs/results/oracle_transfer.txt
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

from hislo_env.evaluation.oracle import normalised_score  # noqa: E402

KEEP = ("steps", "terminated", "seat_vdv_total", "loading_time_s", "spilled_kg", "return", "wall_s", "mujoco")


def _score_of_means(r: np.ndarray, imp: np.ndarray, orc: np.ndarray) -> float:
    """100 (mean R - mean R_impulse) / (mean R_oracle - mean R_impulse) over the seeds where
    the oracle beats impulse (as `hislo_env.evaluation.scores.score`, bench/normalised_scores.py:
    a seed without a gap has no score and is left out of both figures)."""
    r, imp, orc = (np.asarray(v, dtype=float) for v in (r, imp, orc))
    ok = orc > imp
    if not ok.any():
        return float("nan")
    return float(100.0 * (r[ok].mean() - imp[ok].mean()) / (orc[ok].mean() - imp[ok].mean()))


def _mean_std(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return (float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0) if v.size else (np.nan, np.nan)


def analyse(
    returns: np.ndarray,
    impulse: np.ndarray,
    oracle: np.ndarray,
    spilled: np.ndarray | None = None,
    oracle_spilled: np.ndarray | None = None,
) -> dict:
    """The transfer figures of a matrix ``returns[i, j]`` (schedule of seed i played on seed
    j, NaN where not run; only whole rows i are used) against each seed j's impulse and
    oracle return. ``spilled[i, j]`` (kg) likewise; ``oracle_spilled[j]`` the oracle run's."""
    R = np.asarray(returns, dtype=float)
    imp, orc = np.asarray(impulse, dtype=float), np.asarray(oracle, dtype=float)
    n = R.shape[1]
    if R.shape != (n, n) or imp.shape != (n,) or orc.shape != (n,):
        raise ValueError(
            f"returns must be n x n and impulse, oracle n (got {R.shape}, {imp.shape}, {orc.shape})"
        )
    rows = [i for i in range(n) if np.all(np.isfinite(R[i]))]  # the schedules run on every seed
    S = normalised_score(R, imp[None, :], orc[None, :])  # score of each (i, j) on seed j
    off = ~np.eye(n, dtype=bool)
    per_seed = []
    for j in range(n):
        others = [i for i in rows if i != j]
        entry = {
            "j": j,
            "impulse_return": float(imp[j]),
            "oracle_return": float(orc[j]),
            "own_return": float(R[j, j]) if j in rows else None,
            "transferred_n": len(others),
            "transferred_return": float(np.mean(R[others, j])) if others else None,
            "transferred_score": float(np.mean(S[others, j])) if others and orc[j] > imp[j] else None,
            "transferred_return_min": float(np.min(R[others, j])) if others else None,
            "transferred_return_max": float(np.max(R[others, j])) if others else None,
        }
        if spilled is not None:
            sp = np.asarray(spilled, dtype=float)
            entry["own_spilled_kg"] = float(sp[j, j]) if j in rows else None
            entry["transferred_spilled_kg"] = float(np.mean(sp[others, j])) if others else None
        if oracle_spilled is not None:
            entry["oracle_spilled_kg"] = float(oracle_spilled[j])
        per_seed.append(entry)
    out: dict = {"schedules_run": rows, "per_seed": per_seed}
    if not rows:
        return out
    # All transferred episodes (i != j) pooled: the score of the means of the mean over i per seed.
    tr = np.array([e["transferred_return"] for e in per_seed if e["transferred_return"] is not None])
    keep = [e["j"] for e in per_seed if e["transferred_return"] is not None]
    m, s = _mean_std(np.array([per_seed[j]["transferred_score"] for j in keep], dtype=float))
    out["transferred"] = {
        "return": float(tr.mean()),
        "score_mean": m,
        "score_std": s,
        "score_of_means": _score_of_means(tr, imp[keep], orc[keep]),
    }

    def loo(exclude_own: bool) -> dict:
        """For each j: among the schedules i != j, the best mean return over the seeds k != j
        (and k != i with ``exclude_own``), played on j."""
        pick, value = [], []
        for j in range(n):
            best, best_v = None, -np.inf
            for i in rows:
                if i == j:
                    continue
                ks = [k for k in range(n) if k != j and not (exclude_own and k == i)]
                if not ks:
                    continue
                v = float(np.mean(R[i, ks]))
                if v > best_v:
                    best, best_v = i, v
            pick.append(best)
            value.append(best_v)
        js = [j for j in range(n) if pick[j] is not None]
        if not js:
            return {"available": False, "pick": pick}
        r = np.array([R[pick[j], j] for j in js])
        sc = normalised_score(r, imp[js], orc[js])
        m, s = _mean_std(sc)
        res = {
            "pick": pick,
            "selection_mean_return": value,
            "return_per_seed": [float(x) for x in r],
            "score_per_seed": [float(x) for x in sc],
            "return": float(r.mean()),
            "score_mean": m,
            "score_std": s,
            "score_of_means": _score_of_means(r, imp[js], orc[js]),
        }
        if spilled is not None:
            res["spilled_kg"] = float(np.mean([np.asarray(spilled, dtype=float)[pick[j], j] for j in js]))
        return res

    out["leave_one_out"] = loo(False)
    out["leave_one_out_excluding_own_seed"] = loo(True)
    means = R[rows].mean(axis=1)
    b = rows[int(np.argmax(means))]
    m, s = _mean_std(S[b])
    out["best_single_in_sample"] = {
        "i": b,
        "return": float(R[b].mean()),
        "score_mean": m,
        "score_std": s,
        "score_of_means": _score_of_means(R[b], imp, orc),
        "mean_return_per_schedule": [float(x) for x in means],
    }
    if spilled is not None:
        sp = np.asarray(spilled, dtype=float)
        out["best_single_in_sample"]["spilled_kg"] = float(sp[b].mean())
        diag = [sp[i, i] for i in rows]
        offd = sp[rows][off[rows]]
        out["spill"] = {
            "own_seed_kg": float(np.mean(diag)),
            "transferred_kg": float(np.mean(offd)),
            "n_own": len(diag),
            "n_transferred": int(offd.size),
        }
        if oracle_spilled is not None:
            out["spill"]["oracle_run_own_seed_kg_all_seeds"] = float(np.mean(oracle_spilled))
    diag_r = np.array([R[i, i] - orc[i] for i in rows])
    out["diagonal"] = {
        "n": len(rows),
        "max_abs_return_difference": float(np.max(np.abs(diag_r))),
        "return_differences": [float(x) for x in diag_r],
    }
    return out


def _load_done(path: Path | None) -> dict[tuple[int, int], dict]:
    done: dict[tuple[int, int], dict] = {}
    if path and path.is_file():
        for line in path.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                done[(int(r["schedule_seed"]), int(r["seed"]))] = r
    return done


def _table(seeds: list[int], res: dict, oracle_rows: dict[int, dict]) -> str:
    n_sched = len(res["schedules_run"])
    lines = [
        f"Oracle transfer on the full env: the oracle schedule of seed i played on seed j "
        f"({n_sched} of {len(seeds)} schedules i run on all {len(seeds)} seeds j).",
        "score: 100 (R - R_impulse) / (R_oracle - R_impulse) per seed j; oracle = 100 on its own seed.",
        "",
        f"{'seed j':>6s} {'impulse':>8s} {'oracle':>8s} {'own run':>8s} {'transf R':>9s} {'min':>7s} "
        f"{'max':>7s} {'transf score':>12s} {'spill own kg':>12s} {'spill transf kg':>15s} {'LOO pick':>8s} "
        f"{'LOO R':>7s} {'LOO score':>9s}",
    ]
    loo = res.get("leave_one_out")
    for e in res["per_seed"]:
        j = e["j"]

        def f(v, fmt):
            return format(v, fmt) if v is not None else "-"

        pick = loo["pick"][j] if loo else None
        lr = loo["return_per_seed"][j] if loo and pick is not None else None
        ls = loo["score_per_seed"][j] if loo and pick is not None else None
        cells = [
            (e["impulse_return"], 8, ".3f"),
            (e["oracle_return"], 8, ".3f"),
            (e["own_return"], 8, ".3f"),
            (e["transferred_return"], 9, ".3f"),
            (e["transferred_return_min"], 7, ".3f"),
            (e["transferred_return_max"], 7, ".3f"),
            (e["transferred_score"], 12, ".0f"),
            (e.get("oracle_spilled_kg"), 12, ".0f"),
            (e.get("transferred_spilled_kg"), 15, ".0f"),
            (None if pick is None else seeds[pick], 8, "d"),
            (lr, 7, ".3f"),
            (ls, 9, ".0f"),
        ]
        lines.append(f"{seeds[j]:6d} " + " ".join(f"{f(v, fmt):>{w}s}" for v, w, fmt in cells))
    lines.append("")
    if "transferred" in res:
        t = res["transferred"]
        lines.append(
            f"transferred (mean over i != j): return {t['return']:.3f}, score {t['score_mean']:.0f} ± "
            f"{t['score_std']:.0f} per seed, {t['score_of_means']:.0f} of the means"
        )
        for key, label in (
            ("leave_one_out", "seed-blind ceiling (leave-one-out, pick on k != j)"),
            ("leave_one_out_excluding_own_seed", "leave-one-out, pick on k not in {i, j}"),
        ):
            lo = res[key]
            if lo.get("available") is False:
                continue
            lines.append(
                f"{label}: return {lo['return']:.3f}, score {lo['score_mean']:.0f} ± "
                f"{lo['score_std']:.0f} per seed, {lo['score_of_means']:.0f} of the means, "
                f"spill {lo.get('spilled_kg', np.nan):.0f} kg"
            )
        b = res["best_single_in_sample"]
        lines.append(
            f"best single schedule, IN-SAMPLE (u of seed {seeds[b['i']]}): return {b['return']:.3f}, score "
            f"{b['score_mean']:.0f} ± {b['score_std']:.0f} per seed, {b['score_of_means']:.0f} of the means, "
            f"spill {b.get('spilled_kg', np.nan):.0f} kg"
        )
        sp = res["spill"]
        lines.append(
            f"spill: oracle on its own seed {sp['own_seed_kg']:.0f} kg/episode ({sp['n_own']} seeds), "
            f"transferred {sp['transferred_kg']:.0f} kg/episode ({sp['n_transferred']} episodes)"
        )
        d = res["diagonal"]
        lines.append(
            "diagonal check: own-seed return - oracle_v2 return, max |diff| "
            f"{d['max_abs_return_difference']:.2e} over {d['n']} seeds"
        )
    imp_m = np.mean([e["impulse_return"] for e in res["per_seed"]])
    orc_m = np.mean([e["oracle_return"] for e in res["per_seed"]])
    lines.append(f"means over the seeds: impulse {imp_m:.3f}, oracle {orc_m:.3f}")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1000, 1020)))
    ap.add_argument(
        "--schedules", type=int, nargs="+", default=None, help="the seeds i whose schedule to run"
    )
    ap.add_argument("--oracle", type=Path, default=Path("docs/results/oracle_v2.json"))
    ap.add_argument(
        "--rows", type=Path, default=None, help="append each episode here; skip those already in it"
    )
    ap.add_argument("--no-run", action="store_true", help="only analyse what --rows holds")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--txt", type=Path, default=None)
    args = ap.parse_args(argv)
    import gymnasium as gym
    import mujoco
    from tqdm import tqdm

    import hislo_env
    from hislo_env.evaluation import oracle, scores
    from hislo_env.evaluation.results import write_json

    seeds = list(args.seeds)
    schedules = list(args.schedules or seeds)
    if not set(schedules) <= set(seeds):
        ap.error("--schedules must be among --seeds")
    orc = json.loads(args.oracle.read_text())
    by_seed = {int(r["seed"]): r for r in orc["results"]}
    missing = [s for s in seeds if s not in by_seed or "full" not in by_seed[s]]
    if missing:
        ap.error(f"{args.oracle} has no full-env oracle for seeds {missing}")
    ref = scores.load_reference()
    for s in seeds:  # the score's reference is the oracle file's full-env rows
        if (ref.oracle[s], ref.impulse[s]) != (
            by_seed[s]["full"]["return"],
            by_seed[s]["impulse_full"]["return"],
        ):
            ap.error(f"seed {s}: {args.oracle} differs from the shipped score reference")
    done = _load_done(args.rows)
    print(f"{len(done)} episodes already in {args.rows}", file=sys.stderr)
    jobs = [(i, j) for i in schedules for j in seeds if (i, j) not in done]
    t0 = time.perf_counter()
    if jobs and not args.no_run:
        env = gym.make(hislo_env.ENV_ID)
        n_passes = env.unwrapped.cfg.n_passes
        evaluate = oracle.full_env_evaluator(env)
        for i, j in tqdm(jobs, desc="episodes", unit="episode", file=sys.stderr):
            schedule = oracle.Schedule(np.array(by_seed[i]["u"]), n_passes)
            r = evaluate([schedule], [j])[0]
            rec = {"schedule_seed": i, "seed": j, **{k: r[k] for k in KEEP}}
            done[(i, j)] = rec
            if args.rows:
                with open(args.rows, "a") as fh:
                    fh.write(json.dumps(rec) + "\n")
        env.close()
    wall = time.perf_counter() - t0
    n = len(seeds)
    R = np.full((n, n), np.nan)
    SP = np.full((n, n), np.nan)
    for (i, j), r in done.items():
        if i in seeds and j in seeds:
            R[seeds.index(i), seeds.index(j)] = r["return"]
            SP[seeds.index(i), seeds.index(j)] = r["spilled_kg"]
    imp = np.array([ref.impulse[s] for s in seeds])
    orr = np.array([ref.oracle[s] for s in seeds])
    osp = np.array([by_seed[s]["full"]["spilled_kg"] for s in seeds])
    res = analyse(R, imp, orr, SP, osp)
    for key in ("leave_one_out", "best_single_in_sample"):  # the project's score of the same returns
        if key in res and len(res["schedules_run"]) == n:
            r = res[key].get("return_per_seed") or [R[res[key]["i"], j] for j in range(n)]
            sc = scores.score(dict(zip(seeds, map(float, r), strict=True)), hislo_env.ENV_ID, None, ref)
            got = (res[key]["score_mean"], res[key]["score_of_means"])
            if not np.allclose(got, (sc["mean"], sc["of_means"]), rtol=1e-12):
                raise AssertionError(f"{key}: {got} differs from scores.score {sc['mean'], sc['of_means']}")
    text = _table(seeds, res, by_seed)
    if len(res["schedules_run"]) == n:  # the return's parts: oracle, seed-blind pick, transferred
        parts = ("return", "seat_vdv_total", "loading_time_s", "spilled_kg")
        loo_pick = res["leave_one_out"]["pick"]
        groups = {
            "oracle (own seed)": [done[(s, s)] for s in seeds],
            "leave-one-out pick": [done[(seeds[loo_pick[j]], s)] for j, s in enumerate(seeds)],
            "transferred (i != j)": [done[(i, j)] for i in seeds for j in seeds if i != j],
        }
        res["components"] = {
            g: {k: float(np.mean([r[k] for r in v])) for k in parts} for g, v in groups.items()
        }
        beat = [(i, j) for i in seeds for j in seeds if i != j and done[(i, j)]["return"] > ref.oracle[j]]
        res["transferred_above_oracle"] = [list(p) for p in beat]
        text += "\nmeans over the seeds:       return  seat VDV  loading s  spilled kg\n"
        for g, c in res["components"].items():
            text += f"{g:24s} {c['return']:8.3f} {c['seat_vdv_total']:9.3f} {c['loading_time_s']:10.1f}"
            text += f" {c['spilled_kg']:11.0f}\n"
        text += (
            f"{len(beat)} of the {n * (n - 1)} transferred episodes beat the oracle of their seed "
            f"(on seeds {sorted({j for _, j in beat})})\n"
        )
    print(text)
    eps = [r for (i, j), r in done.items() if i in seeds and j in seeds]
    walls = np.array([r["wall_s"] for r in eps])
    mj = sorted({r["mujoco"] for r in eps})
    if mj and mj != [mujoco.__version__]:
        print(f"warning: the rows were run on MuJoCo {mj}, this is {mujoco.__version__}", file=sys.stderr)
    if args.txt:
        extra = (
            f"episodes: {len(eps)}, wall {walls.mean():.1f} s each (mean), MuJoCo {', '.join(mj)}\n"
            if eps
            else ""
        )
        args.txt.write_text(text + extra)
        print(f"wrote {args.txt}")
    if args.json:
        idx = lambda v: None if v is None else seeds[v]  # noqa: E731
        for key in ("leave_one_out", "leave_one_out_excluding_own_seed"):
            if key in res:
                res[key]["pick"] = [idx(v) for v in res[key]["pick"]]
        if "best_single_in_sample" in res:
            b = res["best_single_in_sample"]
            b["i"] = seeds[b["i"]]
            b["u"], b["schedule"] = by_seed[b["i"]]["u"], by_seed[b["i"]].get("schedule")
        for e in res["per_seed"]:
            e["seed"] = seeds[e.pop("j")]
        res["schedules_run"] = [seeds[i] for i in res["schedules_run"]]
        write_json(
            args.json,
            {
                "env_id": hislo_env.ENV_ID,
                "seeds": seeds,
                "oracle": str(args.oracle),
                "score_reference": ref.source,
                "commands": [
                    "python bench/oracle_transfer.py --seeds 1000 1001 --rows /tmp/ot_smoke_rows.jsonl "
                    "--json /tmp/ot_smoke.json --txt /tmp/ot_smoke.txt  # 2x2 smoke, not kept",
                    "python bench/oracle_transfer.py --rows docs/results/oracle_transfer_rows.jsonl "
                    "--json docs/results/oracle_transfer.json --txt docs/results/oracle_transfer.txt",
                    "(the tables re-made from the rows with the final code: the same command with --no-run)",
                ],
                "rows": str(args.rows) if args.rows else None,
                "episodes": len(eps),
                "episode_wall_s_mean": float(walls.mean()) if eps else None,
                "episodes_mujoco": mj,
                "matrix_return": [[None if not np.isfinite(x) else float(x) for x in row] for row in R],
                "matrix_spilled_kg": [[None if not np.isfinite(x) else float(x) for x in row] for row in SP],
                **res,
                "wall_s": wall,
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
