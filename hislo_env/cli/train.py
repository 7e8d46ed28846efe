"""`hislo-train`: train a PPO or SAC agent on GentleDump from a zoo hyperparameter file.

    hislo-train --algo ppo                                   # configs/train/ppo.yaml
    hislo-train --algo sac --config my_sac.yaml --timesteps 20000 --run runs/sac-try
    hislo-eval --policy runs/ppo-seed0/best/best_model.zip   # evaluate like any policy

Everything (models with their VecNormalize statistics, checkpoints, TensorBoard logs,
episodes.csv, evaluations, learning_curves.png and the resolved config.yaml) lands in
the run folder (default runs/<algo>-seed<seed>). See hislo_env/agents/training.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    from hislo_env.agents import training
    from hislo_env.evaluation.episode import usable_cores

    ap = argparse.ArgumentParser(prog="hislo-train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", choices=training.ALGORITHMS)
    ap.add_argument("--replot", metavar="RUN", help="only redraw RUN/learning_curves.png (with --baseline lines)")
    ap.add_argument("--baseline", action="append", default=[], metavar="NAME=EVAL.json",
                    help="with --replot: a horizontal line per hislo-eval JSON (mean return, seat VDV, loading time)")
    ap.add_argument("--out", help="with --replot: where to write the plot (default RUN/learning_curves.png)")
    ap.add_argument("--config", help="zoo hyperparameter YAML (default: the embedded configs/train/<algo>.yaml)")
    ap.add_argument("--run", help="run folder (default runs/<algo>-seed<seed>)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timesteps", type=int, help="override n_timesteps of the config")
    ap.add_argument("--n-envs", type=int, help=f"override n_envs (this machine has {usable_cores()} cores)")
    ap.add_argument("--eval-freq", type=int, default=10_000, help="environment steps between held-out evaluations")
    ap.add_argument("--eval-episodes", type=int, default=3)
    ap.add_argument("--checkpoint-freq", type=int, default=20_000)
    ap.add_argument("--no-subproc", action="store_true", help="DummyVecEnv instead of SubprocVecEnv")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--verbose", type=int, default=0)
    args = ap.parse_args(argv)
    if args.replot:
        return replot(args)
    if not args.algo:
        ap.error("--algo is required")

    config = Path(args.config) if args.config else training.default_config(args.algo)
    try:
        hp = training.load_hyperparameters(config, args.algo)
    except (ValueError, FileNotFoundError) as err:
        print(f"hislo-train: {err}", file=sys.stderr)
        return 2
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq"):
        value = getattr(args, name)
        if value is not None and value < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    run = Path(args.run or f"runs/{args.algo}-seed{args.seed}")
    print(f"training {args.algo.upper()} on {training.ENV_ID} from {config} into {run}/ "
          f"({args.timesteps or hp.n_timesteps} steps, {args.n_envs or hp.n_envs} envs, seed {args.seed})")  # fmt: skip
    t0 = time.perf_counter()
    final = training.train(hp, run, seed=args.seed, timesteps=args.timesteps, n_envs=args.n_envs, eval_freq=args.eval_freq,
                           eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq,
                           subproc=not args.no_subproc, progress_bar=not args.no_progress, verbose=args.verbose)  # fmt: skip
    wall = time.perf_counter() - t0
    print(f"done in {wall / 60:.1f} min: final model {final}, best on held-out seeds {run / 'best' / 'best_model.zip'}, "
          f"learning curves {run / 'learning_curves.png'}")  # fmt: skip
    # The test seeds (hislo-eval's default 1000-1019) are disjoint from the model-selection
    # seeds of the EvalCallback (EVAL_SEED_OFFSET + seed + i), so the score is not biased.
    print(f"evaluate: hislo-eval --policy {run / 'best' / 'best_model.zip'} --episodes 20 --seed {TEST_SEED}")
    return 0


TEST_SEED = 1000  # hislo-eval's default first seed: the held-out test episodes


def replot(args: argparse.Namespace) -> int:
    import json

    from hislo_env.agents import training

    baselines = {}
    for spec in args.baseline:
        name, sep, path = spec.partition("=")
        if not sep:
            print(f"hislo-train: --baseline expects NAME=EVAL.json, got {spec!r}", file=sys.stderr)
            return 2
        summary = json.loads(Path(path).read_text())["summary"]
        baselines[name] = {"episode_return": summary["total_reward"]["mean"], "seat_vdv_total": summary["seat_vdv_total"]["mean"],
                           "cycle_time_s": summary["cycle_time_s"]["mean"]}  # fmt: skip
    out = Path(args.out or Path(args.replot) / "learning_curves.png")
    training.plot_learning_curves(args.replot, out, baselines)
    print(f"learning curves plotted to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
