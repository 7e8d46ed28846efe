"""Where trained agents lose return between the tiers: each agent's evaluation on the full env
(``X.json``) and on the fast tier it was trained on (``X_fast.json``, the same seeds),
paired by seed, the gap in return split into the reward's terms (exposure, time,
spillage; they add up to it), beside the gaps in seat VDV, loading time and spillage
(`hislo_env.evaluation.transfer`). Reads evaluation files only (no episode is run):

    python bench/transfer_gap.py docs/results/ppo_fastv2_seed0.json ... \\
        [--fast-suffix _fast] [--json docs/results/transfer_gap.json] [--txt docs/results/transfer_gap.txt]

Give the full-env files; each one's ``X<suffix>.json`` beside it is its fast-tier evaluation
(``--fast-suffix _placement_fast``: the same models played on another fast-tier config).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hislo_env.evaluation.results import provenance, publish
from hislo_env.evaluation.transfer import TERMS, tier_gap

COLUMNS = ("return", *TERMS, "seat_vdv", "loading_time_s", "spilled_t")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "full", type=Path, nargs="+", help="full-env hislo-eval files (X.json beside X_fast.json)"
    )
    ap.add_argument("--fast-suffix", default="_fast", help="X.json's fast-tier evaluation is X<suffix>.json")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--txt", type=Path)
    args = ap.parse_args(argv)
    gaps = {}
    for path in args.full:
        fast = path.with_name(path.stem + args.fast_suffix + ".json")
        if not fast.exists():
            raise SystemExit(f"{path}: no fast-tier evaluation {fast} beside it")
        full_ev, fast_ev = json.loads(path.read_text()), json.loads(fast.read_text())
        gap = tier_gap(full_ev, fast_ev)
        gap["full_env"], gap["fast_env"] = full_ev.get("env"), fast_ev.get("env")
        gaps[path.stem] = gap
    head = "full env - fast tier, mean over the seeds +- s.e. (paired)"
    lines = [
        head,
        f"{'model':22s} {'fast return':>11s} {'full return':>11s} "
        + " ".join(
            f"{c:>15s}" for c in ("return gap", "exposure", "time", "spill", "seat VDV", "time s", "spill t")
        ),
    ]
    for k, g in gaps.items():
        lines.append(
            f"{k[:22]:22s} {g['return']['fast']:11.2f} {g['return']['full']:11.2f} "
            + " ".join(f"{g[c]['gap']:+7.2f} +- {g[c]['gap_se']:4.2f}" for c in COLUMNS)
        )
    share = {c: np.mean([g[c]["gap"] / g["return"]["gap"] for g in gaps.values()]) for c in TERMS}
    lines.append(
        f"mean share of the return gap over the {len(gaps)} models: "
        + ", ".join(f"{c.removeprefix('reward_')} {100 * v:.0f} %" for c, v in share.items())
    )
    publish(
        "\n".join(lines), args.txt, args.json, {**provenance(), "gaps": gaps, "share_of_return_gap": share}
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
