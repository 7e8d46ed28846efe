"""Shared command-line pieces: choosing a policy and its parameters."""

from __future__ import annotations

import argparse

from hislo_env.agents import POLICIES, make_policy


def add_policy_arguments(ap: argparse.ArgumentParser, default: str = "impulse") -> None:
    ap.add_argument("--policy", default=default, help=f"scripted policy ({', '.join(sorted(POLICIES))}) or a trained model .zip")
    ap.add_argument("--param", action="append", default=[], metavar="K=V", help="policy parameter, repeatable (e.g. rate_fraction=0.3)")
    add_model_arguments(ap)


def add_model_arguments(ap: argparse.ArgumentParser) -> None:
    """How a trained model .zip is loaded (hislo_env.agents.sb3_files)."""
    ap.add_argument("--trust-pickle", action="store_true",
                    help="let a model .zip or vecnormalize.pkl unpickle its objects (they can run code: only for files "
                         "from a trusted source); by default nothing is unpickled")  # fmt: skip
    ap.add_argument("--no-normalize", action="store_true",
                    help="the model was trained on raw observations (no VecNormalize statistics to look for)")


def parse_params(pairs: list[str]) -> dict[str, float]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"--param expects K=V, got {pair!r}")
        try:
            out[key] = float(value)
        except ValueError:
            raise ValueError(f"--param {key}: {value!r} is not a number") from None
    return out


def make_actor(policy: str, params: dict[str, float], trust_pickle: bool = False, no_normalize: bool = False):
    """A scripted policy by name, or a trained model from its ``.zip``."""
    if policy.endswith(".zip"):
        from hislo_env.agents.learned import LearnedPolicy

        if params:
            raise ValueError("--param does not apply to a trained model")
        return LearnedPolicy.load(policy, trust_pickle=trust_pickle, normalize=False if no_normalize else None)
    return make_policy(policy, **params)


def actor_from_args(args: argparse.Namespace):
    """The policy named on the command line (scripted, or a trained model)."""
    return make_actor(args.policy, parse_params(args.param), getattr(args, "trust_pickle", False), getattr(args, "no_normalize", False))


def actor_from_spec(spec: str, trust_pickle: bool = False, no_normalize: bool = False):
    """``NAME``, ``NAME:K=V,K=V`` or ``MODEL.zip`` (one value of a repeatable ``--policy``)."""
    name, _, rest = spec.partition(":") if not spec.endswith(".zip") else (spec, "", "")
    return make_actor(name, parse_params([p for p in rest.split(",") if p]), trust_pickle, no_normalize)
