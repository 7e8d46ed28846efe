"""The fidelity gap: the same policies on the same seeds of both tiers.

Runs `hislo_env.evaluation.fidelity.POLICY_SET` on the full env (``hislo/GentleDump-v2``)
and the fast tier (``hislo/GentleDumpFast-v2``) and compares seat VDV, seat a_w z and
the peak bed force episode by episode, and the ranking of the policies by seat VDV. The
full env's rows are kept as JSON lines (``--full-rows``) and reused (only the missing
(policy, seed) pairs run), since they cost about 10 s each against milliseconds on
the fast tier.

    python bench/fidelity_gap.py                       # 20 held-out seeds 1000-1019
    python bench/fidelity_gap.py --tier full --seeds 100 101 102 103   # the fit's full-env episodes
    python bench/fidelity_gap.py --json docs/results/fidelity_gap.json --figure docs/figures/fidelity_gap.png
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402

import hislo_env  # noqa: E402
from hislo_env.evaluation import fidelity  # noqa: E402
from hislo_env.evaluation.results import write_json  # noqa: E402

HELD_OUT = list(range(1000, 1020))


def _read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def collect_full(path: Path, specs: list[str], seeds: list[int]) -> list[dict]:
    """Rows of the full env for every (policy, seed), running only those not in ``path``."""
    rows = _read_rows(path)
    have = {(r["policy"], r["seed"]) for r in rows}
    todo = [(s, k) for s in specs for k in seeds if (s, k) not in have]
    if todo:
        from tqdm import tqdm

        env = gym.make(hislo_env.ENV_ID)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("a") as f:
            for spec, seed in tqdm(todo, desc="full env", unit="episode", file=sys.stderr):
                row = fidelity.summary(env, spec, seed)
                f.write(json.dumps(row) + "\n")
                f.flush()
                rows.append(row)
        env.close()
    want = {(s, k) for s in specs for k in seeds}
    return [r for r in rows if (r["policy"], r["seed"]) in want]


def collect_fast(specs: list[str], seeds: list[int], fast: str = "default") -> tuple[list[dict], float]:
    env = gym.make(hislo_env.FAST_ENV_ID, fast=fast)
    t0 = time.perf_counter()
    rows = fidelity.run(env, specs, seeds, desc="fast tier")
    wall = time.perf_counter() - t0
    env.close()
    return rows, wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tier", choices=("both", "full"), default="both")
    ap.add_argument("--seeds", type=int, nargs="+", default=HELD_OUT)
    ap.add_argument("--full-rows", type=Path, default=Path("docs/results/fidelity_full_rows.jsonl"))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument(
        "--fast",
        default="default",
        help="the fast tier's config (configs/fast name or YAML), e.g. logistic_spill",
    )
    args = ap.parse_args(argv)
    specs = [spec for _, spec in fidelity.POLICY_SET]
    full = collect_full(args.full_rows, specs, args.seeds)
    if args.tier == "full":
        print(f"{len(full)} full-env rows in {args.full_rows}")
        return 0
    fast, fast_wall = collect_fast(specs, args.seeds, args.fast)
    cmp = fidelity.compare(full, fast)
    cmp["fast_wall_s"] = fast_wall
    cmp["full_wall_s"] = float(sum(r["wall_s"] for r in full))
    print(fidelity.format_comparison(cmp))
    if args.json:
        write_json(
            args.json,
            {
                "comparison": cmp,
                "full_rows": full,
                "fast_rows": fast,
                "seeds": args.seeds,
                "fast_config": args.fast,
            },
        )
        print(f"wrote {args.json}")
    if args.figure:
        fidelity.plot(cmp, full, fast, args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
