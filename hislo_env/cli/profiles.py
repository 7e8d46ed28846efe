"""`hislo-profiles`: what a policy does: release rate and door height over each pass.

    hislo-profiles --policy impulse --policy lower-then-release:height_m=2.5,rate_fraction=0.5 \\
                   --policy runs/sac-seed0/best/best_model.zip --seeds 1000,1001 --out profiles.png

For every policy and seed, one episode; per pass, the commanded release rate, the door's
flow (the rate its opening carries) and the outflow (the mass that left the dipper as lumps,
which lags the door's flow: a lump leaves only where the opening has room), and the door
height above the floor against the time since the pass arrived, the
material under the door, and the seat's running VDV. A ``--json`` file keeps the
per-step profiles.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hislo_env.agents.specs import actor_from_spec
from hislo_env.cli.common import add_model_arguments, check_against_env
from hislo_env.evaluation.profiles import pass_summary, plot, profile
from hislo_env.evaluation.results import write_json


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="hislo-profiles", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--policy", action="append", required=True, metavar="NAME[:K=V,...]|MODEL.zip")
    ap.add_argument("--seeds", default="1000", help="comma-separated seeds")
    ap.add_argument("--out", type=Path, default=Path("profiles.png"))
    ap.add_argument("--json", type=Path)
    add_model_arguments(ap)
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
        actors = [(spec, actor_from_spec(spec, args.trust_pickle, args.no_normalize)) for spec in args.policy]
        check_against_env([actor for _, actor in actors])  # fails here, not mid-run
    except (ValueError, FileNotFoundError) as err:
        print(f"hislo-profiles: {err}", file=sys.stderr)
        return 2
    results = {label: [profile(actor, s) for s in seeds] for label, actor in actors}
    for label, runs in results.items():
        print(f"{label}:")
        for r in runs:
            print(
                f"  seed {r['seed']}: VDV {r['seat_vdv_total']:.2f}, loading {r['cycle_time_s']:.1f} s, "
                f"spilled {r['spilled_kg'] / 1000:.1f} t"
            )
            r["passes"] = pass_summary(r["rows"])
            for p in r["passes"]:
                print(
                    f"    pass {p['pass']}: releases at {p['release_s']:.1f} s from {p['height_m']:.2f} m "
                    f"above the floor ({p['above_material_m']:.2f} m above the material), "
                    f"door flow {p['first_second_rate_t_s']:.1f} t/s in the first second, "
                    f"peak {p['peak_rate_t_s']:.1f} t/s; outflow {p['mean_outflow_t_s']:.1f} t/s on average; "
                    f"empty at {p['empty_s']:.1f} s"
                )
    plot(results, args.out)
    print(f"profiles plotted to {args.out}")
    if args.json:
        write_json(args.json, results, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
