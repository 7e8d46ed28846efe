"""`hislo-compare`: evaluation results side by side, against a reference policy.

    hislo-compare docs/results/impulse.json docs/results/sac.json docs/results/best_constant.json \\
                  --markdown docs/results/comparison.md

Reads `hislo-eval --json` files (the first one is the reference, normally `impulse`) and
prints, per policy, the episode-mean seat VDV (ISO 2631-1, health k factors), loading
time, return, spillage and peak impact force with their spreads, the VDV saved and
the loading time added against the reference, and the issue's two bars: VDV at least
50 % lower with at most 10 % more loading time.

Each policy's return and seat VDV are also compared with the reference's seed by seed
(the files must hold the same seeds): the mean paired difference and its standard error.
A full-env return scatters by ~0.7 under changes of the actions too small to matter
(where the lumps bounce, and so what spills: bench/oracle_chaos.py), so over 20 seeds a
difference of mean return below ~0.3 is within the noise; the paired difference and its
standard error say whether it is (a difference beyond two standard errors is starred).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from hislo_env.cli.common import seeds_text
from hislo_env.evaluation.results import write_json

VDV_SAVING_BAR = 0.50  # at least this fraction of the reference's seat VDV saved ...
TIME_BAR = 0.10  # ... with at most this fraction more loading time
UNKNOWN_ENV = "env not recorded"


def load(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not a JSON file ({err})") from None
    if "summary" not in data or "policy" not in data:
        raise ValueError(f"{path}: not a hislo-eval --json result (no 'summary'/'policy')")
    return data


def label(data: dict) -> str:
    p = data["policy"]
    params = ", ".join(
        f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
        for k, v in (p.get("params") or {}).items()
        if k not in ("tolerance_m", "model")
    )
    name = Path(p["name"]).name if str(p["name"]).endswith(".zip") else p["name"]
    return f"{name}({params})" if params else name


def env_label(data: dict) -> str:
    """The env that played an evaluation, with the fast tier's config where it has one."""
    env = str(data.get("env", UNKNOWN_ENV))
    fast = data.get("fast_config")
    if fast:
        from hislo_env.config.loader import embedded_name

        env += f" ({embedded_name('fast', fast)})"
    return env


def paired(data: dict, reference: dict, key: str) -> tuple[float, float] | None:
    """Mean and standard error over seeds of episode ``key`` of ``data`` minus the
    reference's on the same seed; None for the reference itself or a single seed."""
    ref = {e["seed"]: float(e[key]) for e in reference["episodes"]}
    d = np.array([float(e[key]) - ref[e["seed"]] for e in data["episodes"]])
    if data is reference or d.size < 2:
        return None
    return float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size))


def _fmt_paired(d: dict | None, digits: int) -> str:
    """ "+m ± se", starred when the difference is beyond two standard errors."""
    if d is None:
        return ""
    star = "*" if abs(d["mean"]) > 2.0 * d["se"] else ""
    return f"{d['mean']:+.{digits}f} ± {d['se']:.{digits}f}{star}"


def rows(results: list[dict]) -> list[dict]:
    ref = results[0]["summary"]
    out = []
    for i, data in enumerate(results):
        s = data["summary"]
        d_return = paired(data, results[0], "total_reward")
        d_vdv = paired(data, results[0], "seat_vdv_total")
        saved = 1.0 - s["seat_vdv_total"]["mean"] / ref["seat_vdv_total"]["mean"]
        added = s["cycle_time_s"]["mean"] / ref["cycle_time_s"]["mean"] - 1.0
        out.append(
            {
                "policy": label(data),
                "env": env_label(data),
                "episodes": s["seat_vdv_total"]["n"],
                "first_seed": min(e["seed"] for e in data["episodes"]),
                "seat_vdv": s["seat_vdv_total"]["mean"],
                "seat_vdv_std": s["seat_vdv_total"]["std"],
                "cycle_time_s": s["cycle_time_s"]["mean"],
                "cycle_time_std": s["cycle_time_s"]["std"],
                "return": s["total_reward"]["mean"],
                "return_std": s["total_reward"]["std"],
                "spilled_t": s["spilled_kg"]["mean"] / 1000.0,
                "peak_force_mn": s["bed_force_peak_n"]["mean"] / 1e6,
                "vdv_saved": saved,
                "time_added": added,
                "meets_bars": None if i == 0 else bool(saved >= VDV_SAVING_BAR and added <= TIME_BAR),
                "normalised_score": _score(data),
                "return_vs_reference": None if d_return is None else {"mean": d_return[0], "se": d_return[1]},
                "seat_vdv_vs_reference": None if d_vdv is None else {"mean": d_vdv[0], "se": d_vdv[1]},
            }
        )
    return out


def _score(data: dict) -> float | None:
    """The normalised score (0 impulse, 100 oracle) of an evaluation's episodes, computed
    from them (files written before the score existed are scored too), None where the
    shipped reference does not apply (another env or config, other seeds)."""
    from hislo_env.evaluation.policy_eval import normalised_score_of

    ns = normalised_score_of(data["episodes"], data.get("env"), data.get("config"))
    return ns["mean"] if ns["available"] else None


def _fmt_score(row: dict) -> str:
    return "" if row["normalised_score"] is None else f"{row['normalised_score']:.1f}"


def _bars(row: dict) -> str:
    return "reference" if row["meets_bars"] is None else ("met" if row["meets_bars"] else "not met")


def markdown(table: list[dict]) -> str:
    ref = table[0]
    lines = [
        f"Episode means ± standard deviation, {ref['episodes']} episodes from seed {ref['first_seed']} "
        f"on {' and '.join(sorted({r['env'] for r in table}))}; "
        f"savings against {ref['policy']}; bars: seat VDV at least {VDV_SAVING_BAR:.0%} lower with at most "
        f"{TIME_BAR:.0%} more loading time; paired: the mean difference from the reference seed by "
        "seed ± its standard error (* beyond two).",
        "",
        "| policy | seat VDV, m/s^1.75 | VDV saved | VDV, paired | loading time, s | "
        "time added | return | return, paired | score | spilled, t | peak force, MN | bars |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table:
        lines.append(
            f"| {r['policy']} | {r['seat_vdv']:.2f} ± {r['seat_vdv_std']:.2f} | {r['vdv_saved']:.0%} | "
            f"{_fmt_paired(r['seat_vdv_vs_reference'], 3)} | "
            f"{r['cycle_time_s']:.1f} ± {r['cycle_time_std']:.1f} | {r['time_added']:+.1%} | "
            f"{r['return']:.2f} ± {r['return_std']:.2f} | {_fmt_paired(r['return_vs_reference'], 2)} | "
            f"{_fmt_score(r)} | {r['spilled_t']:.1f} | "
            f"{r['peak_force_mn']:.2f} | "
            f"{_bars(r)} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="hislo-compare", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "results", nargs="+", type=Path, help="hislo-eval --json files; the first is the reference"
    )
    ap.add_argument("--markdown", type=Path, help="also write the table as Markdown")
    ap.add_argument("--json", type=Path, help="also write the table as JSON")
    ap.add_argument(
        "--mixed-envs",
        action="store_true",
        help="compare results of different envs or fast-tier configs (refused otherwise); adds an env column",
    )
    args = ap.parse_args(argv)
    try:
        results = [load(p) for p in args.results]
        seeds = [sorted(e["seed"] for e in r["episodes"]) for r in results]
        if any(s != seeds[0] for s in seeds):
            held = "; ".join(f"{p}: {seeds_text(s)}" for p, s in zip(args.results, seeds, strict=True))
            raise ValueError(
                f"the results were not evaluated on the same seeds ({held}): compare like with like"
            )
        envs = [env_label(r) for r in results]
        # Files written before the env was recorded say nothing: they are not held against the others.
        if len(set(envs) - {UNKNOWN_ENV}) > 1 and not args.mixed_envs:
            held = "; ".join(f"{p}: {e}" for p, e in zip(args.results, envs, strict=True))
            raise ValueError(
                f"the results come from different envs ({held}): the same policy scores differently "
                "on each (bench/fidelity_gap.py compares the tiers); --mixed-envs compares them anyway"
            )
    except ValueError as err:
        print(f"hislo-compare: {err}", file=sys.stderr)
        return 2
    table = rows(results)
    out = Table(
        title=(
            f"Against {table[0]['policy']} ({table[0]['episodes']} episodes, {seeds_text(seeds[0])}, "
            f"on {table[0]['env']})"
        )
    )
    mixed = len({r["env"] for r in table}) > 1
    for col in (
        *(("env",) if mixed else ()),
        "policy",
        "seat VDV m/s^1.75",
        "saved",
        "VDV paired",
        "loading s",
        "added",
        "return",
        "return paired",
        "score",
        "spilled t",
        "peak MN",
        "bars",
    ):
        out.add_column(col, justify="left" if col == "policy" else "right")
    for r in table:
        out.add_row(
            *((r["env"],) if mixed else ()),
            r["policy"],
            f"{r['seat_vdv']:.2f} ± {r['seat_vdv_std']:.2f}",
            f"{r['vdv_saved']:.0%}",
            _fmt_paired(r["seat_vdv_vs_reference"], 3),
            f"{r['cycle_time_s']:.1f}",
            f"{r['time_added']:+.1%}",
            f"{r['return']:.2f}",
            _fmt_paired(r["return_vs_reference"], 2),
            _fmt_score(r),
            f"{r['spilled_t']:.1f}",
            f"{r['peak_force_mn']:.2f}",
            _bars(r),
        )
    Console(width=190).print(out)
    print("paired: mean difference from the reference seed by seed ± its standard error (* beyond two)")
    if args.markdown:
        args.markdown.write_text(markdown(table))
        print(f"table written to {args.markdown}")
    if args.json:
        write_json(args.json, table, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
