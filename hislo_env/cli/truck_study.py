"""`hislo-truck`: the truck study on the default configuration.

Builds the 3D CAT 793D model, reports its mass distribution and static sag (empty and
with the rated payload), then runs the dissertation's two-pass impulse case (passes at
0.1 s and 38 s, to 100 s) on the 3D model and on the project's 9-DOF reference, and
prints the operator's r.m.s. accelerations per pass next to the dissertation's ADAMS
results (Table 6.8) and Kumar's field data (Table 6.6). ``--plot`` saves the seat
acceleration and its running r.m.s. over time.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

import numpy as np

from hislo_env.cli.common import site_rms_table
from hislo_env.config import loader
from hislo_env.evaluation.results import write_json
from hislo_env.model.truck import TruckSetup
from hislo_env.reference import ninedof as nd
from hislo_env.reference.truck_study import SITES_XYZ, SITES_Z, impulse_report, plot, static_report


def _pct(model: float, ref: float) -> str:
    return f"{100 * (model / ref - 1):+.0f}%"


def render(static: dict, impulse: dict) -> str:
    from rich.console import Console
    from rich.table import Table

    console = Console(record=True, width=150, file=io.StringIO())
    t = Table(title="Mass distribution")
    t.add_column("quantity")
    t.add_column("model", justify="right")
    t.add_column("spec / dissertation", justify="right")
    t.add_row(
        "empty mass, t",
        f"{static['empty_mass_kg'] / 1e3:.1f}",
        f"{(static['gross_machine_mass_kg'] - 218000) / 1e3:.1f} (GMW - payload)",
    )
    t.add_row(
        "loaded mass, t",
        f"{static['loaded_mass_kg'] / 1e3:.1f}",
        f"{static['gross_machine_mass_kg'] / 1e3:.1f} (GMW)",
    )
    t.add_row("front axle share empty", f"{100 * static['front_axle_share_empty']:.1f} %", "46 % (Table 6.3)")
    t.add_row("front axle share loaded", f"{100 * static['front_axle_share_loaded']:.1f} %", "33 % (793F)")
    console.print(t)

    s = Table(title="Static sag, mm (empty: from unloaded springs; loaded: 218 t added to the empty truck)")
    s.add_column("element")
    s.add_column("empty", justify="right")
    s.add_column("+ rated payload", justify="right")
    e, lo = static["empty_vs_unloaded_springs"], static["loaded_vs_empty"]

    def mean(d: dict, prefix: str) -> float:
        vals = [v for k, v in d.items() if k.startswith(prefix)]
        return 1e3 * float(np.mean(vals))

    for label, key, prefix in (
        ("rear tire deflection", "tire_deflection_m", "rear"),
        ("front tire deflection", "tire_deflection_m", "front"),
        ("rear soil settlement", "soil_settlement_m", "rear"),
        ("front soil settlement", "soil_settlement_m", "front"),
        ("rear strut compression", "strut_compression_m", "rear"),
        ("front strut compression", "strut_compression_m", "front"),
    ):
        s.add_row(label, f"{mean(e[key], prefix):.1f}", f"{mean(lo[key], prefix):.1f}")
    s.add_row(
        "seat suspension", f"{1e3 * e['seat_compression_m']:.1f}", f"{1e3 * lo['seat_compression_m']:.1f}"
    )
    for site in ("chassis", "body_floor_center", "cab_floor", "seat"):
        s.add_row(
            f"drop of {site}", f"{1e3 * e['site_drop_m'][site]:.1f}", f"{1e3 * lo['site_drop_m'][site]:.1f}"
        )
    console.print(s)

    p = impulse["pass"]
    console.print(
        f"\nTwo-pass case: passes of {p['mass_kg'] / 1e3:.0f} t landing at "
        f"{p['impact_speed_mps']:.2f} m/s ({p['drop_height_m']:.1f} m fall, "
        f"momentum {p['impulse_ns'] / 1e3:.0f} kN s each); the material stays in the body."
    )
    for case in impulse["cases"]:
        title = (
            "Dirac impulse (eq. 3.1)"
            if case["spread_s"] == 0
            else f"each pass streaming in over {case['spread_s']:.1f} s"
        )
        _pass_tables(console, case, title)
    console.print(
        "The Dirac impulse of eq. 3.1 is the dissertation's idealisation: the whole pass arrives at once. "
        "A steady stream is the other limit. Real passes fall as lumps: the GentleDump environment."
    )
    return console.export_text()


def _pass_tables(console, case: dict, title: str) -> None:

    for w in case["windows"]:
        k = w["pass"]
        r = site_rms_table(
            f"{title} - pass {k}: unweighted r.m.s., m/s^2, {w['window_s'][0]:.1f}-{w['window_s'][1]:.1f} s",
            ("ADAMS x/y/z (6.8)", "Kumar x/y/z (6.6)", "z vs Kumar", "9-DOF z"),
        )
        for site in (*SITES_XYZ, *SITES_Z):
            m = w["model_3d"][site]
            adams = w["adams_table_6_8"].get(site)
            kumar = w["kumar_table_6_6"].get(site)
            adams_z = w.get("adams_z_first_pass", {}).get(site)
            r.add_row(
                site,
                *(f"{v:.2f}" for v in m),
                "/".join(f"{v:.2f}" for v in adams) if adams else (f"z {adams_z:.2f}" if adams_z else ""),
                "/".join(f"{v:.2f}" for v in kumar) if kumar else "",
                _pct(m[2], kumar[2]) if kumar else "",
                f"{w['ninedof_z'][site]:.2f}" if site in w["ninedof_z"] else "",
            )
        console.print(r)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-truck", description=__doc__.splitlines()[0])
    ap.add_argument("--truck", default="cat793d")
    ap.add_argument("--ground", default="frozen")
    ap.add_argument("--operator", default="two_mass")
    ap.add_argument("--simulation", default="default")
    ap.add_argument("--pass-mass-kg", type=float, default=1.0e5, help="mass of each pass (default 100 t)")
    ap.add_argument(
        "--drop-height-m", type=float, default=5.0, help="free fall of the material onto the floor"
    )
    ap.add_argument(
        "--spread-s",
        type=float,
        default=3.0,
        help="duration of the streamed variant (the dissertation's 3 s)",
    )
    ap.add_argument(
        "--end-time-s", type=float, default=100.0, help="simulated time (the dissertation runs to 100 s)"
    )
    ap.add_argument("--json", type=Path, help="write the results as JSON to this file")
    ap.add_argument("--plot", type=Path, help="save the seat acceleration plot (PNG) to this file")
    args = ap.parse_args(argv)
    try:
        setup = TruckSetup.default(args.truck, args.ground, args.operator, args.simulation)
        case = nd.dissertation_case(args.pass_mass_kg, args.drop_height_m)
        if not case.passes[-1].time_s + 1.0 < args.end_time_s:
            raise ValueError(
                f"--end-time-s {args.end_time_s} must extend past the last pass at {case.passes[-1].time_s} s"
            )
        case = nd.ImpulseCase(case.passes, args.end_time_s)
    except (loader.ConfigError, ValueError) as err:
        print(f"hislo-truck: {err}", file=sys.stderr)
        return 2
    static = static_report(setup)
    dirac, series = impulse_report(setup, case)
    streamed, streamed_series = impulse_report(setup, case, args.spread_s)
    ps = case.passes[0]
    impulse = {
        "pass": {
            "mass_kg": ps.mass_kg,
            "impact_speed_mps": ps.impact_speed_mps,
            "drop_height_m": args.drop_height_m,
            "impulse_ns": ps.impulse_ns,
        },
        "pass_times_s": [p.time_s for p in case.passes],
        "cases": [dirac, streamed],
    }
    print(render(static, impulse), end="")
    if args.json:
        write_json(args.json, {"static": static, "two_pass_case": impulse})
    if args.plot:
        plot({"dirac": series, "streamed": streamed_series}, args.plot, args.spread_s)
        print(f"plot written to {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
