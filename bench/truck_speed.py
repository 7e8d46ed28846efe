"""Speed of the truck model alone: simulated seconds per wall-clock second.

This is the floor under every later speed figure (the GentleDump environment adds the
falling material and the Gymnasium step on top). Measured on one core, for the empty
and the rated-load truck, with the default integrator and with implicitfast:

- raw: a bare `mj_step` loop;
- recorded: `TruckSim.run`, which also reads the six accelerometers at every step;
- rollout: `mujoco.rollout` (native loop, one thread).

    python bench/truck_speed.py [--seconds 20] [--json out.json]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from mujoco import rollout  # noqa: E402

from hislo_env.config import schema  # noqa: E402
from hislo_env.evaluation.results import write_json  # noqa: E402
from hislo_env.model.truck import TruckModel, TruckSetup  # noqa: E402
from hislo_env.reference.truck_sim import TruckSim  # noqa: E402


def _truck(integrator: str, loaded: bool) -> tuple[TruckModel, np.ndarray]:
    base = TruckSetup.default()
    sim = schema.SimulationConfig(timestep_s=base.simulation.timestep_s, integrator=integrator)
    truck = TruckModel(TruckSetup(base.truck, base.ground, base.operator, sim))
    if not loaded:
        return truck, truck.empty_qpos
    truck.set_payload(truck.layout.payload(base.truck.masses.rated_payload_kg))
    return truck, truck.static_pose()


def _excite(data: mujoco.MjData) -> None:
    # Start from a disturbed state so the integrator works as it does after an impact.
    data.qvel[:] = 0.0
    data.qvel[2] = -0.5


def measure(integrator: str, loaded: bool, seconds: float) -> dict:
    truck, q = _truck(integrator, loaded)
    m = truck.model
    n = int(round(seconds / m.opt.timestep))
    d = mujoco.MjData(m)
    d.qpos[:] = q
    _excite(d)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    raw = time.perf_counter() - t0

    sim = TruckSim(truck)
    sim.reset(q)
    _excite(sim.data)
    t0 = time.perf_counter()
    sim.run(seconds)
    rec = time.perf_counter() - t0

    d = mujoco.MjData(m)
    d.qpos[:] = q
    _excite(d)
    state = np.zeros((1, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    mujoco.mj_getState(m, d, state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    data_pool = [mujoco.MjData(m)]
    t0 = time.perf_counter()
    rollout.rollout(m, data_pool, state, nstep=n)
    roll = time.perf_counter() - t0
    return {
        "integrator": integrator,
        "payload_t": truck.payload_kg / 1e3,
        "timestep_s": m.opt.timestep,
        "nv": m.nv,
        "steps": n,
        "raw_steps_per_s": n / raw,
        "raw_real_time_factor": seconds / raw,
        "recorded_real_time_factor": seconds / rec,
        "rollout_real_time_factor": seconds / roll,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per measurement")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args()
    rows = [
        measure(integ, loaded, args.seconds) for integ in ("RK4", "implicitfast") for loaded in (False, True)
    ]
    print(
        f"{'integrator':>13} {'payload t':>9} {'dt ms':>6} {'nv':>3} "
        f"{'steps/s raw':>12} {'RTF raw':>8} {'RTF recorded':>13} {'RTF rollout':>12}"
    )
    for r in rows:
        print(
            f"{r['integrator']:>13} {r['payload_t']:9.0f} {1e3 * r['timestep_s']:6.2f} "
            f"{r['nv']:3d} {r['raw_steps_per_s']:12.0f} {r['raw_real_time_factor']:8.1f} "
            f"{r['recorded_real_time_factor']:13.1f} {r['rollout_real_time_factor']:12.1f}"
        )
    if args.json:
        write_json(args.json, rows)


if __name__ == "__main__":
    main()
