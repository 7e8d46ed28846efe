"""`hislo-train`: train a PPO or SAC agent on GentleDump from a zoo hyperparameter file.

    hislo-train --algo ppo                                   # on the fast tier: configs/train/ppo_fast.yaml
    hislo-train --algo ppo --env full                        # on the full env: configs/train/ppo.yaml
    hislo-train --algo sac --config my_sac.yaml --timesteps 20000 --run runs/sac-try
    hislo-eval --policy runs/ppo-seed0/best/best_model.zip   # evaluate like any policy
    hislo-train --resume runs/ppo-seed0                      # continue a stopped run

Ctrl-C or SIGTERM saves the run's state (model, normalisation statistics, SAC's replay
buffer, RNG) and stops with a one-line message (exit 130 / 143); the state is also
saved every --state-every-min minutes, so a killed run loses at most that much.
An existing run folder is never overwritten unless --overwrite is given.

Everything (models with their VecNormalize statistics, checkpoints, TensorBoard logs,
episodes.csv, evaluations, learning_curves.png and the resolved config.yaml) lands in
the run folder (default runs/<algo>-seed<seed>). See hislo_env/agents/training.py.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    from hislo_env.agents import training
    from hislo_env.evaluation.episode import usable_cores

    ap = argparse.ArgumentParser(
        prog="hislo-train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--algo", choices=training.ALGORITHMS)
    ap.add_argument(
        "--replot", metavar="RUN", help="only redraw RUN/learning_curves.png (with --baseline lines)"
    )
    ap.add_argument(
        "--baseline",
        action="append",
        default=[],
        metavar="NAME=EVAL.json",
        help="with --replot: a horizontal line per hislo-eval JSON (mean return, seat VDV, loading time)",
    )
    ap.add_argument("--out", help="with --replot: where to write the plot (default RUN/learning_curves.png)")
    ap.add_argument(
        "--config",
        help="zoo hyperparameter YAML (default: the embedded configs/train/<algo>.yaml, "
        "<algo>_fast.yaml with --env fast)",
    )
    ap.add_argument("--run", help="run folder (default runs/<algo>-seed<seed>)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timesteps", type=int, help="override n_timesteps of the config")
    ap.add_argument("--n-envs", type=int, help=f"override n_envs (this machine has {usable_cores()} cores)")
    ap.add_argument(
        "--eval-freq", type=int, default=10_000, help="environment steps between held-out evaluations"
    )
    ap.add_argument("--eval-episodes", type=int, default=3)
    ap.add_argument(
        "--checkpoint-freq", type=int, default=20_000, help="environment steps between kept checkpoints"
    )
    ap.add_argument(
        "--state-every-min",
        type=float,
        default=5.0,
        help="minutes of wall time between saves of the resumable state",
    )
    ap.add_argument(
        "--resume", metavar="RUN", help="continue the stopped run in folder RUN from its saved state"
    )
    ap.add_argument(
        "--env",
        choices=("full", "fast"),
        default="fast",
        help="fast (default): the reduced-order tier's batched vector env (same contract; minutes, "
        "evaluate the model on the full env with hislo-eval); full: GentleDump itself (MuJoCo "
        "contacts, one process per env; hours)",
    )
    ap.add_argument(
        "--preference",
        nargs=2,
        type=float,
        metavar=("LOW", "HIGH"),
        help="preference-conditioned: each episode draws its time cost per second log-uniformly in "
        "[LOW, HIGH] and the agent observes it (hislo_env.envs.preference)",
    )
    ap.add_argument(
        "--randomize",
        metavar="SPEC",
        help="domain randomisation: every episode draws its conditions from SPEC (a name of "
        "configs/randomize/, e.g. material, or a YAML path); the fast tier takes material and payload only",
    )
    ap.add_argument(
        "--fast",
        metavar="CONFIG",
        help="the fast tier's config (a name of configs/fast/, e.g. logistic_spill, or a YAML path; "
        "--env fast only; default: GentleDumpFast-v2's own)",
    )
    ap.add_argument(
        "--init-from",
        metavar="MODEL",
        help="fine-tune: start from this model's weights and statistics (e.g. one trained on the fast "
        "tier, continued with --env full); the config's network must match it",
    )
    ap.add_argument("--overwrite", action="store_true", help="delete an existing run folder and start over")
    ap.add_argument("--no-subproc", action="store_true", help="DummyVecEnv instead of SubprocVecEnv")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--verbose", type=int, default=0)
    args = ap.parse_args(argv)
    if args.replot:
        return replot(args)
    if args.resume:
        return resume(args, ap)
    if not args.algo:
        ap.error("--algo is required")

    config = Path(args.config) if args.config else training.default_config(args.algo, args.env)
    try:
        hp = training.load_hyperparameters(config, args.algo, training.hyperparameter_ids(args.env))
    except (ValueError, FileNotFoundError) as err:
        print(f"hislo-train: {err}", file=sys.stderr)
        return 2
    _check_positive(args, ap)
    if args.init_from:
        try:
            training.check_init_from(args.init_from, args.algo)
        except training.InitFromError as err:
            print(f"hislo-train: {err}", file=sys.stderr)
            return 2
    if args.randomize:
        from hislo_env.config import conditions as conditions_lib
        from hislo_env.config.loader import ConfigError

        try:
            spec = conditions_lib.randomization_spec(args.randomize)
            if args.env == "fast":
                from hislo_env.envs.gentle_dump_fast import check_fast_spec

                check_fast_spec(spec)
        except (ConfigError, ValueError) as err:
            print(f"hislo-train: --randomize: {err}", file=sys.stderr)
            return 2
    if args.fast is not None:
        from hislo_env.config import loader
        from hislo_env.config.loader import ConfigError

        if args.env != "fast":
            ap.error(f"--fast {args.fast}: the fast tier's config applies to --env fast only")
        try:
            loader.load("fast", args.fast)
        except (ConfigError, FileNotFoundError, ValueError) as err:
            print(f"hislo-train: --fast: {err}", file=sys.stderr)
            return 2
    if args.preference is not None and not 0.0 < args.preference[0] < args.preference[1]:
        ap.error(f"--preference needs 0 < LOW < HIGH, got {args.preference}")
    run = Path(args.run or f"runs/{args.algo}-seed{args.seed}")
    if run.exists() and any(run.iterdir()):
        if not args.overwrite:
            print(
                f"hislo-train: {run} already holds a run; continue it with --resume "
                f"{run}, choose another --run, or pass --overwrite to delete it",
                file=sys.stderr,
            )
            return 2
        if not ((run / "config.yaml").is_file() or (run / training.STATE_DIR).is_dir()):
            print(
                f"hislo-train: --overwrite: {run} is not a hislo-train "
                "run folder (no config.yaml): not deleting it",
                file=sys.stderr,
            )
            return 2
        shutil.rmtree(run)
    print(
        f"training {args.algo.upper()} on {training.ENV_ID if args.env == 'full' else training.FAST_ENV_ID}"
        + (f" (time price {args.preference[0]:g}-{args.preference[1]:g} per s)" if args.preference else "")
        + (f" (conditions drawn from {args.randomize})" if args.randomize else "")
        + (f" (fast tier config {args.fast})" if args.fast else "")
        + f" from {config} into {run}/ "
        f"({args.timesteps or hp.n_timesteps} steps, {args.n_envs or hp.n_envs} envs, seed {args.seed})"
    )
    steps, envs = args.timesteps or hp.n_timesteps, args.n_envs or hp.n_envs
    if hp.algo == "ppo" and "n_steps" in hp.algo_kwargs:
        rollout = int(hp.algo_kwargs["n_steps"]) * envs
        if steps % rollout:
            print(
                f"  PPO collects whole rollouts of n_steps x n_envs = {rollout} steps: it stops at "
                f"{-(-steps // rollout) * rollout} steps, the first whole rollout past {steps}"
            )
    return _run(
        args,
        run,
        hp,
        seed=args.seed,
        timesteps=args.timesteps,
        n_envs=args.n_envs,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        resume=False,
        tier=args.env,
        preference=tuple(args.preference) if args.preference else None,
        init_from=args.init_from,
        randomize=args.randomize,
        fast_config=args.fast,
    )


def _check_positive(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq", "state_every_min"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            ap.error(f"--{name.replace('_', '-')} must be > 0, got {value}")


def resume(args: argparse.Namespace, ap: argparse.ArgumentParser) -> int:
    from hislo_env.agents import training

    run = Path(args.resume)
    try:
        settings = training.resume_settings(run)
    except (ValueError, FileNotFoundError) as err:
        print(f"hislo-train: {err}", file=sys.stderr)
        return 2
    _check_positive(args, ap)
    state = json.loads((training.find_state(run) / "state.json").read_text())
    timesteps = args.timesteps or settings["timesteps"]
    print(f"resuming {settings['hp'].algo.upper()} in {run}/ at step {state['num_timesteps']} of {timesteps}")
    return _run(
        args,
        run,
        settings["hp"],
        seed=settings["seed"],
        timesteps=timesteps,
        n_envs=settings["n_envs"],
        eval_freq=settings["eval_freq"],
        eval_episodes=settings["eval_episodes"],
        checkpoint_freq=settings["checkpoint_freq"],
        resume=True,
        tier=settings["tier"],
        preference=settings["preference"],
        randomize=settings["randomize"],
        fast_config=settings["fast_config"],
    )


def _record_cost(run: Path, start: int, steps: int, wall_s: float, load_start: float | None) -> None:
    """Add this invocation (env steps ``start`` to ``steps``) to ``run/training_cost.json``:
    env steps, wall time, steps/s, the machine's cores and its load (a shared machine runs
    slower: the load says how shared). Steps an interrupted invocation made after its last
    saved state are played again on resume and counted again, as they cost again."""
    import platform

    path = run / "training_cost.json"
    cost = json.loads(path.read_text()) if path.is_file() else {"invocations": []}
    cost["invocations"].append(
        {
            "steps_from": int(start),
            "steps_to": int(steps),
            "wall_s": float(wall_s),
            "load_average_1min_start": load_start,
            "load_average_1min_end": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        }
    )
    cost["env_steps"] = int(steps)
    cost["wall_s"] = float(sum(i["wall_s"] for i in cost["invocations"]))
    played = sum(i["steps_to"] - i["steps_from"] for i in cost["invocations"])
    cost["env_steps_played"] = int(played)
    cost["env_steps_per_s"] = played / cost["wall_s"] if cost["wall_s"] > 0 else None
    cost["cpu_count"] = os.cpu_count()
    cost["cpu"] = platform.processor() or platform.machine()
    path.write_text(json.dumps(cost, indent=1) + "\n")


def _run(args: argparse.Namespace, run: Path, hp, **kwargs) -> int:
    from hislo_env.agents import training

    start = 0
    if kwargs.get("resume") and (state := training.find_state(run)) is not None:
        start = int(json.loads((state / "state.json").read_text())["num_timesteps"])
    t0 = time.perf_counter()
    load_start = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    try:
        result = training.train(
            hp,
            run,
            subproc=not args.no_subproc,
            progress_bar=not args.no_progress,
            verbose=args.verbose,
            state_every_s=60.0 * args.state_every_min,
            **kwargs,
        )
    except KeyboardInterrupt:
        # Before training started (envs being built) or a second Ctrl-C: nothing new saved.
        state = training.find_state(run)
        saved = f"the last saved state is in {state}/" if state else "no state was saved"
        print(f"hislo-train: interrupted; {saved}", file=sys.stderr)
        return 130
    except training.InitFromError as err:
        print(f"hislo-train: {err}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    _record_cost(run, start, result.num_timesteps, wall, load_start)
    if result.interrupted_by is not None:
        print(
            f"hislo-train: {result.interrupted_by} after {wall / 60:.1f} min: "
            f"state at step {result.num_timesteps} saved in {run / training.STATE_DIR}/; "
            f"continue with: hislo-train --resume {run}",
            file=sys.stderr,
        )
        return 130 if result.interrupted_by == "SIGINT" else 143
    print(
        f"done in {wall / 60:.1f} min ({result.num_timesteps} steps): final model {result.model}, best on "
        f"held-out seeds {run / 'best' / 'best_model.zip'}, learning curves {run / 'learning_curves.png'}"
    )
    # The test seeds (hislo-eval's default 1000-1019) are disjoint from the model-selection
    # seeds of the EvalCallback (EVAL_SEED_OFFSET + seed + i), so the score is not biased.
    print(f"evaluate: hislo-eval --policy {run / 'best' / 'best_model.zip'} --episodes 20 --seed {TEST_SEED}")
    return 0


TEST_SEED = 1000  # hislo-eval's default first seed: the held-out test episodes


def replot(args: argparse.Namespace) -> int:

    from hislo_env.agents import training

    baselines = {}
    for spec in args.baseline:
        name, sep, path = spec.partition("=")
        if not sep:
            print(f"hislo-train: --baseline expects NAME=EVAL.json, got {spec!r}", file=sys.stderr)
            return 2
        summary = json.loads(Path(path).read_text())["summary"]
        baselines[name] = {
            "episode_return": summary["total_reward"]["mean"],
            "seat_vdv_total": summary["seat_vdv_total"]["mean"],
            "cycle_time_s": summary["cycle_time_s"]["mean"],
        }
    out = Path(args.out or Path(args.replot) / "learning_curves.png")
    training.plot_learning_curves(args.replot, out, baselines)
    print(f"learning curves plotted to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
