"""`hislo-dump-physics`: impact force and seat acceleration of a fast and a slow dump.

One 100 t pass into the empty truck, twice: at the full rate from the top dumping
height, and slowly (20 % of the rate) from 1.8 m above the floor (the lowest door
position). The figure shows, for each, the vertical force of the loose material on the
body and the seat's vertical acceleration with its 1 s running r.m.s.; the table gives
the numbers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hislo_env.agents import make_policy
from hislo_env.evaluation.episode import run_episode

CASES = (
    ("fast: full rate from the top", "impulse", {}),
    ("slow: 20 % rate from 1.8 m", "constant", {"rate_fraction": 0.2, "height_m": 1.8}),
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-dump-physics", description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("dump_physics.png"))
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hislo_env.envs import GentleDumpEnv
    from hislo_env.iso2631 import running_rms
    from hislo_env.model.truck_mjcf import SENSOR_SITES

    fig, axes = plt.subplots(2, 2, figsize=(13, 7), sharex="col")
    print(
        f"{'case':32s} {'dump s':>7s} {'peak force MN':>14s} "
        f"{'seat VDV z':>11s} {'seat a_w z':>11s} {'spilled t':>10s}"
    )
    for col, (label, name, params) in enumerate(CASES):
        env = GentleDumpEnv(n_passes=1, record=True)
        ep = run_episode(env, make_policy(name, **params), args.seed)
        h = ep.history
        t, fs = h["t_s"], env.sample_rate_hz
        seat_z = h["acc_mps2"][:, SENSOR_SITES.index("seat"), 2]
        end = min(t[-1], 20.0)
        keep = t <= end
        axes[0, col].plot(t[keep], h["bed_force_n"][keep] / 1e6, lw=0.5, color="tab:brown")
        axes[0, col].set_title(label)
        axes[0, col].set_ylabel("force of material on body, MN")
        axes[1, col].plot(t[keep], seat_z[keep], lw=0.5, label="seat z")
        axes[1, col].plot(
            t[keep], running_rms(seat_z, fs, 1.0, method="linear")[keep], lw=1.5, label="1 s running r.m.s."
        )
        axes[1, col].set_ylabel("seat vertical acceleration, m/s$^2$")
        axes[1, col].set_xlabel("time, s")
        axes[1, col].legend(loc="upper right", fontsize=8)
        info = ep.final_info
        print(
            f"{label:32s} {info['over_truck_s']:7.1f} "
            f"{h['bed_force_n'].max() / 1e6:14.2f} {info['seat_vdv'][2]:11.2f} "
            f"{info['seat_aw_mps2'][2]:11.3f} {info['mass_spilled_kg'] / 1e3:10.1f}"
        )
    ymax = max(a.get_ylim()[1] for a in axes[0])
    for a in axes[0]:
        a.set_ylim(0, ymax)
    lim = max(abs(v) for a in axes[1] for v in a.get_ylim())
    for a in axes[1]:
        a.set_ylim(-lim, lim)
    fig.suptitle("One 100 t pass of frozen oil sand into an empty CAT 793D (GentleDump physics)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
