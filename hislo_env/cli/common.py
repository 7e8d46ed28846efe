"""Shared command-line pieces: choosing a policy and its parameters."""

from __future__ import annotations

import argparse

from hislo_env.agents import POLICIES
from hislo_env.agents.specs import make_actor, parse_params


def add_policy_arguments(ap: argparse.ArgumentParser, default: str = "impulse") -> None:
    ap.add_argument(
        "--policy",
        default=default,
        help=f"scripted policy ({', '.join(sorted(POLICIES))}) or a trained model .zip",
    )
    ap.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="K=V",
        help="policy parameter, repeatable (e.g. rate_fraction=0.3)",
    )
    add_model_arguments(ap)


def add_model_arguments(ap: argparse.ArgumentParser) -> None:
    """How a trained model .zip is loaded (hislo_env.agents.sb3_files)."""
    ap.add_argument(
        "--trust-pickle",
        action="store_true",
        help="let a model .zip or vecnormalize.pkl unpickle its objects (they can run code: only for files "
        "from a trusted source); by default nothing is unpickled",
    )
    ap.add_argument(
        "--no-normalize",
        action="store_true",
        help="the model was trained on raw observations (no VecNormalize statistics to look for)",
    )


def actor_from_args(args: argparse.Namespace):
    """The policy named on the command line (scripted, or a trained model)."""
    return make_actor(
        args.policy,
        parse_params(args.param),
        getattr(args, "trust_pickle", False),
        getattr(args, "no_normalize", False),
    )


def site_rms_table(title: str, reference_columns: tuple[str, ...]):
    """A rich table of the operator sites' unweighted r.m.s. (model x, y, z), then the
    right-aligned ``reference_columns`` (the dissertation's ADAMS results, Table 6.8,
    Kumar's field data, Table 6.6, and comparisons, as each command labels them)."""
    from rich.table import Table

    table = Table(title=title)
    table.add_column("site")
    for column in (*(f"model {axis}" for axis in "xyz"), *reference_columns):
        table.add_column(column, justify="right")
    return table


def seeds_text(seeds: list[int]) -> str:
    """Seeds as a reader wants them: "seed 7", "seeds 1000-1019", or listed if not a range."""
    if not seeds:
        return "no episodes"
    if len(seeds) == 1:
        return f"seed {seeds[0]}"
    if list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"seeds {seeds[0]}-{seeds[-1]}"
    return "seeds " + ", ".join(map(str, seeds))


def check_against_env(actors, overrides: dict | None = None) -> None:
    """Refuse, before any episode runs, an actor whose door height the env configured with
    ``overrides`` would clip (its results would not say what it did): the env is built once
    to read its action ranges, which follow from the shovel and the truck."""
    from hislo_env.envs import make_gentle_dump

    env = make_gentle_dump(overrides)
    limits = env.unwrapped.action_limits
    env.close()
    for actor in actors:
        if hasattr(actor, "check_limits"):
            actor.check_limits(limits)
