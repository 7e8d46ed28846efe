"""hislo-fit-fast: fit the fast tier's load-model parameters to full-env episodes.

The full env's episodes (rows of `hislo_env.evaluation.fidelity.summary`, kept as JSON
lines by ``bench/fidelity_gap.py``) of the fit seeds are replayed on the fast tier (one
batch, same policies and seeds) and the parameters minimise, by Nelder-Mead
(scipy.optimize), the mean over policies of the squared relative differences of the
policies' means of seat VDV (total), seat a_w z, loading time (weight 4), the peak bed
force (weight 0.25) and spillage (relative to the mean spillage, weight 0.1) (`loss`).
The contact time constants are the full env's own and are not fitted by default. The
fitted parameters are written with their provenance (seeds, policies, loss, MuJoCo
version, command) to a ``configs/fast`` YAML; the held-out comparison is
``bench/fidelity_gap.py``'s.

    hislo-fit-fast --rows docs/results/fidelity_full_rows.jsonl --seeds 100 101 102 103 \\
        --out configs/fast/default.yaml

``--spill`` fits the spill model instead, per lump (`hislo_env.evaluation.spill_study`): the
full env's episodes of the fit seeds are run with their lumps traced (kept as JSON lines in
``--traces``; episodes already there are not run again) and the logistic model's
coefficients, by maximum likelihood, are written to the config with their standard errors:

    hislo-fit-fast --spill --start logistic_spill --seeds 100 101 102 103 104 105 106 107 \\
        --out configs/fast/logistic_spill.yaml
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

# name: (lower, upper), the physically defensible range a parameter is fitted in (mapped to
# (-inf, inf) for the optimiser)
BOUNDS = {
    "steel_timeconst_s": (0.002, 0.03),
    "material_timeconst_s": (0.005, 0.08),
    "restitution": (0.0, 0.8),
    "pile_repose_deg": (25.0, 45.0),
    "spill_per_mps": (0.0, 0.05),
    "door_throughput_kg_per_s": (15000.0, 50000.0),
    "roll_accel_mps2": (-4.0, 4.0),
    "slope_speed_fraction": (0.0, 5.0 / 7.0),
}
# Fitted by default. The contact time constants are not: they are the full env's own
# (the material's MuJoCo solref time constants on steel and on material), which the
# fast tier's pulses reproduce (a critically damped contact); fitted on 4 seeds they
# drifted to whatever traded the peak force against the seat measures, and the peak force
# then missed on the held-out seeds (docs/environment.md, "Fast tier").
# (the logistic spill model, spill_model: logistic, has its own fit, per lump: --spill; with it,
# leave spill_per_mps out of --fit)
DEFAULT_FIT = ("restitution", "pile_repose_deg", "spill_per_mps", "door_throughput_kg_per_s")
SPILL_FIELDS = (
    "spill_logit_intercept",
    "spill_logit_per_body_t",
    "spill_logit_per_forward_m",
    "spill_logit_per_radius_m",
)


def _to_free(values: dict, names: tuple[str, ...]) -> np.ndarray:
    out = []
    for name in names:
        lo, hi = BOUNDS[name]
        p = (values[name] - lo) / (hi - lo)
        p = min(max(p, 1e-4), 1 - 1e-4)
        out.append(np.log(p / (1 - p)))
    return np.array(out)


def _from_free(x: np.ndarray, names: tuple[str, ...]) -> dict:
    return {
        name: float(BOUNDS[name][0] + (BOUNDS[name][1] - BOUNDS[name][0]) / (1.0 + np.exp(-v)))
        for name, v in zip(names, x, strict=True)
    }


def loss(full: list[dict], fast: list[dict], vdv_z_weight: float = 0.0) -> float:
    """The mean over policies of the squared relative errors of the policy's means over the
    seeds: seat VDV (total), seat a_w z, loading time (weight 4), the peak bed force
    (weight 0.25: its goal is twice as wide) and spillage (relative to the mean spillage,
    weight 0.1). Policy means, not episodes: the two tiers draw their lumps differently, so
    episode by episode they differ by a scatter no parameter removes (the bench's "floor"),
    and a squared relative error per episode is smallest below the truth (it divides by
    the full env's own value), which biased the earlier fits low. ``vdv_z_weight`` adds the
    seat's VDV z: with the total, it says how the exposure splits between the vertical and
    the horizontal axes (the slope landing's fit)."""
    key = {(r["policy"], r["seed"]): r for r in fast}
    spill_scale = max(np.mean([a["spilled_kg"] for a in full]), 1.0)
    weights = {
        "seat_vdv_total": 1.0,
        "seat_aw_z_mps2": 1.0,
        "loading_time_s": 4.0,
        "bed_force_peak_n": 0.25,
    }
    if vdv_z_weight:
        weights["seat_vdv_z"] = float(vdv_z_weight)
    terms = []
    for policy in sorted({a["policy"] for a in full}):
        a_rows = [a for a in full if a["policy"] == policy]
        b_rows = [key[(a["policy"], a["seed"])] for a in a_rows]
        a_mean = {k: float(np.mean([r[k] for r in a_rows])) for k in [*weights, "spilled_kg"]}
        b_mean = {k: float(np.mean([r[k] for r in b_rows])) for k in [*weights, "spilled_kg"]}
        term = sum(w * ((b_mean[k] - a_mean[k]) / a_mean[k]) ** 2 for k, w in weights.items())
        term += 0.1 * ((b_mean["spilled_kg"] - a_mean["spilled_kg"]) / spill_scale) ** 2
        terms.append(term)
    return float(np.mean(terms))


HEADER = "# GentleDumpFast-v2: the fast tier's parameters, written by hislo-fit-fast (see provenance).\n"


def fit_spill(args, argv) -> int:
    """``--spill``: the spill model's logistic coefficients from the full env's lump traces."""
    import mujoco
    import yaml

    from hislo_env.config import loader
    from hislo_env.evaluation import fidelity, spill_study

    specs = [spec for _, spec in fidelity.POLICY_SET]
    t0 = time.perf_counter()
    traces = spill_study.collect(args.traces, specs, args.seeds, progress=not args.no_progress)
    X, y = spill_study.design(traces)
    fit = spill_study.fit_logistic(X, y)
    Xi, yi = spill_study.design(traces, spill_study.ALL_FEATURES)
    with_impact = spill_study.fit_logistic(Xi, yi)
    names = ("intercept", *spill_study.FEATURES)
    print(
        f"spill model: {fit['n_lumps']} lumps of {len(traces)} full-env episodes "
        f"({len(specs)} policies x seeds {' '.join(map(str, args.seeds))}), {fit['n_spilled']} spilled"
    )
    for name, b, se in zip(names, fit["coef"], fit["se"], strict=True):
        print(f"  {name:12s} {b:+9.4f} +- {se:.4f}")
    print(f"  -log-likelihood {fit['nll']:.1f} (intercept alone {fit['nll_intercept_only']:.1f})")
    b_v, se_v = with_impact["coef"][-1], with_impact["se"][-1]
    print(
        f"  with the impact speed as well: {b_v:+.4f} +- {se_v:.4f} per m/s "
        f"(-log-likelihood {with_impact['nll']:.1f})"
    )
    start, sources = loader.load_with_sources("fast", args.start)
    # (the fields the start sets: a field it leaves at the schema's default has no source to cite)
    final = start.model_dump(exclude_unset=True)
    final.pop("provenance", None)
    final.update(dict(zip(SPILL_FIELDS, fit["coef"], strict=True)))
    final.update(spill_model="logistic", spill_fraction=0.0, spill_per_mps=0.0)
    prov = dict(start.provenance)
    prov["spill_fit"] = (
        f"hislo-fit-fast {' '.join(argv if argv is not None else sys.argv[1:])}: {fit['n_lumps']} lumps "
        f"({fit['n_spilled']} spilled) of {len(traces)} full-env episodes, "
        f"seeds {' '.join(map(str, args.seeds))}; "
        "standard errors "
        + ", ".join(f"{n} {se:.3g}" for n, se in zip(names, fit["se"], strict=True))
        + f"; impact speed, if added: {b_v:+.3f} +- {se_v:.3f} per m/s; MuJoCo {mujoco.__version__}; "
        f"{time.strftime('%Y-%m-%d')}; {time.perf_counter() - t0:.0f} s"
    )
    final["provenance"] = prov
    if args.out:
        sources = dict(sources)
        for field in SPILL_FIELDS:
            sources[field] = (
                f"fitted per lump by hislo-fit-fast --spill (logistic, maximum likelihood) to the full env's "
                f"lump traces (seeds {' '.join(map(str, args.seeds))}, {args.traces})"
            )
        sources["spill_model"] = (
            "the per-lump logistic fit to the full env's lump traces (hislo-fit-fast --spill; "
            'docs/environment.md, "What spills"): an option of GentleDumpFast-v2 '
            '(gym.make(..., fast="logistic_spill")), not its default: agents trained with it '
            "transferred worse to the full env (docs/training.md)"
        )
        sources["spill_fraction"] = sources["spill_per_mps"] = "unused (spill_model logistic)"
        loader.validate("fast", final, where=str(args.out))
        header = (
            "# The fast tier with the logistic spill model (an option of GentleDumpFast-v2), "
            "written by hislo-fit-fast (see provenance).\n"
        )
        args.out.write_text(
            header + yaml.safe_dump({**final, "sources": sources}, sort_keys=False, width=120)
        )
        print(f"wrote {args.out}")
    return 0


def main(argv=None) -> int:
    import yaml
    from scipy.optimize import minimize

    from hislo_env.config import loader
    from hislo_env.evaluation import fidelity

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=Path, default=Path("docs/results/fidelity_full_rows.jsonl"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103])
    ap.add_argument("--start", default="default", help="fast config to start from (name or path)")
    ap.add_argument("--out", type=Path, default=None, help="YAML to write (default: print only)")
    ap.add_argument("--max-evals", type=int, default=80)
    ap.add_argument(
        "--fit",
        nargs="+",
        choices=sorted(BOUNDS),
        default=None,
        metavar="NAME",
        help=f"parameters to fit (default: {' '.join(DEFAULT_FIT)}, less door_throughput_kg_per_s with a "
        "placement door); the others keep the start's values",
    )
    ap.add_argument(
        "--spill",
        action="store_true",
        help="fit the spill model per lump to the full env's lump traces instead (--traces)",
    )
    ap.add_argument(
        "--traces",
        type=Path,
        default=Path("docs/results/spill_traces.jsonl"),
        help="JSON lines of full-env episodes with their lumps traced (--spill; missing ones are run)",
    )
    ap.add_argument(
        "--vdv-z-weight",
        type=float,
        default=0.0,
        help="weight of the seat's VDV z in the loss (default 0: the total only)",
    )
    ap.add_argument(
        "--loss-only",
        action="store_true",
        help="print the start config's loss on the fit seeds and its comparison, fit nothing",
    )
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    if args.spill:
        return fit_spill(args, argv)
    if not args.rows.exists():
        ap.error(
            f"--rows {args.rows}: no such file (run bench/fidelity_gap.py --tier full --seeds ... first)"
        )
    rows = [json.loads(line) for line in args.rows.read_text().splitlines() if line.strip()]
    full = [r for r in rows if r["seed"] in set(args.seeds)]
    specs = sorted({r["policy"] for r in full})
    have = {(r["policy"], r["seed"]) for r in full}
    missing = [(s, k) for s in specs for k in args.seeds if (s, k) not in have]
    if not full or missing:
        ap.error(f"--rows {args.rows} lacks full-env episodes of the fit: {missing[:5] or 'all of them'}")
    start, sources = loader.load_with_sources("fast", args.start)
    if args.fit is None:
        # the placement door lets out what the stream clears: its throughput is no parameter
        unused = {"door_throughput_kg_per_s"} if start.door_model == "placement" else set()
        args.fit = [n for n in DEFAULT_FIT if n not in unused]
    names = tuple(dict.fromkeys(args.fit))
    if start.door_model == "placement" and "door_throughput_kg_per_s" in names:
        ap.error(
            f"--fit door_throughput_kg_per_s: --start {args.start} has door_model = 'placement', whose door "
            "lets out what the stream clears and does not use it (leave it out of --fit)"
        )
    # (the fields the start sets: a field it leaves at the schema's default has no source to cite)
    base = start.model_dump(exclude_unset=True)
    history = []
    t0 = time.perf_counter()

    def objective(x: np.ndarray) -> float:
        params = {**base, **_from_free(x, names)}
        params.pop("provenance", None)
        fast = fidelity.run_fast_batch(specs, args.seeds, fast=params)
        value = loss(full, fast, args.vdv_z_weight)
        history.append(value)
        print(
            f"eval {len(history):3d}  loss {value:.5f}  "
            + "  ".join(f"{k}={v:.4g}" for k, v in _from_free(x, names).items()),
            file=sys.stderr,
        )
        return value

    if args.loss_only:
        params = {k: v for k, v in base.items() if k != "provenance"}
        fast_rows = fidelity.run_fast_batch(specs, args.seeds, fast=params)
        print(fidelity.format_comparison(fidelity.compare(full, fast_rows)))
        print(
            f"loss of {args.start} on seeds {' '.join(map(str, args.seeds))} "
            f"(seat VDV z weight {args.vdv_z_weight:g}): {loss(full, fast_rows, args.vdv_z_weight):.5f}"
        )
        return 0
    x0 = _to_free(base, names)
    first = objective(x0)
    # A simplex of one logit unit per parameter: the start's own 5 % would barely move
    # parameters that start near a bound (spillage at 0).
    simplex = np.vstack([x0] + [x0 + np.eye(len(x0))[i] for i in range(len(x0))])
    res = minimize(
        objective,
        x0,
        method="Nelder-Mead",
        options={"maxfev": args.max_evals, "xatol": 1e-3, "fatol": 1e-5, "initial_simplex": simplex},
    )
    fitted = _from_free(res.x, names)
    final = {**base, **fitted}
    final.pop("provenance", None)
    fast_rows = fidelity.run_fast_batch(specs, args.seeds, fast=final)
    cmp = fidelity.compare(full, fast_rows)
    import mujoco

    final["provenance"] = {
        "command": "hislo-fit-fast " + " ".join(argv if argv is not None else sys.argv[1:]),
        "fit_seeds": " ".join(map(str, args.seeds)),
        "policies": "; ".join(specs),
        "fitted": ", ".join(names),
        "loss": f"{res.fun:.5f} (start {first:.5f}, {len(history)} evaluations, "
        f"{time.perf_counter() - t0:.0f} s)",
        "fit_errors": ", ".join(
            f"{k} {v['mean_abs_rel_error'] * 100:.1f} %" for k, v in cmp["metrics"].items() if k != "return"
        ),
        "mujoco": mujoco.__version__,
        "date": time.strftime("%Y-%m-%d"),
    }
    if "spill_fit" in start.provenance:  # the spill model's own fit (--spill) is kept
        final["provenance"]["spill_fit"] = start.provenance["spill_fit"]
    print(fidelity.format_comparison(cmp))
    print("fitted: " + ", ".join(f"{k} = {v:.4g}" for k, v in fitted.items()))
    if args.out:
        sources = dict(sources)
        for name in names:
            lo, hi = BOUNDS[name]
            sources[name] = (
                f"fitted by hislo-fit-fast to full-env episodes (seeds {final['provenance']['fit_seeds']}), "
                f"bounded to [{lo:g}, {hi:g}]"
            )
        loader.validate("fast", final, where=str(args.out))
        args.out.write_text(
            HEADER + yaml.safe_dump({**final, "sources": sources}, sort_keys=False, width=120)
        )
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
