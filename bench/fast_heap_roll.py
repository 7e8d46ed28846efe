"""Study: how much of the fast tier's missing seat VDV after the first pass would a landed
lump's roll down the heap give back?

`bench/fidelity_phases.py` finds the fast tier 1.5-5 times too quiet after the first pass:
its lumps stop when they land, while the full env's roll and settle on the heap for
seconds. This bench adds to the fast tier, for the length of a run, the simplest physical
model of that motion and measures the parts again against the full env's (read from
``docs/results/fidelity_phases.json``):

- a lump that lands on material (the heap at least ``material_contact_height_m`` high under
  it) then rolls down the heap's slope (the fast tier's ``pile_repose_deg``) as a solid
  sphere rolling without slipping, acceleration a = 5/7 g sin(theta), over a fraction
  ``f`` of the heap's height under it, from the end of its landing pulse;
- while it accelerates the heap carries less of its weight: a dip of vertical impulse
  -m v_z over the roll (a critically damped pulse of time constant half the roll's
  duration); when it stops it gives back m v_z (a pulse with the material's time
  constant). v_z = v sin(theta) at the roll's end, so the two add up to nothing: the
  roll moves momentum in time, it adds none (a test checks it).

``f = 0`` is the fast tier as it is (a test checks the episodes are the same to the bit).
It is a study, not a mode of the fast tier: the full env's loose material does more than
roll once (it bounces and strikes other lumps), and a model for a new fast-tier version
would be fitted, not taken at its physical upper bound. It needs numba (it wraps the
compiled pulse kernel).

    python bench/fast_heap_roll.py [--fractions 0 0.25 0.5 1] [--seeds 1000 ... 1019]
        [--full docs/results/fidelity_phases.json] [--json F] [--txt F]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from hislo_env.config import loader  # noqa: E402
from hislo_env.evaluation import fidelity  # noqa: E402
from hislo_env.evaluation.results import publish  # noqa: E402
from hislo_env.simulation import _kernels  # noqa: E402
from hislo_env.simulation import fast as fast_sim  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fidelity_phases import PARTS, TOTALS, episode, summarise  # noqa: E402

G_MPS2 = 9.81
# Pulses a landing makes with the roll: its own, the dip and the stop (room in the buffer).
PULSE_ROOM = 2048


def roll_pulses(t_land_s: float, heap_m: float, mass_kg: float, f: float, slope_deg: float, tau_s: float):
    """(start s, time constant s, impulse N s) of the roll's dip and stop for a lump of
    ``mass_kg`` landing at ``t_land_s`` on ``heap_m`` of heap, rolling down a fraction ``f``
    of it on a slope of ``slope_deg``; its landing pulse has the time constant ``tau_s``."""
    s = math.sin(math.radians(slope_deg))
    a = 5.0 / 7.0 * G_MPS2 * s  # a solid sphere rolling without slipping
    v_end = math.sqrt(2.0 * a * f * heap_m / s)
    duration = v_end / a
    vz = v_end * s
    t0 = t_land_s + 2.0 * tau_s  # after its landing pulse
    return ((t0, duration / 2.0, -mass_kg * vz), (t0 + duration, tau_s, mass_kg * vz))


class HeapRoll:
    """While active (a context), the fast tier's landings on material also roll (`roll_pulses`)."""

    def __init__(self, f: float, slope_deg: float):
        if _kernels.start_pulses is None:
            raise SystemExit("bench/fast_heap_roll.py needs numba (it wraps the compiled pulse kernel)")
        if not f >= 0.0:
            raise ValueError(f"the rolled fraction f must be >= 0, got {f!r}")
        self.f, self.slope_deg = f, slope_deg
        self.added = 0  # pulses added

    def __enter__(self):
        self._kernel, self._room = _kernels.start_pulses, fast_sim.FastLoadingSim.MAX_PULSES
        fast_sim.FastLoadingSim.MAX_PULSES = max(self._room, PULSE_ROOM)
        kernel = self._kernel

        def start_pulses(idx, rows, slots, t_land, v, h, mass, x, y, e, contact_m, tau_m, tau_s, *bufs):
            ok = kernel(idx, rows, slots, t_land, v, h, mass, x, y, e, contact_m, tau_m, tau_s, *bufs)
            if not ok or self.f == 0.0:
                return ok
            _, p_head, p_on, p_t, p_j, p_tau, p_x, p_y = bufs
            for i in np.flatnonzero(h >= contact_m).tolist():
                k = idx[rows[i]]
                for start, tau, impulse in roll_pulses(
                    t_land[i], h[i], mass[i], self.f, self.slope_deg, tau_m
                ):
                    q = p_head[k]
                    if p_on[k, q]:
                        return False
                    p_on[k, q], p_t[k, q], p_j[k, q], p_tau[k, q] = True, start, impulse, tau
                    p_x[k, q], p_y[k, q] = x[i], y[i]
                    p_head[k] = (q + 1) % p_on.shape[1]
                    self.added += 1
            return ok

        _kernels.start_pulses = start_pulses
        return self

    def __exit__(self, *exc):
        _kernels.start_pulses, fast_sim.FastLoadingSim.MAX_PULSES = self._kernel, self._room


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.0, 0.25, 0.5, 1.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1000, 1020)))
    ap.add_argument("--full", default="docs/results/fidelity_phases.json", help="the full env's parts")
    ap.add_argument("--json")
    ap.add_argument("--txt")
    args = ap.parse_args()
    with open(args.full) as f:
        stored = json.load(f)
    seeds = set(args.seeds)
    full = [r for r in stored["rows"] if r["tier"] == "full" and r["seed"] in seeds]
    policies = [spec for _, spec in fidelity.POLICY_SET]
    if {(r["policy"], r["seed"]) for r in full} != {(p, s) for p in policies for s in seeds}:
        raise SystemExit(f"{args.full} lacks full-env rows of these policies and seeds")
    slope = float(loader.load("fast", "default").pile_repose_deg)  # the fast tier's own heap slope
    results, t0 = [], time.perf_counter()
    for frac in args.fractions:
        with HeapRoll(frac, slope) as roll:
            rows = [episode(("fast", p, s)) for p in policies for s in args.seeds]
        summary = summarise(full + rows, policies)
        ratios = {k: [summary[p]["ratio"][k] for p in policies] for k in (*PARTS, *TOTALS)}
        rel = [summary[p]["fast"]["vdv_total"] / summary[p]["full"]["vdv_total"] - 1 for p in policies]
        results.append(
            {
                "f": frac,
                "pulses_added": roll.added,
                "ratios": ratios,
                "vdv_mean_error": float(np.mean(np.abs(rel))),
                "vdv_max_error": float(np.max(np.abs(rel))),
                "vdv_bias": float(np.mean(rel)),
            }
        )
    lines = [
        "the fast tier with a landed lump's roll down a fraction f of the heap against the full env's",
        f"parts ({len(policies)} policies, {len(args.seeds)} seeds); fast/full: median (range) by policy",
        "",
        f"{'f':>5s} "
        + " ".join(f"{k:>17s}" for k in (*PARTS, *TOTALS))
        + "  policy-mean VDV error (max), bias",
    ]
    for r in results:
        cells = " ".join(
            f"{np.median(v):5.2f} ({min(v):4.2f}-{max(v):4.2f})"
            for v in (r["ratios"][k] for k in (*PARTS, *TOTALS))
        )
        lines.append(
            f"{r['f']:5.2f} {cells}  {100 * r['vdv_mean_error']:4.1f} % ({100 * r['vdv_max_error']:4.1f} %), "
            f"{100 * r['vdv_bias']:+.1f} %"
        )
    lines += [
        "",
        f"f = 0: the fast tier as it is; roll: a solid sphere down the slope of {slope:.1f} deg (5/7 g sin);",
        f"policy-mean VDV error: of the policies' {len(args.seeds)}-seed mean seat VDV; "
        "bias: the mean of (fast / full - 1)",
        f"fast-tier episodes: {time.perf_counter() - t0:.0f} s",
    ]
    publish(
        "\n".join(lines), args.txt, args.json, {"slope_deg": slope, "seeds": args.seeds, "results": results}
    )


if __name__ == "__main__":
    main()
