"""Normalised scores on the full env's held-out seeds: 0 = impulse, 100 = the oracle of that
seed (`hislo_env.evaluation.oracle`), averaged over the seeds, next to the raw return,
seat VDV and loading time. Reads what the other runs wrote (no episode is run here):

- the oracle: ``docs/results/oracle.json`` (``hislo-oracle --json ...``, full-env verified);
- the scripted benchmark policies: ``docs/results/fidelity_full_rows.jsonl``
  (``bench/fidelity_gap.py``);
- evaluation files of other policies, e.g. the trained SAC agent: ``docs/results/sac.json``
  (``hislo-eval --policy agents/trained/sac_gentle_dump.zip --episodes 20 --json ...``).

    python bench/normalised_scores.py --json docs/results/normalised_scores.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hislo_env.evaluation.oracle import normalised_score
from hislo_env.evaluation.results import write_json


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--oracle", type=Path, default=Path("docs/results/oracle.json"))
    ap.add_argument("--rows", type=Path, default=Path("docs/results/fidelity_full_rows.jsonl"))
    ap.add_argument("--eval", type=Path, nargs="*", default=[Path("docs/results/sac.json")])
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    orc = json.loads(args.oracle.read_text())
    oracle = {r["seed"]: r["full"] for r in orc["results"] if "full" in r}
    impulse = {r["seed"]: r["impulse_full"] for r in orc["results"] if "impulse_full" in r}
    seeds = sorted(oracle)
    policies: dict[str, dict[int, dict]] = {}
    for line in args.rows.read_text().splitlines():
        r = json.loads(line)
        if r["seed"] in oracle:
            policies.setdefault(r["policy"], {})[r["seed"]] = {
                "return": r["return"],
                "seat_vdv_total": r["seat_vdv_total"],
                "loading_time_s": r["loading_time_s"],
            }
    for path in args.eval:
        d = json.loads(path.read_text())
        name = d["policy"]["name"]
        policies[name] = {
            e["seed"]: {
                "return": e["total_reward"],
                "seat_vdv_total": e["seat_vdv_total"],
                "loading_time_s": e["cycle_time_s"],
            }
            for e in d["episodes"]
            if e["seed"] in oracle
        }
    policies["oracle (knows the seed)"] = oracle
    o = np.array([oracle[s]["return"] for s in seeds])
    i = np.array([impulse[s]["return"] for s in seeds])
    table = []
    for name, by_seed in policies.items():
        common = [s for s in seeds if s in by_seed]
        if len(common) < len(seeds):
            print(f"{name}: only {len(common)} of the {len(seeds)} seeds; left out", file=sys.stderr)
            continue
        r = np.array([by_seed[s]["return"] for s in seeds])
        score = normalised_score(r, i, o)
        table.append(
            {
                "policy": name,
                "normalised_score": float(np.nanmean(score)),
                "normalised_score_std": float(np.nanstd(score)),
                "return": float(r.mean()),
                "seat_vdv_total": float(np.mean([by_seed[s]["seat_vdv_total"] for s in seeds])),
                "loading_time_s": float(np.mean([by_seed[s]["loading_time_s"] for s in seeds])),
            }
        )
    table.sort(key=lambda row: row["normalised_score"])
    # The score is meaningful only where the oracle is an upper bound: say where it is not.
    no_gap = int(np.sum(o <= i))
    beaten = {
        row["policy"]: int(np.sum(np.array([policies[row["policy"]][s]["return"] for s in seeds]) > o))
        for row in table
        if not row["policy"].startswith("oracle")
    }
    valid = no_gap == 0 and max(beaten.values()) == 0
    print(f"normalised score on {len(seeds)} held-out seeds (0 = impulse, 100 = oracle), full env")
    if not valid:
        print(
            f"NOT A VALID SCORE: the oracle is not an upper bound on the full env: it is no better than "
            f"impulse on {no_gap} of {len(seeds)} seeds (their scores are left out), and policies beat it "
            f"on some seeds: " + ", ".join(f"{k[:30]} {v}" for k, v in beaten.items() if v)
        )
    print(f"{'policy':60s} {'score':>7s} {'+-':>6s} {'return':>8s} {'VDV':>6s} {'T s':>6s}")
    for row in table:
        print(
            f"{row['policy'][:60]:60s} {row['normalised_score']:7.1f} {row['normalised_score_std']:6.1f} "
            f"{row['return']:8.3f} {row['seat_vdv_total']:6.3f} {row['loading_time_s']:6.1f}"
        )
    if args.json:
        write_json(
            args.json,
            {
                "seeds": seeds,
                "table": table,
                "valid": valid,
                "oracle_not_above_impulse": no_gap,
                "oracle_beaten": beaten,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
