"""What makes a lump spill in the full env: the study behind the fast tier's spill model.

Reads the full env's lump traces (``hislo-fit-fast --spill`` runs and keeps them:
docs/results/spill_traces.jsonl) and reports, for every lump the env woke:

- where the spilled ones left the body (over the tail, over a side, onto the ground) and
  in which pass;
- the spilled fraction of the mass in bins of each feature (material in the body, landing
  point forward of the payload's centre, radius, impact speed), with the fitted model's
  prediction for the same lumps beside it;
- the per-lump logistic fits: the fast tier's model (body, forward, radius) and the same
  with the impact speed added (its coefficient says whether a gentler drop spills less);
- the policies' mean spillage per episode, and what the model expects of the same lumps;
- whether the policy changes the spillage at all: the full env's episodes of the 9
  policies on the seeds they share (``--rows``, the fidelity benches' full-env rows), tested
  for a difference between policies (`spill_study.policy_effect`), and each trained agent's
  evaluation (``--evals``) against the scripted policies on the same seeds
  (`spill_study.against_scripted`), with what the fast tier said of the same agent.

    python bench/spill_mechanism.py [--traces docs/results/spill_traces.jsonl]
        [--json docs/results/spill_mechanism.json] [--txt docs/results/spill_mechanism.txt]
        [--figure docs/figures/spill_mechanism.png]
        [--rows docs/results/fidelity_full_rows.jsonl] [--evals docs/results/*_seed*.json]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np

from hislo_env.config import loader
from hislo_env.evaluation import spill_study
from hislo_env.evaluation.results import write_json
from hislo_env.simulation.spill import spill_probability

EDGES = {
    "body_t": [0, 40, 80, 100, 120, 140, 160, 180, 220],
    "forward_m": [-3, -2, -1.5, -1, -0.5, 0, 0.5, 1, 3],
    "radius_m": [0, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0],
    "impact_mps": [0, 3, 5, 7, 9, 11, 15],
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--traces", type=Path, default=Path("docs/results/spill_traces.jsonl"))
    ap.add_argument(
        "--fast", default="logistic_spill", help="the fast tier's config whose logistic model is compared"
    )
    ap.add_argument(
        "--rows",
        type=Path,
        default=Path("docs/results/fidelity_full_rows.jsonl"),
        help="full-env episode rows (JSON lines: policy, seed, spilled_kg): the test of the policy's effect",
    )
    ap.add_argument(
        "--evals",
        type=Path,
        nargs="*",
        default=[],
        help="hislo-eval JSON files (trained agents) to compare with the scripted policies on the same seeds",
    )
    ap.add_argument("--json", type=Path)
    ap.add_argument("--txt", type=Path)
    ap.add_argument("--figure", type=Path)
    args = ap.parse_args(argv)
    traces = spill_study.read(args.traces)
    X, y = spill_study.design(traces, spill_study.ALL_FEATURES)
    mass = np.concatenate([np.asarray(t["lumps"]["mass_kg"], dtype=float) for t in traces if t["lumps"]])
    fit = spill_study.fit_logistic(X[:, :3], y)
    fit_v = spill_study.fit_logistic(X, y)
    fast = loader.load("fast", args.fast)
    coef = (
        fast.spill_logit_intercept,
        fast.spill_logit_per_body_t,
        fast.spill_logit_per_forward_m,
        fast.spill_logit_per_radius_m,
    )
    p_model = spill_probability(coef, X[:, 0] * 1000.0, X[:, 1], X[:, 2])
    lines = [
        f"full-env lump traces: {len(traces)} episodes, {len(y)} lumps, {int(y.sum())} spilled "
        f"({(mass * y).sum() / mass.sum() * 100:.2f} % of the mass); MuJoCo {mujoco.__version__}",
        "",
    ]
    # where and when
    where, by_pass, pass_mass = defaultdict(float), defaultdict(float), defaultdict(float)
    for t in traces:
        c = t["lumps"]
        for m, o, pt, pi in zip(c["mass_kg"], c["outcome"], c["spill_point_m"], c["pass_index"], strict=True):
            pass_mass[pi] += m
            if o != "spilled":
                continue
            by_pass[pi] += m
            sx, sy, sz = pt
            key = "ground" if sz < 0.5 else ("side" if abs(sy) > 2.5 else ("tail" if sx < 0.0 else "front"))
            where[key] += m
    total = sum(where.values()) or 1.0
    lines.append(
        "where the spilled mass left the body: "
        + ", ".join(f"{k} {where[k] / total * 100:.0f} %" for k in ("tail", "side", "front", "ground"))
    )
    lines.append(
        "spilled fraction of each pass's mass: "
        + ", ".join(f"pass {k + 1} {by_pass[k] / pass_mass[k] * 100:.2f} %" for k in sorted(pass_mass))
    )
    lines.append("")
    bins = {}
    for j, name in enumerate(spill_study.ALL_FEATURES):
        # the same bins of the observed outcomes and of the model's probabilities
        observed = spill_study.binned(X, y, mass, j, EDGES[name])
        model = spill_study.binned(X, p_model, mass, j, EDGES[name])
        rows = [
            {
                "from": o["from"],
                "to": o["to"],
                "lumps": o["lumps"],
                "observed": o["spilled_mass_fraction"],
                "model": m["spilled_mass_fraction"],
            }
            for o, m in zip(observed, model, strict=True)
        ]
        bins[name] = rows
        lines.append(f"{name:11s} bin          lumps  spilled mass: observed  model")
        lines += [
            f"{'':11s} [{r['from']:5g}, {r['to']:5g})  {r['lumps']:6d}  {r['observed'] * 100:14.2f} % "
            f"{r['model'] * 100:6.2f} %"
            for r in rows
        ]
    lines.append("")
    names = ("intercept", *spill_study.ALL_FEATURES)
    lines.append("logistic fit per lump (maximum likelihood), coefficient +- standard error:")
    for label, f in (("the fast tier's model", fit), ("with the impact speed", fit_v)):
        terms = ", ".join(
            f"{n} {b:+.4f} +- {se:.4f}" for n, b, se in zip(names, f["coef"], f["se"], strict=False)
        )
        lines.append(
            f"  {label}: {terms}; -log-likelihood {f['nll']:.1f} "
            f"(intercept alone {f['nll_intercept_only']:.1f})"
        )
    lines.append(f"  the configured model ({args.fast}): " + ", ".join(f"{c:+.4f}" for c in coef))
    lines.append("")
    per_policy, predicted = defaultdict(list), defaultdict(list)
    for t in traces:
        c = t["lumps"]
        per_policy[t["policy"]].append(t["row"]["spilled_kg"])
        p = spill_probability(
            coef, np.asarray(c["body_kg"]), np.asarray(c["forward_m"]), np.asarray(c["radius_m"])
        )
        predicted[t["policy"]].append(float((p * np.asarray(c["mass_kg"])).sum()))
    lines.append(
        "policy                                                       spilled t/episode (mean +- s.e.)"
        "   the model's expectation for the same lumps"
    )
    for k, v in per_policy.items():
        v = np.asarray(v) / 1000.0
        lines.append(
            f"{k[:60]:60s} {v.mean():6.2f} +- {v.std(ddof=1) / np.sqrt(len(v)):.2f}  (n {len(v)})"
            f"   {np.mean(predicted[k]) / 1000.0:6.2f}"
        )
    effect, trained = None, {}
    if args.rows and args.rows.exists():
        effect, trained = _policy_effect(args.rows, args.evals, lines)
    text = "\n".join(lines)
    print(text)
    if args.txt:
        args.txt.write_text(text + "\n")
    if args.json:
        write_json(
            args.json,
            {
                "traces": str(args.traces),
                "episodes": len(traces),
                "lumps": int(len(y)),
                "spilled_lumps": int(y.sum()),
                "where_spilled_kg": dict(where),
                "spilled_fraction_by_pass": {
                    str(k + 1): by_pass[k] / pass_mass[k] for k in sorted(pass_mass)
                },
                "bins": bins,
                "fit": fit,
                "fit_with_impact_speed": fit_v,
                "features": list(spill_study.ALL_FEATURES),
                "configured_model": list(coef),
                "spilled_kg_per_policy": {k: list(v) for k, v in per_policy.items()},
                "model_expected_spilled_kg_per_policy": {k: list(v) for k, v in predicted.items()},
                "policy_effect": effect,
                "policy_effect_rows": str(args.rows),
                "trained_against_scripted": trained,
            },
        )
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 4, figsize=(15, 3.6), sharey=True)
        labels = {
            "body_t": "material in the body, t",
            "forward_m": "landing point forward of the payload centre, m",
            "radius_m": "lump radius, m",
            "impact_mps": "impact speed, m/s",
        }
        for ax, name in zip(axes, spill_study.ALL_FEATURES, strict=True):
            rows = bins[name]
            mid = [(r["from"] + r["to"]) / 2 for r in rows]
            ax.plot(mid, [100 * r["observed"] for r in rows], "o-", label="full env (observed)")
            ax.plot(mid, [100 * r["model"] for r in rows], "s--", label="fast tier's model")
            ax.set_xlabel(labels[name])
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("spilled share of the mass, %")
        axes[0].legend()
        fig.suptitle(f"What spills in the full env ({len(y)} lumps of {len(traces)} episodes)")
        fig.tight_layout()
        fig.savefig(args.figure, dpi=120)
        print(f"wrote {args.figure}")
    return 0


def _policy_effect(rows_path: Path, evals: list[Path], lines: list[str]) -> tuple[dict, dict]:
    """The test of the policy's effect on the full env's spillage (appends its lines)."""
    scripted: dict[str, dict[int, float]] = defaultdict(dict)
    for r in spill_study.read(rows_path):
        scripted[r["policy"]][int(r["seed"])] = float(r["spilled_kg"])
    effect = spill_study.policy_effect(scripted)
    seeds = effect["seeds"]
    lines += [
        "",
        f"does the policy change the full env's spillage? {len(scripted)} policies on the {len(seeds)} "
        f"seeds they share ({rows_path}):",
    ]
    lines += [
        f"  {p[:60]:60s} {v['mean']:5.2f} +- {v['se']:.2f} t" for p, v in effect["per_policy_t"].items()
    ]
    lines.append(
        f"  all alike? Kruskal-Wallis p {effect['kruskal_p']:.2f}, Friedman (by seed) p "
        f"{effect['friedman_p']:.2f}, ANOVA p {effect['anova_p']:.2f}; an episode scatters by "
        f"{effect['pooled_sd_t']:.2f} t (sd), so these seeds resolve a difference of "
        f"{effect['resolvable_difference_t']:.2f} t between two policies"
    )
    trained = {}
    for path in evals:
        ev = json.loads(path.read_text())
        if "GentleDumpFast" in ev.get("env", "") or "episodes" not in ev:
            continue  # a fast-tier evaluation: read beside its full-env one below
        episodes = {int(e["seed"]): float(e["spilled_kg"]) for e in ev["episodes"]}
        try:
            cmp = spill_study.against_scripted(episodes, scripted)
        except ValueError:
            continue
        fast = path.with_name(path.stem + "_fast.json")
        if fast.exists():
            fe = json.loads(fast.read_text())["episodes"]
            cmp["fast_tier_mean_t"] = float(np.mean([e["spilled_kg"] for e in fe]) / 1000.0)
        trained[path.stem] = cmp
    if trained:
        lines.append("trained agents on the full env against the scripted policies' mean on the same seeds:")
        lines.append(
            f"  {'evaluation':32s} {'agent t':>8s} {'scripted t':>10s} {'difference t':>16s}"
            f" {'Wilcoxon p':>10s} {'fast tier t':>11s}"
        )
        for k, c in trained.items():
            fast_t = f"{c['fast_tier_mean_t']:11.2f}" if "fast_tier_mean_t" in c else f"{'':11s}"
            lines.append(
                f"  {k[:32]:32s} {c['mean_t']:8.2f} {c['scripted_mean_t']:10.2f} "
                f"{c['difference_t']:+8.2f} +- {c['difference_se_t']:.2f} {c['wilcoxon_p']:10.2f} {fast_t}"
            )
        d = np.array([c["difference_t"] for c in trained.values()])
        lines.append(
            f"  the {len(d)} evaluations' differences: mean {d.mean():+.2f} t, {int((d > 0).sum())} above "
            f"the scripted mean, {int(sum(c['wilcoxon_p'] < 0.05 for c in trained.values()))} with p < 0.05"
        )
    return effect, trained


if __name__ == "__main__":
    raise SystemExit(main())
