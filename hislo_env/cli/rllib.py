"""`hislo-rllib`: RLlib PPO on GentleDump through Ray, on this machine or on a cluster.

    hislo-rllib --iterations 20                       # local Ray, 2 env runners
    hislo-rllib --address auto --env-runners 32       # on a running Ray cluster
    hislo-rllib --env fast --fast slope_placement     # the fast tier (unbatched: one env per slot)

The env is registered with ``tune.register_env`` under ``ENV_NAME``; its creator takes
RLlib's env config dict (the keys of configs/env/gentle_dump.yaml) and builds the
env (with its configured TimeLimit) inside each env runner, so workers only need ``hislo_env``
installed. On a cluster: install ``hislo_env[distributed]`` (same versions) on every
node, start the head (``ray start --head``) and the workers
(``ray start --address HEAD:6379``), and run this command on the head with
``--address auto``; ``--env-runners`` sets how many env-runner actors (one CPU each)
collect samples in parallel. Checkpoints go to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hislo_env.agents.rllib_ppo import train
from hislo_env.config import loader


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="hislo-rllib", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--env-runners", type=int, default=2)
    ap.add_argument("--train-batch", type=int, default=2000, help="env steps per PPO iteration")
    ap.add_argument("--minibatch", type=int, default=250)
    ap.add_argument("--epochs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--address", help="Ray cluster address ('auto' on a cluster node); default: a local instance"
    )
    ap.add_argument(
        "--env-config", default="{}", help="JSON dict of GentleDump settings (e.g. '{\"n_passes\": 1}')"
    )
    ap.add_argument(
        "--env",
        choices=("full", "fast"),
        default="full",
        help="full: GentleDump-v2; fast: GentleDumpFast-v2 (one env per runner slot, not batched)",
    )
    ap.add_argument(
        "--fast", metavar="CONFIG", help="the fast tier's config (a name of configs/fast/; --env fast)"
    )
    ap.add_argument("--out", type=Path, default=Path("runs/rllib-ppo"))
    args = ap.parse_args(argv)
    if args.fast and args.env != "fast":
        ap.error("--fast needs --env fast")
    for name in ("iterations", "env_runners", "train_batch", "minibatch", "epochs"):
        if getattr(args, name) < 1 and not (name == "env_runners" and getattr(args, name) == 0):
            ap.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    try:
        env_config = json.loads(args.env_config)
        if not isinstance(env_config, dict):
            raise ValueError("expected a JSON object")
        loader.check_env_config(env_config)  # bad settings fail here, with the field named
        if args.fast:
            from hislo_env.envs.gentle_dump_fast import fast_config

            fast_config(args.fast)  # a bad name fails here too, not in an env runner
            env_config = {**env_config, "fast": args.fast}
    except ValueError as err:
        print(f"hislo-rllib: --env-config: {err}", file=sys.stderr)
        return 2
    train(
        args.iterations,
        args.out,
        args.address,
        env_config=env_config,
        tier=args.env,
        env_runners=args.env_runners,
        train_batch=args.train_batch,
        minibatch=min(args.minibatch, args.train_batch),
        epochs=args.epochs,
        seed=args.seed,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
