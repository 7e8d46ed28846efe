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

from hislo_env.config import loader
from hislo_env.evaluation.results import write_json
from hislo_env.model import dissertation as diss
from hislo_env.model import ninedof as nd
from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.simulation import impulse_case

SITES_XYZ = ("seat", "lumbar", "cervical")
SITES_Z = ("cab_floor", "chassis", "body")


def static_report(setup: TruckSetup) -> dict:
    truck = TruckModel(setup)
    lay = truck.layout
    empty_sag = truck.sag(truck.empty_qpos, truck.design_qpos)
    payload = lay.payload(setup.truck.masses.rated_payload_kg)
    truck.set_payload(payload)
    loaded_q = truck.static_pose()
    loaded_sag = truck.sag(loaded_q, truck.empty_qpos)
    return {
        "empty_mass_kg": lay.empty_mass_kg,
        "loaded_mass_kg": lay.empty_mass_kg + payload.mass_kg,
        "gross_machine_mass_kg": setup.truck.masses.gross_machine_mass_kg,
        "front_axle_share_empty": lay.front_axle_share(),
        "front_axle_share_loaded": lay.front_axle_share(payload),
        "payload_cg_m": payload.com_m.tolist(),
        "empty_vs_unloaded_springs": empty_sag.as_dict(),
        "loaded_vs_empty": loaded_sag.as_dict(),
    }


def impulse_report(setup: TruckSetup, case: nd.ImpulseCase, spread_s: float = 0.0) -> tuple[dict, dict]:
    """Run the case as Dirac impulses or, with ``spread_s`` > 0, as passes streaming in
    over ``spread_s`` each; r.m.s. windows start at the pass times either way."""
    windows = impulse_case.pass_windows(tuple(ps.time_s for ps in case.passes))
    if spread_s > 0:
        case = nd.spread(case, spread_s, setup.simulation.timestep_s)
    rec, _ = impulse_case.run_3d(setup, case)
    p9 = nd.from_truck(setup.truck, setup.ground, setup.operator)
    t9 = np.arange(0.0, case.end_time_s + 1e-9, setup.simulation.timestep_s)
    r9 = nd.exact_response(p9, case, t9)
    coord = {"seat": nd.SEAT, "cab_floor": nd.CAB, "chassis": nd.CHASSIS, "body": nd.BODY}
    passes = []
    for k, w in enumerate(windows):
        rms3d = impulse_case.window_rms(rec, w)
        mask = (t9 >= w.start_s) & (t9 < w.end_s)
        rms9 = {site: float(np.sqrt(np.mean(r9.acceleration_mps2[mask, i] ** 2))) for site, i in coord.items()}
        entry = {"pass": k + 1, "window_s": [w.start_s, w.end_s], "model_3d": {s: v.tolist() for s, v in rms3d.items()}, "ninedof_z": rms9}
        entry["adams_table_6_8"] = {s: list(diss.ADAMS_RMS_MPS2[s][k]) for s in SITES_XYZ} if k < 2 else {}
        entry["kumar_table_6_6"] = {s: list(diss.KUMAR_RMS_MPS2[s][k]) for s in SITES_XYZ}
        if k == 0:
            entry["adams_z_first_pass"] = dict(diss.ADAMS_FIRST_PASS_Z_RMS_MPS2)
        passes.append(entry)
    series = {"t_s": rec.t_s, "seat_z": rec.acc_mps2["seat"][:, 2], "lumbar_z": rec.acc_mps2["lumbar"][:, 2],
              "cervical_z": rec.acc_mps2["cervical"][:, 2], "t9_s": t9, "seat_z_9dof": r9.acceleration_mps2[:, nd.SEAT]}  # fmt: skip
    report = {"spread_s": spread_s, "windows": passes}
    return report, series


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
    t.add_row("empty mass, t", f"{static['empty_mass_kg'] / 1e3:.1f}", f"{(static['gross_machine_mass_kg'] - 218000) / 1e3:.1f} (GMW - payload)")
    t.add_row("loaded mass, t", f"{static['loaded_mass_kg'] / 1e3:.1f}", f"{static['gross_machine_mass_kg'] / 1e3:.1f} (GMW)")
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
        ("rear tire deflection", "tire_deflection_m", "rear"), ("front tire deflection", "tire_deflection_m", "front"),
        ("rear soil settlement", "soil_settlement_m", "rear"), ("front soil settlement", "soil_settlement_m", "front"),
        ("rear strut compression", "strut_compression_m", "rear"), ("front strut compression", "strut_compression_m", "front"),
    ):  # fmt: skip
        s.add_row(label, f"{mean(e[key], prefix):.1f}", f"{mean(lo[key], prefix):.1f}")
    s.add_row("seat suspension", f"{1e3 * e['seat_compression_m']:.1f}", f"{1e3 * lo['seat_compression_m']:.1f}")
    for site in ("chassis", "body_floor_center", "cab_floor", "seat"):
        s.add_row(f"drop of {site}", f"{1e3 * e['site_drop_m'][site]:.1f}", f"{1e3 * lo['site_drop_m'][site]:.1f}")
    console.print(s)

    p = impulse["pass"]
    console.print(
        f"\nTwo-pass case: passes of {p['mass_kg'] / 1e3:.0f} t landing at {p['impact_speed_mps']:.2f} m/s "
        f"({p['drop_height_m']:.1f} m fall, momentum {p['impulse_ns'] / 1e3:.0f} kN s each); the material stays in the body."
    )
    for case in impulse["cases"]:
        title = "Dirac impulse (eq. 3.1)" if case["spread_s"] == 0 else f"each pass streaming in over {case['spread_s']:.1f} s"
        _pass_tables(console, case, title)
    console.print(
        "The Dirac impulse of eq. 3.1 is the dissertation's idealisation: the whole pass arrives at once. A steady "
        "stream is the other limit. Real passes fall as lumps: the GentleDump environment."
    )
    return console.export_text()


def _pass_tables(console, case: dict, title: str) -> None:
    from rich.table import Table

    for w in case["windows"]:
        k = w["pass"]
        r = Table(title=f"{title} - pass {k}: unweighted r.m.s., m/s^2, {w['window_s'][0]:.1f}-{w['window_s'][1]:.1f} s")
        r.add_column("site")
        for ax in "xyz":
            r.add_column(f"model {ax}", justify="right")
        r.add_column("ADAMS x/y/z (6.8)", justify="right")
        r.add_column("Kumar x/y/z (6.6)", justify="right")
        r.add_column("z vs Kumar", justify="right")
        r.add_column("9-DOF z", justify="right")
        for site in (*SITES_XYZ, *SITES_Z):
            m = w["model_3d"][site]
            adams = w["adams_table_6_8"].get(site)
            kumar = w["kumar_table_6_6"].get(site)
            adams_z = w.get("adams_z_first_pass", {}).get(site)
            r.add_row(
                site, *(f"{v:.2f}" for v in m),
                "/".join(f"{v:.2f}" for v in adams) if adams else (f"z {adams_z:.2f}" if adams_z else ""),
                "/".join(f"{v:.2f}" for v in kumar) if kumar else "",
                _pct(m[2], kumar[2]) if kumar else "",
                f"{w['ninedof_z'][site]:.2f}" if site in w["ninedof_z"] else "",
            )  # fmt: skip
        console.print(r)


def plot(series: dict, path: Path, spread_s: float) -> None:
    """Seat vertical acceleration and its running r.m.s. (the dissertation's Figures
    7.1/7.2) for the Dirac and the streamed case, with the 9-DOF model's seat."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hislo_env.iso2631 import running_rms

    fig, axes = plt.subplots(2, 2, figsize=(13, 7), sharex=True)
    for col, (key, label) in enumerate((("dirac", "Dirac impulse (eq. 3.1)"), ("streamed", f"streamed over {spread_s:.1f} s"))):
        s = series[key]
        t = s["t_s"]
        fs = 1.0 / (t[1] - t[0])
        ax = axes[0, col]
        ax.plot(t, s["seat_z"], lw=0.5, label="3D model, seat z")
        ax.plot(s["t9_s"], s["seat_z_9dof"], lw=0.5, alpha=0.7, label="9-DOF, seat z")
        ax.set_title(label)
        ax.set_ylabel("acceleration, m/s$^2$")
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[1, col]
        for name in ("seat_z", "lumbar_z", "cervical_z"):
            ax.plot(t, running_rms(s[name], fs, 1.0, method="linear"), label=name.replace("_", " "))
        ax.set_ylabel("running r.m.s. (1 s), m/s$^2$")
        ax.set_xlabel("time, s")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("Two-pass case on the 3D CAT 793D model, unweighted (passes at 0.1 s and 38 s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-truck", description=__doc__.splitlines()[0])
    ap.add_argument("--truck", default="cat793d")
    ap.add_argument("--ground", default="frozen")
    ap.add_argument("--operator", default="two_mass")
    ap.add_argument("--simulation", default="default")
    ap.add_argument("--pass-mass-kg", type=float, default=1.0e5, help="mass of each pass (default 100 t)")
    ap.add_argument("--drop-height-m", type=float, default=5.0, help="free fall of the material onto the floor")
    ap.add_argument("--spread-s", type=float, default=3.0, help="duration of the streamed variant (the dissertation's 3 s)")
    ap.add_argument("--end-time-s", type=float, default=100.0, help="simulated time (the dissertation runs to 100 s)")
    ap.add_argument("--json", type=Path, help="write the results as JSON to this file")
    ap.add_argument("--plot", type=Path, help="save the seat acceleration plot (PNG) to this file")
    args = ap.parse_args(argv)
    try:
        setup = TruckSetup.default(args.truck, args.ground, args.operator, args.simulation)
        case = nd.dissertation_case(args.pass_mass_kg, args.drop_height_m)
        if not case.passes[-1].time_s + 1.0 < args.end_time_s:
            raise ValueError(f"--end-time-s {args.end_time_s} must extend past the last pass at {case.passes[-1].time_s} s")
        case = nd.ImpulseCase(case.passes, args.end_time_s)
    except (loader.ConfigError, ValueError) as err:
        print(f"hislo-truck: {err}", file=sys.stderr)
        return 2
    static = static_report(setup)
    dirac, series = impulse_report(setup, case)
    streamed, streamed_series = impulse_report(setup, case, args.spread_s)
    ps = case.passes[0]
    impulse = {
        "pass": {"mass_kg": ps.mass_kg, "impact_speed_mps": ps.impact_speed_mps, "drop_height_m": args.drop_height_m, "impulse_ns": ps.impulse_ns},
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
