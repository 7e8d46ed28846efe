"""GentleDump speed: real-time factor, env steps per second, env overhead, profile.

Two default two-pass episodes on one core: full rate from the top (``impulse``) and
slow, low dumping (``constant`` at 20 % of the maximum rate, 1.8 m above the floor).
Reported per episode:

- simulated time, wall time, real-time factor (simulated / wall), and the same for the
  physics that was actually stepped (a truck at rest is fast-forwarded: see
  docs/environment.md);
- env steps per second;
- the cost against the truck alone measured in the same run (same configs, integrator
  and timestep): machines differ by several times, the ratio much less. Per physics step
  the env stepped (``x truck``: the env's wall time / the truck alone's over as many
  steps), and per simulated second (``x truck sim``: over the episode's whole simulated
  time, which includes the time a truck at rest is fast-forwarded);
- overhead of ``env.step`` over the bare ``mj_step`` calls it makes, on the same model
  and states: (wall of env.step - wall inside mj_step) / wall inside mj_step; and those
  ``mj_step`` calls alone against the truck alone over the simulated time (``physics x
  truck sim``): the ratio the env would have with no Python at all;
- where the time goes: MuJoCo's own stage timers and the top Python functions;
- the same episode with the truck twin switched off (``sim.use_twin = False``: the whole
  scene stepped throughout, `hislo_env.simulation.twin`), played alternately with the
  default one, and the ratio of their wall times (the same episode bit for bit).

The truck alone is timed ``TRUCK_REPEATS`` times (median) right after each episode;
``--repeat N`` plays every episode N times, and reports the run with the median wall time
and the median of the rounds' ratios to the truck (the machine's speed drifts by tens of
per cent within minutes; a ratio taken within one round is steadier).

    python bench/env_speed.py [--seed 1] [--repeat 1] [--json out.json] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import hislo_env  # noqa: E402, F401
from hislo_env.agents import make_policy  # noqa: E402
from hislo_env.envs.contract import SEAT_TOTAL  # noqa: E402
from hislo_env.evaluation.episode import run_episode  # noqa: E402
from hislo_env.evaluation.results import write_json  # noqa: E402
from hislo_env.model.truck import TruckModel, TruckSetup  # noqa: E402
from hislo_env.simulation import loading, twin  # noqa: E402

# The truck alone is timed this many times (median): one timing varies by up to 20 %.
TRUCK_REPEATS = 3

POLICIES = {
    "impulse (full rate, top)": ("impulse", {}),
    "slow low (20 %, 1.8 m)": ("constant", {"rate_fraction": 0.2, "height_m": 1.8}),
}


class _TimedMujoco:
    """Stand-in for the `mujoco` module inside `loading` that times `mj_step`."""

    def __init__(self):
        self.seconds = 0.0
        self.calls = 0
        self.models: dict[int, int] = {}  # calls per model (the scene's, the truck twin's)

    def __getattr__(self, name):
        return getattr(mujoco, name)

    def mj_step(self, m, d):
        t = time.perf_counter()
        mujoco.mj_step(m, d)
        self.seconds += time.perf_counter() - t
        self.calls += 1
        self.models[id(m)] = self.models.get(id(m), 0) + 1


def measure(label: str, name: str, params: dict, seed: int, profile: bool, use_twin: bool = True) -> dict:
    env = gym.make(hislo_env.ENV_ID)
    policy = make_policy(name, **params)
    env.unwrapped.sim.use_twin = use_twin
    env.reset(seed=seed)
    timed = _TimedMujoco()
    loading.mujoco = twin.mujoco = timed
    prof = cProfile.Profile() if profile else None
    try:
        if prof:
            prof.enable()
        ep = run_episode(env, policy, seed)
        if prof:
            prof.disable()
    finally:
        loading.mujoco = twin.mujoco = mujoco
    sim = env.unwrapped.sim
    sim_s = ep.final_info["time_s"]
    stepped_s = sim_s - ep.final_info["fast_forward_s"]
    timers = {}  # MuJoCo's stage timers of the scene's and the twin's steps, per physics step
    for e in mujoco.mjtTimer.__members__.values():
        if int(e) >= len(sim.data.timer):
            continue
        total = sum(d.timer[int(e)].duration for d in (sim.data, sim.twin.data) if d.timer[int(e)].number)
        if total:
            timers[e.name.replace("mjTIMER_", "").lower()] = 1e6 * total / max(timed.calls, 1)
    out = {
        "case": label,
        "policy": name,
        "params": params,
        "seed": seed,
        "simulated_s": sim_s,
        "stepped_s": stepped_s,
        "fast_forward_s": ep.final_info["fast_forward_s"],
        "wall_s": ep.wall_s,
        "real_time_factor": sim_s / ep.wall_s,
        "stepped_real_time_factor": stepped_s / ep.wall_s,
        "env_steps": ep.steps,
        "env_steps_per_s": ep.steps / ep.wall_s,
        "physics_steps": timed.calls,
        "use_twin": use_twin,
        "twin_steps": timed.models.get(id(sim.twin.model), 0),
        "mj_step_wall_s": timed.seconds,
        "env_overhead": (ep.wall_s - timed.seconds) / timed.seconds,
        "mj_step_us": 1e6 * timed.seconds / max(timed.calls, 1),
        "mujoco_stage_us_per_step": timers,
        "seat_vdv_total": float(ep.final_info["seat_vdv"][SEAT_TOTAL]),
        "spilled_t": ep.final_info["mass_spilled_kg"] / 1e3,
    }
    if prof:
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(12)
        out["python_profile"] = s.getvalue()
    env.close()
    return out


def truck_alone_us_per_step(env_cfg: dict, n_steps: int) -> float:
    """Wall time (us) of one bare `mj_step` of the truck alone, built from the env's own
    truck, ground, operator and simulation configs (same integrator and timestep), after
    an impact-like start, measured in the same run as the env: the reference its cost
    is expressed against, robust to how fast the machine is today (the median of
    TRUCK_REPEATS timings of ``n_steps`` steps each)."""
    setup = TruckSetup.default(
        env_cfg["truck"], env_cfg["ground"], env_cfg["operator"], env_cfg["simulation"]
    )
    truck = TruckModel(setup)
    timings = []
    for _ in range(TRUCK_REPEATS):
        d = mujoco.MjData(truck.model)
        d.qpos[:] = truck.empty_qpos
        d.qvel[2] = -0.5
        t0 = time.perf_counter()
        for _ in range(n_steps):
            mujoco.mj_step(truck.model, d)
        timings.append(1e6 * (time.perf_counter() - t0) / n_steps)
    return float(np.median(timings))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=1, help="play each episode this many times (median)")
    ap.add_argument("--json", help="write the results to this file")
    ap.add_argument("--profile", action="store_true", help="also print the top Python functions")
    args = ap.parse_args()
    rows = []
    env = gym.make(hislo_env.ENV_ID).unwrapped
    env_cfg, dt = env.cfg.model_dump(), env.sim.dt
    env.close()
    for label, (name, params) in POLICIES.items():
        runs, scene_only = [], []
        for _ in range(max(args.repeat, 1)):  # alternately: the machine's drift hits all three alike
            runs.append(measure(label, name, params, args.seed, args.profile))
            r = runs[-1]
            r["truck_alone_us_per_step"] = truck_alone_us_per_step(env_cfg, r["physics_steps"])
            scene_only.append(measure(label, name, params, args.seed, False, use_twin=False))
        for r in runs:
            # The truck alone over the same number of physics steps the env stepped (in the same round) ...
            r["cost_vs_truck_alone"] = (1e6 * r["wall_s"] / r["physics_steps"]) / r["truck_alone_us_per_step"]
            # ... and over the episode's simulated time, stepping all of it.
            truck_wall_s = 1e-6 * r["truck_alone_us_per_step"] * r["simulated_s"] / dt
            r["cost_vs_truck_alone_simulated_time"] = r["wall_s"] / truck_wall_s
            r["mj_step_vs_truck_alone_simulated_time"] = r["mj_step_wall_s"] / truck_wall_s
        walls = [r["wall_s"] for r in runs]
        row = sorted(runs, key=lambda r: r["wall_s"])[len(runs) // 2]
        row["repeats_wall_s"] = walls
        # The ratios of each round (the env and the truck timed one after the other) and their
        # median: steadier than a ratio of medians when the machine drifts.
        for key in (
            "cost_vs_truck_alone",
            "cost_vs_truck_alone_simulated_time",
            "mj_step_vs_truck_alone_simulated_time",
        ):
            row[f"{key}_per_round"] = [r[key] for r in runs]
            row[key] = float(np.median(row[f"{key}_per_round"]))
        row["without_twin_wall_s"] = [r["wall_s"] for r in scene_only]
        row["twin_speedup_per_round"] = [
            b["wall_s"] / a["wall_s"] for a, b in zip(runs, scene_only, strict=True)
        ]
        row["twin_speedup"] = float(np.median(row["twin_speedup_per_round"]))
        # The same episode: the twin changes the cost, never the floats.
        row["without_twin_same_episode"] = all(
            r["seat_vdv_total"] == row["seat_vdv_total"] and r["spilled_t"] == row["spilled_t"]
            for r in scene_only
        )
        rows.append(row)
    print(
        f"{'case':26s} {'sim s':>6s} {'wall s':>7s} {'RTF':>6s} {'RTF stepped':>11s} "
        f"{'steps/s':>8s} {'mj_step us':>10s} {'overhead':>9s} {'truck us':>9s} {'x truck':>8s} "
        f"{'x truck sim':>11s} {'physics x truck sim':>19s}"
    )
    for r in rows:
        print(
            f"{r['case']:26s} {r['simulated_s']:6.1f} {r['wall_s']:7.2f} "
            f"{r['real_time_factor']:6.1f} {r['stepped_real_time_factor']:11.1f} "
            f"{r['env_steps_per_s']:8.1f} {r['mj_step_us']:10.1f} {100 * r['env_overhead']:8.1f}% "
            f"{r['truck_alone_us_per_step']:9.1f} {r['cost_vs_truck_alone']:8.2f} "
            f"{r['cost_vs_truck_alone_simulated_time']:11.2f} "
            f"{r['mj_step_vs_truck_alone_simulated_time']:19.2f}"
        )
    print(
        "x truck: env wall time per stepped physics step / the truck alone's bare mj_step "
        "(same integrator and timestep, same run);\nx truck sim: env wall time / the truck "
        "alone's over the episode's simulated time (the env fast-forwards a truck at rest);\nphysics x "
        "truck sim: the env's mj_step calls alone, the same way (what the env would cost with no Python)"
    )
    for r in rows:
        print(
            f"{r['case']}: {r['twin_steps']} of {r['physics_steps']} physics steps on the truck twin; "
            f"without it (the whole scene stepped) {np.median(r['without_twin_wall_s']):.2f} s: "
            f"{r['twin_speedup']:.2f}x "
            f"(rounds {', '.join(f'{x:.2f}' for x in r['twin_speedup_per_round'])}); same episode: "
            f"{r['without_twin_same_episode']}"
        )
    if args.repeat > 1:
        for r in rows:
            print(
                f"{r['case']}: wall of the {args.repeat} runs (s): "
                + ", ".join(f"{w:.2f}" for w in r["repeats_wall_s"])
                + "; x truck sim per round: "
                + ", ".join(f"{w:.2f}" for w in r["cost_vs_truck_alone_simulated_time_per_round"])
                + "; physics x truck sim per round: "
                + ", ".join(f"{w:.2f}" for w in r["mj_step_vs_truck_alone_simulated_time_per_round"])
                + " (the table gives their medians)"
            )
    for r in rows:
        stages = ", ".join(
            f"{k} {v:.1f}"
            for k, v in r["mujoco_stage_us_per_step"].items()
            if k
            in (
                "step",
                "forward",
                "position",
                "constraint",
                "pos_collision",
                "col_broad",
                "col_narrow",
                "pos_kinematics",
            )
        )
        print(f"\n{r['case']}: MuJoCo stages, us per physics step: {stages}")
        if "python_profile" in r:
            print(r["python_profile"])
    if args.json:
        write_json(args.json, rows)


if __name__ == "__main__":
    main()
