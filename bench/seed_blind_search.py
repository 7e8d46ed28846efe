"""The best ONE seed-blind schedule, searched on the full env itself: CMA-ES over a single
2-pass `hislo_env.evaluation.oracle.Schedule` (8 numbers in [0, 1]) maximising the mean
full-env return over fit seeds (100-115 by default, never the held-out ones), then the
schedule found, ``constant 100 %, 3 m`` and impulse played on the held-out seeds
1000-1019 in the same run and scored against the shipped reference
(`hislo_env.evaluation.scores`).

Why on the full env: ``oracle.search_across`` searches on the fast tier, whose spillage
differs from the full env's, and spillage is most of the gap between impulse and the
oracle; a schedule tuned to the fast tier's spillage is not the full env's best. Why it
matters: no seed-blind policy (trained or scripted) has yet beaten 63 of the means, and the
oracle's per-seed schedules transferred to other seeds score 33 (bench/oracle_transfer.py);
the best single schedule of the family is either a better policy or a tighter seed-blind
ceiling for issue 13's bar of 80.

The search starts from the better of impulse and ``constant 100 %, 3 m`` (both evaluated
first, so the result cannot be worse than either on the fit seeds). Episodes run in a
pool of ``--workers`` processes, each building one env and reusing it. Every evaluated
candidate (u, mean return, per-seed rows) is appended to ``--rows`` as soon as its seeds
are done, and held-out episodes likewise; the same command resumes from the file: CMA-ES
is replayed (deterministic given ``--rng-seed``) through the generations already there
and only the missing episodes are run. ``--max-minutes`` caps the search's wall time: a
generation that would not end within it is not started, and one running past it is cut
(its finished candidates are kept); the held-out step then evaluates the best so far.

    python bench/seed_blind_search.py --rows docs/results/seed_blind_search_rows.jsonl \\
        --json docs/results/seed_blind_search.json --txt docs/results/seed_blind_search.txt
    # then the same with --heldout-cma-mean: the search replayed from the rows, the CMA-ES
    # distribution's final mean added on the held-out seeds (the best sampled candidate is
    # the max of 82 noisy 16-seed means, so its fit return is biased up)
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
from oracle_transfer import KEEP  # noqa: E402  (the same episode fields as that bench's rows)

PARTS = ("return", "seat_vdv_total", "loading_time_s", "spilled_kg")
CONSTANT_LABEL = "constant 100 %, 3 m"
CONSTANT_HEIGHT_M = 3.0
CMA_MEAN_LABEL = "search's CMA-ES mean"

_ENV: dict = {}  # the env of a pool worker process (built once, reused by its episodes)


def constant_u(limits, n_passes: int, height_m: float = CONSTANT_HEIGHT_M) -> np.ndarray:
    """The `Schedule` u of ``constant`` at 100 % rate from ``height_m``: the height's fraction
    of the door's range, no descent before opening (the door opens at the top, as constant's
    does), full rate from start to end of every pass."""
    from hislo_env.evaluation.oracle import pass_u

    return np.tile(pass_u(limits, height_m, 0.0, 1.0, 1.0), n_passes)


def _init_worker() -> None:
    import gymnasium as gym

    import hislo_env

    _ENV["env"] = gym.make(hislo_env.ENV_ID)


def _episode(job: tuple[list[float], int, int]) -> dict:
    """One full-env episode of schedule ``u`` (``n_passes`` passes) from ``reset(seed)``."""
    from hislo_env.evaluation.fidelity import summary_of
    from hislo_env.evaluation.oracle import Schedule

    u, n_passes, seed = job
    r = summary_of(_ENV["env"], Schedule(np.array(u), n_passes), seed, "schedule")
    return {k: r[k] for k in KEEP}


def _load_rows(path: Path | None) -> list[dict]:
    if path is None or not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


class Runner:
    """Runs candidates' episodes in the pool, appends finished candidates to the rows file
    and stops at the wall-time deadline (``time.perf_counter()`` value, or None)."""

    def __init__(self, pool, n_passes: int, rows_path: Path | None, deadline: float | None):
        self.pool, self.n_passes, self.rows_path, self.deadline = pool, n_passes, rows_path, deadline
        self.cut = False

    def write(self, rec: dict) -> None:
        if self.rows_path:
            with open(self.rows_path, "a") as fh:
                fh.write(json.dumps(rec) + "\n")

    def run(self, cands: list[dict], seeds: list[int], desc: str) -> list[dict]:
        """Play each candidate (a dict with ``u`` and labels) on every seed; return the
        finished candidates (all of them unless the deadline cut the batch)."""
        from tqdm import tqdm

        jobs = [(list(map(float, c["u"])), self.n_passes, s) for c in cands for s in seeds]
        n = len(seeds)
        got: list[dict] = []
        out = []
        it = self.pool.imap(_episode, jobs)  # in order: candidates finish one after the other
        for r in tqdm(it, total=len(jobs), desc=desc, unit="episode", file=sys.stderr, leave=False):
            got.append(r)
            if len(got) % n == 0:
                c = cands[len(got) // n - 1]
                per = got[-n:]
                rec = {
                    **c,
                    "u": list(map(float, c["u"])),
                    "seeds": list(seeds),
                    "mean_return": float(np.mean([p["return"] for p in per])),
                    **{f"mean_{k}": float(np.mean([p[k] for p in per])) for k in PARTS[1:]},
                    "per_seed": per,
                }
                self.write(rec)
                out.append(rec)
            if self.deadline is not None and time.perf_counter() > self.deadline and len(out) < len(cands):
                self.cut = True
                break
        return out


def search(args, runner: Runner, limits, done: list[dict], log) -> dict:
    """CMA-ES over one schedule on the fit seeds; returns the best candidate row and the
    per-generation history. Rows already in ``done`` are replayed, not re-run."""
    from hislo_env.evaluation import oracle
    from hislo_env.evaluation.oracle import Schedule

    n_passes = runner.n_passes
    fit = list(args.fit_seeds)
    old = {(r["generation"], r["index"]): r for r in done if r.get("phase") == "search"}
    for r in old.values():
        if r["seeds"] != fit:
            raise SystemExit(f"--rows holds a search on seeds {r['seeds']}, this run asks for {fit}")

    def evaluate(gen: int, us: list[np.ndarray], labels: list[str | None]) -> list[dict | None]:
        """Rows of generation ``gen``'s candidates: from the file where there, else run."""
        out: list[dict | None] = []
        todo = []
        for k, u in enumerate(us):
            r = old.get((gen, k))
            if r is not None and not np.allclose(r["u"], u, rtol=0, atol=1e-12):
                raise SystemExit(f"--rows: generation {gen} candidate {k} differs from the replay")
            out.append(r)
            if r is None:
                todo.append(k)
        if todo and not runner.cut:
            cands = [
                {"phase": "search", "generation": gen, "index": k, "label": labels[k], "u": us[k]}
                for k in todo
            ]
            for rec in runner.run(cands, fit, f"generation {gen}"):
                out[rec["index"]] = rec
        return out

    seeded = [oracle.impulse_u(n_passes), constant_u(limits, n_passes)]
    rows0 = evaluate(-1, seeded, ["impulse", CONSTANT_LABEL])
    if any(r is None for r in rows0):
        raise SystemExit("the wall-time cap was reached before the starting schedules were evaluated")
    best = max(rows0, key=lambda r: r["mean_return"])
    history = [{"generation": -1, "best_mean_return": best["mean_return"], "evaluated": 2, "wall_s": None}]
    for r in rows0:
        log(f"start {r['label']}: mean return {r['mean_return']:.4f} on the {len(fit)} fit seeds")
    es = oracle._strategy(
        len(seeded[0]), best["u"], args.sigma0, args.popsize, args.generations, args.rng_seed
    )
    gen_wall = None
    t_start = time.perf_counter()
    gen = 0
    while not es.stop():
        replayed = all((gen, k) in old for k in range(args.popsize))
        if (
            not replayed
            and runner.deadline is not None
            and (runner.cut or (gen_wall and time.perf_counter() + gen_wall > runner.deadline))
        ):
            log(f"wall-time cap: generation {gen} not started (the last took {gen_wall or 0:.0f} s)")
            break
        t0 = time.perf_counter()
        xs = es.ask()
        rows = evaluate(gen, xs, [None] * len(xs))
        if any(r is None for r in rows):  # cut by the deadline: keep what finished, stop the search
            for r in rows:
                if r is not None and r["mean_return"] > best["mean_return"]:
                    best = r
            log(f"wall-time cap: generation {gen} cut after {sum(r is not None for r in rows)} candidates")
            history.append(
                {"generation": gen, "best_mean_return": best["mean_return"], "cut": True, "wall_s": None}
            )
            break
        es.tell(xs, [-r["mean_return"] for r in rows])
        for r in rows:
            if r["mean_return"] > best["mean_return"]:
                best = r
        if not replayed:
            gen_wall = time.perf_counter() - t0
        sched = Schedule(np.array(best["u"]), n_passes).describe(limits)
        gen_best = max(r["mean_return"] for r in rows)
        history.append(
            {
                "generation": gen,
                "generation_best_mean_return": gen_best,
                "generation_mean_return": float(np.mean([r["mean_return"] for r in rows])),
                "best_mean_return": best["mean_return"],
                "best_generation": best["generation"],
                "sigma": float(es.sigma),
                "replayed": replayed,
                "wall_s": None if replayed else gen_wall,
            }
        )
        passes = "; ".join(
            f"pass {i + 1}: {p['height_m']:.2f} m, open below {p['open_below_m']:.2f} m, "
            f"{100 * p['start_fraction']:.0f}-{100 * p['end_fraction']:.0f} %"
            for i, p in enumerate(sched)
        )
        log(
            f"generation {gen}{' (replayed)' if replayed else ''}: best of generation {gen_best:.4f}, "
            f"best so far {best['mean_return']:.4f} "
            f"(generation {best['generation']}, {best['label'] or 'cma'}); "
            f"{passes}; sigma {es.sigma:.3f}"
        )
        gen += 1
    return {
        "best": best,
        "history": history,
        "generations_done": gen,
        "search_wall_s_this_run": time.perf_counter() - t_start,
        "cma_stop": {k: str(v) for k, v in es.stop().items()},
        # The distribution's mean: the search's estimate of the optimum, less chosen for its
        # fit seeds' luck than the best single candidate (the max of noisy means is biased up).
        "cma_mean_u": np.clip(np.asarray(es.result.xfavorite, dtype=float), 0.0, 1.0).tolist(),
    }


def heldout(args, runner: Runner, policies: dict[str, np.ndarray], done: list[dict]) -> dict[str, dict]:
    """Each policy's rows on the held-out seeds (from the file where there, else run)."""
    seeds = list(args.heldout_seeds)
    old = {r["label"]: r for r in done if r.get("phase") == "heldout" and r["seeds"] == seeds}
    out = {}
    todo = []
    for label, u in policies.items():
        r = old.get(label)
        if r is not None and np.allclose(r["u"], u, rtol=0, atol=1e-12):
            out[label] = r
        else:
            todo.append({"phase": "heldout", "label": label, "u": u})
    runner.deadline = None  # the cap is the search's; the held-out step always completes
    for rec in runner.run(todo, seeds, "held-out"):
        out[rec["label"]] = rec
    return {label: out[label] for label in policies}, [c["label"] for c in todo]


def _runs(path: Path | None) -> list[dict]:
    """The runs recorded in an earlier ``--json`` (a resumed run appends itself to them, so the
    file keeps every command and its wall time, not only the last one's)."""
    if path is None or not path.is_file():
        return []
    old = json.loads(path.read_text())
    if "runs" in old:
        return old["runs"]
    walls = [h["wall_s"] for h in old["search"]["history"] if h.get("wall_s") is not None]
    return [  # a file from before "runs" was kept: its one run, from its own fields
        {
            "command": old["commands"][0],
            "wall_s": old["wall_s_this_run"],
            "generations_run": [h["generation"] for h in old["search"]["history"] if h.get("wall_s")],
            "generation_wall_s": walls,
            "heldout_run": list(old["heldout"]),
            "heldout_wall_s": old["heldout_wall_s"],
        }
    ]


def table(results: dict[str, dict], seeds: list[int], ref_source: str) -> str:
    lines = [
        f"Held-out seeds {seeds[0]}-{seeds[-1]} of the full env "
        f"({len(seeds)} episodes per policy, this machine).",
        "score: 100 (R - R_impulse) / (R_oracle - R_impulse) per seed against the shipped reference "
        f"({ref_source}).",
        "",
        f"{'policy':28s} {'return':>8s} {'seat VDV':>9s} {'loading s':>9s} {'spilled kg':>10s} "
        f"{'score/seed':>14s} {'of means':>8s} {'>oracle':>7s}",
    ]
    for label, r in results.items():
        s = r["score"]
        lines.append(
            f"{label[:28]:28s} {r['mean_return']:8.3f} {r['mean_seat_vdv_total']:9.3f} "
            f"{r['mean_loading_time_s']:9.1f} {r['mean_spilled_kg']:10.0f} "
            f"{s['mean']:7.1f} ± {s['std']:4.1f} {s['of_means']:8.1f} {s['above_oracle']:7d}"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fit-seeds", type=int, nargs="+", default=list(range(100, 116)))
    ap.add_argument("--heldout-seeds", type=int, nargs="+", default=list(range(1000, 1020)))
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--sigma0", type=float, default=0.2)
    ap.add_argument("--rng-seed", type=int, default=0)
    ap.add_argument("--max-minutes", type=float, default=45.0, help="wall-time cap of the search")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rows", type=Path, default=None, help="append every candidate here; resume from it")
    ap.add_argument("--no-heldout", action="store_true", help="only the search")
    ap.add_argument(
        "--heldout-cma-mean",
        action="store_true",
        help="also play the CMA-ES distribution's final mean on the held-out seeds",
    )
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--txt", type=Path, default=None)
    args = ap.parse_args(argv)
    if set(args.fit_seeds) & set(args.heldout_seeds):
        ap.error("the fit seeds must not overlap the held-out seeds")
    import gymnasium as gym
    import mujoco

    import hislo_env
    from hislo_env.evaluation import oracle, scores
    from hislo_env.evaluation.oracle import Schedule
    from hislo_env.evaluation.results import write_json

    env = gym.make(hislo_env.ENV_ID)
    limits, n_passes = env.unwrapped.action_limits, env.unwrapped.cfg.n_passes
    env.close()
    done = _load_rows(args.rows)
    print(f"{len(done)} rows already in {args.rows}", file=sys.stderr)
    lines: list[str] = []

    def log(msg: str) -> None:
        lines.append(msg)
        print(msg, flush=True)

    t0 = time.perf_counter()
    deadline = t0 + 60.0 * args.max_minutes if args.max_minutes > 0 else None
    with mp.get_context("spawn").Pool(args.workers, initializer=_init_worker) as pool:
        runner = Runner(pool, n_passes, args.rows, deadline)
        res = search(args, runner, limits, done, log)
    best = res["best"]
    if args.no_heldout:
        return 0
    # A new pool: one the deadline cut still holds the cut generation's queued episodes.
    with mp.get_context("spawn").Pool(args.workers, initializer=_init_worker) as pool:
        runner = Runner(pool, n_passes, args.rows, None)
        policies = {
            "seed-blind search best": np.array(best["u"]),
            CONSTANT_LABEL: constant_u(limits, n_passes),
            "impulse": oracle.impulse_u(n_passes),
        }
        if args.heldout_cma_mean:
            policies[CMA_MEAN_LABEL] = np.array(res["cma_mean_u"])
        t1 = time.perf_counter()
        ho, heldout_ran = heldout(args, runner, policies, done)
        heldout_wall = time.perf_counter() - t1
    ref = scores.load_reference()
    seeds = list(args.heldout_seeds)
    for r in ho.values():
        by_seed = {p_seed: p["return"] for p_seed, p in zip(r["seeds"], r["per_seed"], strict=True)}
        r["score"] = scores.score(by_seed, hislo_env.ENV_ID, None, ref)
    # The reference's impulse was measured on another kind of CPU; this run's impulse as 0
    # shows how much of a score is the machine's (the oracle stays the reference's).
    imp_here = np.array([p["return"] for p in ho["impulse"]["per_seed"]])
    orc = np.array([ref.oracle[s] for s in seeds])
    gap = orc > np.array([ref.impulse[s] for s in seeds])  # the seeds `scores.score` keeps
    for r in ho.values():
        rr = np.array([p["return"] for p in r["per_seed"]])
        r["score_of_means_vs_this_run_impulse"] = float(
            100 * (rr[gap].mean() - imp_here[gap].mean()) / (orc[gap].mean() - imp_here[gap].mean())
        )
    tail = (
        "score of the means with this run's impulse as 0 (oracle from the reference): "
        + ", ".join(f"{k} {v['score_of_means_vs_this_run_impulse']:.1f}" for k, v in ho.items())
        + "\n"
    )
    sched = Schedule(np.array(best["u"]), n_passes).describe(limits)
    tail += "best schedule: " + json.dumps(sched) + f"\nfit-seed mean return {best['mean_return']:.4f}\n"
    mj = sorted({p["mujoco"] for r in ho.values() for p in r["per_seed"]})
    tail += f"MuJoCo {', '.join(mj)} (this process {mujoco.__version__}), {os.cpu_count()} cores, "
    tail += f"{args.workers} workers; held-out wall {heldout_wall:.0f} s\n"
    hist = res["history"]
    runs = (_runs(args.json) if args.json else []) + [
        {
            "command": " ".join(["python", "bench/seed_blind_search.py", *(argv or sys.argv[1:])]),
            "wall_s": time.perf_counter() - t0,
            "generations_run": [h["generation"] for h in hist if h.get("wall_s")],
            "generation_wall_s": [h["wall_s"] for h in hist if h.get("wall_s")],
            "heldout_run": heldout_ran,
            "heldout_wall_s": heldout_wall,
        }
    ]
    tail += "runs (generations marked replayed were read from --rows, run by an earlier one):\n" + "".join(
        f"  {r['command']}\n    wall {r['wall_s']:.0f} s, generations run {r['generations_run']}, "
        f"held-out run {r['heldout_run']} ({r['heldout_wall_s']:.0f} s)\n"
        for r in runs
    )
    text = "\n".join(lines) + "\n\n" + table(ho, seeds, ref.source) + tail
    print("\n" + table(ho, seeds, ref.source) + tail, flush=True)
    if args.txt:
        args.txt.write_text(text)
        print(f"wrote {args.txt}")
    if args.json:
        search_rows = [r for r in _load_rows(args.rows) if r.get("phase") == "search"] if args.rows else []
        write_json(
            args.json,
            {
                "env_id": hislo_env.ENV_ID,
                "fit_seeds": list(args.fit_seeds),
                "heldout_seeds": seeds,
                "score_reference": ref.source,
                "score_reference_mujoco": ref.mujoco,
                "cpu_note": (
                    "the score reference was measured on another kind of CPU; full-env episodes round "
                    "differently on other CPUs (on an AVX-512 machine impulse's returns were within "
                    "2.6e-4 of the reference's, scores -0.16 on seed 1000 and +0.12 on 1013), hence "
                    "impulse and constant re-run here"
                ),
                "search": {
                    "popsize": args.popsize,
                    "sigma0": args.sigma0,
                    "generations_budget": args.generations,
                    "rng_seed": args.rng_seed,
                    "max_minutes": args.max_minutes,
                    "workers": args.workers,
                    "candidates_evaluated": len(search_rows),
                    **{k: v for k, v in res.items() if k not in ("best", "cma_mean_u")},
                },
                "cma_mean": {
                    "u": res["cma_mean_u"],
                    "schedule": Schedule(np.array(res["cma_mean_u"]), n_passes).describe(limits),
                },
                "best": {
                    "u": best["u"],
                    "schedule": sched,
                    "fit_mean_return": best["mean_return"],
                    "generation": best["generation"],
                    "label": best["label"],
                },
                "heldout": {
                    label: {
                        "u": r["u"],
                        "schedule": Schedule(np.array(r["u"]), n_passes).describe(limits),
                        **{f"mean_{k}": r[f"mean_{k}"] if k != "return" else r["mean_return"] for k in PARTS},
                        "score": r["score"],
                        "score_of_means_vs_this_run_impulse": r["score_of_means_vs_this_run_impulse"],
                        "returns": [p["return"] for p in r["per_seed"]],
                        "spilled_kg": [p["spilled_kg"] for p in r["per_seed"]],
                    }
                    for label, r in ho.items()
                },
                "rows": str(args.rows) if args.rows else None,
                "runs": runs,
                "episodes_mujoco": mj,
                "mujoco": mujoco.__version__,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
