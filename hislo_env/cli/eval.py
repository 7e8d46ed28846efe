"""`hislo-eval`: evaluate a dumping policy on GentleDump, side by side with the dissertation.

Runs episodes of a scripted policy (or a trained model, ``--policy model.zip``) on the
default configuration (or ``--config`` overrides) and prints, per pass, the seat,
lumbar and cervical r.m.s. accelerations (x, y, z, unweighted, over Kumar's 5.6 s
window from the pass's first impact) next to the dissertation's ADAMS results
(Table 6.8) and Kumar's field data (Table 6.6) with percent differences; the ISO 2631-1
seat values (a_w, VDV, MTVV, crest factor, comfort); cab, chassis and body r.m.s.; the
peak impact force; and for the cycle: A(8) if it were repeated over a shift, loading time,
time over the truck and spillage. ``--json`` writes everything, ``--plot`` the seat
acceleration and its running r.m.s. against the ISO comfort bands, and the impact force
(the dissertation's Figures 7.1/7.2).
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

from hislo_env.cli.common import actor_from_args, add_policy_arguments, seeds_text, site_rms_table
from hislo_env.config.loader import embedded_name, load_overrides
from hislo_env.evaluation.policy_eval import SITES, Z_SITES, evaluate, plot
from hislo_env.evaluation.results import write_json
from hislo_env.reference import dissertation as diss


def _pct(model: float, ref: float) -> str:
    return f"{100 * (model / ref - 1):+.0f}%"


def _comfort(reactions: tuple[str, ...]) -> str:
    """ISO 2631-1 Annex C's comfort reactions of an a_v: its bands overlap, so there may be two."""
    if len(reactions) > 1:
        return f"{' or '.join(reactions)}: ISO 2631-1's comfort bands overlap here"
    return reactions[0] if reactions else "no comfort band"


def render(res: dict) -> str:
    from rich.console import Console
    from rich.table import Table

    from hislo_env.iso2631 import comfort_reactions

    console = Console(record=True, width=170, file=io.StringIO())
    s = res["summary"]
    n = s["total_reward"]["n"]
    pol = res["policy"]
    params = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in pol["params"].items())
    seeds = [int(e["seed"]) for e in res["episodes"]]
    seed_text = seeds_text(seeds)
    fast_cfg = res.get("fast_config")
    tier = f"{res['env']}" + (f" (fast tier config: {embedded_name('fast', fast_cfg)})" if fast_cfg else "")
    console.print(
        f"[bold]Policy {pol['name']}[/bold] {('(' + params + ')') if params else ''}: "
        f"{n} {'episode' if n == 1 else 'episodes'} on {tier}, {seed_text}; mean ± std"
    )
    if fast_cfg:
        console.print(
            "  The fast tier is a reduced-order model fitted to the full env: use it to compare and "
            "pre-train policies, prove them on the full env (--env full). It leaves out the material's "
            "motion after landing and misses single episodes by more than policy means: "
            'docs/environment.md, "Fast tier", says when not to trust it.'
        )
    for p in s["passes"]:
        k = p["pass"] - 1
        if not p.get("episodes"):
            console.print(f"pass {p['pass']}: material never hit the body")
            continue
        t = site_rms_table(
            f"Pass {p['pass']}: unweighted r.m.s., "
            f"m/s^2 ({res['reference']['window_s']} s from the first impact)",
            ("ADAMS (6.8) x/y/z", "Kumar (6.6) x/y/z", "vs Kumar x/y/z"),
        )
        for site in SITES:
            m = [v["mean"] for v in p["rms_mps2"][site]]
            cells = [f"{v['mean']:.2f}±{v['std']:.2f}" for v in p["rms_mps2"][site]]
            adams = diss.ADAMS_RMS_MPS2[site][k] if k < 2 else None
            kumar = diss.KUMAR_RMS_MPS2[site][k] if k < 3 else None
            t.add_row(
                site,
                *cells,
                "/".join(f"{v:.2f}" for v in adams) if adams else "",
                "/".join(f"{v:.2f}" for v in kumar) if kumar else "",
                "/".join(_pct(a, b) for a, b in zip(m, kumar, strict=True)) if kumar else "",
            )
        for site in Z_SITES:
            z = p["rms_mps2"][site][2]
            ref = diss.ADAMS_FIRST_PASS_Z_RMS_MPS2.get(site) if k == 0 else None
            t.add_row(site, "", "", f"{z['mean']:.2f}±{z['std']:.2f}", f"z {ref:.2f}" if ref else "", "", "")
        console.print(t)
        sw = p["seat_weighted"]
        console.print(
            "  ISO 2631-1 seat, health weighting: a_w x/y/z = "
            + "/".join(f"{v['mean']:.2f}" for v in sw["aw_mps2"])
            + (
                f" m/s^2, a_v = {sw['a_v_mps2']['mean']:.2f} m/s^2 "
                f"({_comfort(comfort_reactions(sw['a_v_mps2']['mean']))}); VDV x/y/z = "
            )
            + "/".join(f"{v['mean']:.2f}" for v in sw["vdv"])
            + " m/s^1.75; MTVV z = "
            + (
                f"{sw['mtvv_mps2'][2]['mean']:.2f} m/s^2; "
                f"crest factor z = {sw['crest_factor'][2]['mean']:.1f}; "
            )
            + f"peak impact force {p['bed_force_peak_n']['mean'] / 1e6:.2f} MN"
        )
    from hislo_env.cli.report import comparisons

    checks = comparisons(res)
    met = sum(bool(c["met"]) for c in checks)
    console.print(
        f"Against the validation report's {len(checks)} comparisons (Kumar: band-limited signal, bars "
        f"±10 % z / ±25 % x, y in the first pass, ±25 % in the second; ADAMS cab, chassis, body z ±25 %): "
        f"{met} of {len(checks)} met on these episodes. docs/validation.md discusses each departure."
    )
    c = Table(title="Whole cycle")
    c.add_column("quantity")
    c.add_column("mean", justify="right")
    c.add_column("std", justify="right")
    rows = (
        ("return", "total_reward", 1.0, ""),
        ("seat VDV total (health k), m/s^1.75", "seat_vdv_total", 1.0, ""),
        ("seat a_v, m/s^2", "seat_aw_total_mps2", 1.0, ""),
        ("A(8), cycle repeated over a shift, m/s^2", "a8_mps2", 1.0, ""),
        ("daily VDV, cycle repeated over a shift, m/s^1.75", "vdv_daily", 1.0, ""),
        ("ISO 2631-5 dose D_z, m/s^2", "spine_dose_mps2", 1.0, ""),
        ("loading time, s", "cycle_time_s", 1.0, ""),
        ("dipper over the truck, s", "over_truck_s", 1.0, ""),
        ("spilled, t", "spilled_kg", 1e-3, ""),
        ("peak impact force, MN", "bed_force_peak_n", 1e-6, ""),
    )
    for label, key, scale, _ in rows:
        c.add_row(label, f"{s[key]['mean'] * scale:.3f}", f"{s[key]['std'] * scale:.3f}")
    ns = s.get("normalised_score") or {"available": False, "reason": "not computed"}
    if ns["available"]:
        c.add_row(
            f"normalised score (0 impulse, 100 oracle), {ns['n']} seeds",
            f"{ns['mean']:.1f}",
            f"{ns['std']:.1f}",
        )
        c.add_row("normalised score of the means", f"{ns['of_means']:.1f}", "")
    console.print(c)
    if not ns["available"]:
        console.print(f"normalised score: none ({ns['reason']})")
    elif ns["above_oracle"]:
        console.print(f"normalised score: above the oracle's 100 on {ns['above_oracle']} of {ns['n']} seeds")
    first = res["episodes"][0]["seat_exposure"]
    console.print(
        f"First episode, {first['exposure_hours']:g} h of this cycle: A(8) = {first['a8']:.2f} m/s^2 "
        f"({first['a8_axis']}), caution zone: {first['caution_zone_a8']}, Directive 2002/44/EC: "
        f"{first['directive_a8']}; daily VDV = {first['vdv_daily']:.1f} m/s^1.75, "
        f"caution zone: {first['caution_zone_vdv']}, Directive: {first['directive_vdv']}"
    )
    return console.export_text()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-eval", description=__doc__.splitlines()[0])
    add_policy_arguments(ap)
    ap.add_argument(
        "--config",
        help="YAML file with GentleDump settings to override (keys of configs/env/gentle_dump.yaml)",
    )
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument(
        "--seed", type=int, default=1000, help="seed of the first episode (held-out range by default)"
    )
    ap.add_argument(
        "--shift-hours", type=float, default=8.0, help="daily exposure for A(8) if the cycle were repeated"
    )
    ap.add_argument("--json", type=Path, help="write the full results to this file")
    ap.add_argument("--plot", type=Path, help="save the seat acceleration / comfort band / impact force plot")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument(
        "--env",
        choices=("full", "fast"),
        default="full",
        help="full: GentleDump-v2 (MuJoCo contacts); fast: GentleDumpFast-v2, the reduced-order tier",
    )
    ap.add_argument(
        "--fast",
        metavar="CONFIG",
        help="the fast tier's config (a name of configs/fast/, e.g. slope, or a YAML path; --env fast only)",
    )
    args = ap.parse_args(argv)
    from hislo_env.config.loader import ConfigError

    try:
        if args.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
        if not 0.0 < args.shift_hours <= 24.0:  # checked before any episode runs
            raise ValueError(f"--shift-hours must be in (0, 24] hours, got {args.shift_hours}")
        if args.seed < 0:
            raise ValueError(f"--seed must be >= 0, got {args.seed}")
        actor = actor_from_args(args)
        overrides = load_overrides(args.config)
        params = getattr(actor, "params", lambda: {})()
        res, history = evaluate(
            actor,
            args.policy,
            params,
            overrides,
            args.episodes,
            args.seed,
            args.shift_hours,
            not args.quiet,
            tier=args.env,
            fast=args.fast,
        )
    except (ValueError, ConfigError, FileNotFoundError) as err:
        print(f"hislo-eval: {err}", file=sys.stderr)
        return 2
    print(render(res), end="")
    if args.json:
        write_json(args.json, res)
        print(f"results written to {args.json}")
    if args.plot:
        plot(history, res, args.plot)
        print(f"plot written to {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
