"""How accurate is each integrator and time step on the truck? Reference: RK4 at 0.1 ms.

Load: the first pass of the dissertation's case as a Dirac impulse (the hardest input:
it throws the seat onto its end stops) and as the same pass streamed over 0.5 s.
Reported: percent error of the unweighted r.m.s. acceleration over Kumar's 5.6 s
window at the seat, lumbar, cervical and cab-floor sites (x, y, z), and the speed.

    python bench/integrator_accuracy.py [--json out.json]
"""

from __future__ import annotations

import argparse
import time

from hislo_env.config import schema
from hislo_env.evaluation.results import write_json
from hislo_env.model.truck import TruckSetup
from hislo_env.reference import impulse_case
from hislo_env.reference import ninedof as nd

SITES = ("seat", "lumbar", "cervical", "cab_floor")
SETTINGS = (
    ("RK4", 1e-3),
    ("RK4", 2e-3),
    ("implicitfast", 2e-3),
    ("implicitfast", 1e-3),
    ("implicitfast", 5e-4),
    ("implicitfast", 2.5e-4),
    ("Euler", 1e-3),
)


def run(integrator: str, timestep_s: float, streamed: bool) -> tuple[dict, float]:
    base = TruckSetup.default()
    setup = TruckSetup(
        base.truck,
        base.ground,
        base.operator,
        schema.SimulationConfig(timestep_s=timestep_s, integrator=integrator),
    )
    case = nd.ImpulseCase(nd.dissertation_case().passes[:1], 6.0)
    if streamed:
        case = nd.spread(case, 0.5, timestep_s)
    t0 = time.perf_counter()
    rec, _ = impulse_case.run_3d(setup, case)
    wall = time.perf_counter() - t0
    rms = impulse_case.window_rms(rec, impulse_case.PassWindow(0.1, 5.6))
    return {s: rms[s] for s in SITES}, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the table to this file")
    args = ap.parse_args()
    out = []
    for streamed in (False, True):
        ref, _ = run("RK4", 1e-4, streamed)
        load = "streamed over 0.5 s" if streamed else "Dirac impulse"
        print(f"\n{load}: reference RK4 0.1 ms, seat z r.m.s. {ref['seat'][2]:.2f} m/s^2")
        print(
            f"{'integrator':>13} {'dt ms':>6} {'wall s':>7}  "
            + "  ".join(f"{s + ' x/y/z %':>24}" for s in SITES)
        )
        for integ, dt in SETTINGS:
            res, wall = run(integ, dt, streamed)
            err = {s: (100 * (res[s] / ref[s] - 1)).tolist() for s in SITES}
            print(
                f"{integ:>13} {1e3 * dt:6.2f} {wall:7.2f}  "
                + "  ".join(f"{'/'.join(f'{v:+.1f}' for v in err[s]):>24}" for s in SITES)
            )
            out.append(
                {"load": load, "integrator": integ, "timestep_s": dt, "wall_s": wall, "error_percent": err}
            )
    if args.json:
        write_json(args.json, out)


if __name__ == "__main__":
    main()
