"""Normalised scores on the full env's held-out seeds: 0 = impulse, 100 = the oracle of that
seed (`hislo_env.evaluation.scores`), averaged over the seeds, next to the raw return,
seat VDV and loading time, and for every policy whether a scripted policy dominates it
(lower seat VDV and shorter loading time at once, means over the same seeds). Reads what
the other runs wrote (no episode is run here):

- the reference: the shipped ``hislo_env/reference/score_reference_v2.json``, or with
  ``--write-reference`` made from ``--oracle`` (``hislo-oracle --refine-full N --json ...``)
  and written into the package first;
- the scripted benchmark policies: ``docs/results/fidelity_full_rows.jsonl``
  (``bench/fidelity_gap.py``);
- evaluation files of other policies (``hislo-eval --policy MODEL --episodes 20 --json ...``).

    python bench/normalised_scores.py --oracle docs/results/oracle_v2.json --write-reference
    python bench/normalised_scores.py --eval docs/results/ppo_fast_seed0.json ... \\
        --json docs/results/normalised_scores.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hislo_env.evaluation import scores
from hislo_env.evaluation.results import write_json

PACKAGED = Path(__file__).resolve().parents[1] / "hislo_env" / "reference" / scores.REFERENCE_FILE


def _rows(path: Path, seeds: set[int]) -> dict[str, dict[int, dict]]:
    out: dict[str, dict[int, dict]] = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if r["seed"] in seeds:
            out.setdefault(r["policy"], {})[r["seed"]] = {
                "return": r["return"],
                "seat_vdv_total": r["seat_vdv_total"],
                "loading_time_s": r["loading_time_s"],
            }
    return out


def _eval_file(path: Path, seeds: set[int]) -> tuple[str, dict[int, dict]]:
    d = json.loads(path.read_text())
    name = d["policy"]["name"]
    params = d["policy"].get("params") or {}
    if str(name).endswith(".zip"):  # "<run folder> (best|final)"
        model = Path(name)
        name = f"{model.parent.parent.name} ({model.parent.name})"
    if "time_cost_per_s" in params:
        name = f"{name}@{float(params['time_cost_per_s']):g}/s"
    return name, {
        e["seed"]: {
            "return": e["total_reward"],
            "seat_vdv_total": e["seat_vdv_total"],
            "loading_time_s": e["cycle_time_s"],
        }
        for e in d["episodes"]
        if e["seed"] in seeds
    }


def _markdown(table: list[dict], seeds: list[int], ref) -> str:
    imp = next(r for r in table if r["policy"] == "impulse")
    lines = [
        f"Full env, {len(seeds)} held-out seeds ({seeds[0]}-{seeds[-1]}), means; "
        "score: 0 = impulse, 100 = the oracle of each seed, mean ± std over the seeds; "
        "'> 100': seeds where the policy beat the oracle; "
        "'dominated by': scripted policies with both a lower seat VDV and a shorter loading time.",
        "",
        "| policy | score | score of the means | > 100 | return | seat VDV, m/s^1.75 | vs impulse "
        "| loading time, s | vs impulse | dominated by |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(table, key=lambda row: -row["normalised_score"]):
        vdv, t = r.get("seat_vdv_total"), r.get("loading_time_s")
        dom = r["dominated_by"]
        lines.append(
            f"| {r['policy']} | {r['normalised_score']:.0f} ± {r['normalised_score_std']:.0f} | "
            f"{r['normalised_score_of_means']:.0f} | {r['seeds_above_oracle']} | {r['return']:.2f} | "
            + (
                f"{vdv:.2f} | {100 * (vdv / imp['seat_vdv_total'] - 1):+.0f} % | "
                if vdv is not None and imp.get("seat_vdv_total")
                else "| | "
            )
            + (f"{t:.1f} | {100 * (t / imp['loading_time_s'] - 1):+.1f} % | " if t is not None else "| | ")
            + ("" if dom is None else (", ".join(dom) if dom else "none"))
            + " |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--oracle", type=Path, default=Path("docs/results/oracle_v2.json"))
    ap.add_argument(
        "--write-reference",
        action="store_true",
        help="make the score reference from --oracle and write it into the package (hislo_env/reference/)",
    )
    ap.add_argument("--rows", type=Path, default=Path("docs/results/fidelity_full_rows.jsonl"))
    ap.add_argument("--eval", type=Path, nargs="*", default=[])
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--markdown", type=Path, default=None, help="also write the table as Markdown")
    args = ap.parse_args(argv)
    import hislo_env

    if args.write_reference:
        orc = json.loads(args.oracle.read_text())
        command = (
            f"hislo-oracle --generations {orc['generations']} --popsize {orc['popsize']} "
            f"--refine-full {orc.get('refine_full_generations', 0)}"
        )
        ref = scores.reference_from_oracle(orc, hislo_env.ENV_ID, f"{args.oracle} ({command})")
        PACKAGED.write_text(json.dumps(ref.to_json(), indent=1) + "\n")
        print(f"wrote {PACKAGED} ({len(ref.seeds)} seeds)")
    ref = scores.load_reference(PACKAGED)
    seeds = ref.seeds
    policies = _rows(args.rows, set(seeds))
    scripted = list(policies)  # in the rows file's order: a set's order changes with PYTHONHASHSEED
    for path in args.eval:
        name, by_seed = _eval_file(path, set(seeds))
        policies[name] = by_seed
    policies["oracle (knows the seed)"] = {s: {"return": ref.oracle[s]} for s in seeds}
    orc_rows = {}
    if args.oracle.exists():
        orc = json.loads(args.oracle.read_text())
        orc_rows = {r["seed"]: r["full"] for r in orc["results"] if "full" in r}
        if set(orc_rows) >= set(seeds):
            policies["oracle (knows the seed)"] = {s: orc_rows[s] for s in seeds}
    means = {}
    table = []
    for name, by_seed in policies.items():
        if any(s not in by_seed for s in seeds):
            print(f"{name}: only {len(by_seed)} of the {len(seeds)} seeds; left out", file=sys.stderr)
            continue
        r = np.array([by_seed[s]["return"] for s in seeds])
        sc = scores.score(dict(zip(seeds, r.tolist(), strict=True)), ref.env_id, None, ref)
        row = {
            "policy": name,
            "scripted": name in scripted,
            "normalised_score": sc["mean"],
            "normalised_score_std": sc["std"],
            "normalised_score_of_means": sc["of_means"],
            "seeds_above_oracle": sc["above_oracle"],
            "return": float(r.mean()),
        }
        if all("seat_vdv_total" in by_seed[s] for s in seeds):
            row["seat_vdv_total"] = float(np.mean([by_seed[s]["seat_vdv_total"] for s in seeds]))
            row["loading_time_s"] = float(np.mean([by_seed[s]["loading_time_s"] for s in seeds]))
            means[name] = (row["seat_vdv_total"], row["loading_time_s"])
        table.append(row)
    for row in table:
        own = means.get(row["policy"])
        row["dominated_by"] = (
            [k for k in scripted if k in means and means[k][0] < own[0] and means[k][1] < own[1]]
            if own
            else None
        )
    table.sort(key=lambda row: row["normalised_score"])
    gapless = [s for s in seeds if ref.oracle[s] <= ref.impulse[s]]
    print(
        f"normalised score on {len(seeds)} held-out seeds of {ref.env_id} (0 = impulse, 100 = oracle); "
        f"reference: {ref.source}"
    )
    if gapless:
        print(f"the oracle is no better than impulse on seeds {gapless}: left out of every score")
    head = f"{'policy':58s} {'score':>7s} {'+-':>6s} {'means':>6s} {'>100':>5s} {'return':>8s}"
    head += f" {'VDV':>6s} {'T s':>6s}"
    print(head + " dominated")
    for row in table:
        dom = row["dominated_by"]
        print(
            f"{row['policy'][:58]:58s} {row['normalised_score']:7.1f} {row['normalised_score_std']:6.1f} "
            f"{row['normalised_score_of_means']:6.1f} "
            f"{row['seeds_above_oracle']:5d} {row['return']:8.3f} {row.get('seat_vdv_total', np.nan):6.3f} "
            f"{row.get('loading_time_s', np.nan):6.1f} {'' if dom is None else (len(dom) or 'no')}"
        )
    if args.markdown:
        args.markdown.write_text(_markdown(table, seeds, ref))
        print(f"wrote {args.markdown}")
    if args.json:
        write_json(
            args.json,
            {
                "seeds": seeds,
                "reference": ref.source,
                "table": table,
                "oracle_not_above_impulse": gapless,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
