"""Where a full-env physics step with lumps in it goes: each lump the scene has awake, by what
it does in that step, and a least-squares cost model of the step's wall time.

The full env steps the truck twin when no lump is in the physics (docs/environment.md, "The
truck twin"); the other steps, the scene's, cost several times the truck's. For every scene
step of the default two-pass episode (impulse, and slow low dumping: constant 20 %, 1.8 m)
this records the wall time of its `mj_step` and its awake lumps, each in one of three states:

- **in contact**: in a contact of the step's last evaluation (with the body, the heap's
  columns or another lump);
- **airborne after a contact**: out of contact, having touched something since it entered
  the physics (a bounce, a roll over an edge);
- **falling since its insertion**: not yet touched anything (the free fall from its
  insertion height, INSERT_HEIGHT_M above what lies under it, to its first contact).

The fit ``us = a + b n_awake + c n_rows`` (numpy lstsq; n_awake the awake lumps, n_rows the
step's constraint rows) splits the scene's cost into a base, a cost per lump in the physics
(its kinematics, collision tests and integration, whatever it does) and a cost per
constraint row (contacts: their Jacobians and the solver). A lump falling since its
insertion has no rows, so ``b n_falling`` summed over the episode is what a flight model
that kept falling lumps out of the physics until their first contact could save at most,
as a share of the episode's wall time. (Counts per state are collinear, lumps in contact
bring the rows: a fit on them alone gives unsteady splits.) Timing, so a bench: the shares
are steadier than the microseconds.

    python bench/scene_step_cost.py [--seed 1] [--json docs/results/scene_step_cost.json]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import hislo_env  # noqa: E402
from hislo_env.agents import make_policy  # noqa: E402
from hislo_env.evaluation.episode import run_episode  # noqa: E402
from hislo_env.evaluation.results import publish  # noqa: E402
from hislo_env.simulation import loading, twin  # noqa: E402

POLICIES = {
    "impulse (full rate, top)": ("impulse", {}),
    "slow low (20 %, 1.8 m)": ("constant", {"rate_fraction": 0.2, "height_m": 1.8}),
}


class _Recorder:
    """Stand-in for the `mujoco` module inside `loading`: times the scene's `mj_step` calls
    and sorts its awake lumps after each (the twin's steps pass through untimed)."""

    def __init__(self, scene_model: mujoco.MjModel, lump_body: np.ndarray):
        self.m, self.lump_body = scene_model, lump_body
        self.touched = np.zeros(scene_model.nbody, dtype=bool)
        self.awake_before = np.zeros(scene_model.nbody, dtype=bool)
        self.rows: list[tuple[float, int, int, int, int]] = []
        self.twin_s = 0.0

    def __getattr__(self, name):
        return getattr(mujoco, name)

    def mj_step(self, m, d):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d)
        wall = time.perf_counter() - t0
        if m is not self.m:
            self.twin_s += wall
            return
        awake = self.lump_body & (np.asarray(d.body_awake) == 1)
        self.touched[awake & ~self.awake_before] = False  # entered the physics since the last step
        self.awake_before = awake
        contact = np.zeros(self.m.nbody, dtype=bool)
        if d.ncon:
            geoms = np.array([c.geom for c in d.contact[: d.ncon]])
            contact[self.m.geom_bodyid[geoms.ravel()]] = True
        self.touched |= contact
        self.rows.append(
            (
                wall,
                int((awake & contact).sum()),
                int((awake & ~contact & self.touched).sum()),
                int((awake & ~contact & ~self.touched).sum()),
                int(d.nefc),
            )
        )


def measure(name: str, params: dict, seed: int) -> dict:
    env = gym.make(hislo_env.ENV_ID)
    policy = make_policy(name, **params)
    run_episode(env, policy, seed)  # warm: numba's kernels, MuJoCo's first allocations
    sim = env.unwrapped.sim
    m = sim.model
    lump_body = np.array(
        [(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith("lump") for b in range(m.nbody)]
    )
    rec = _Recorder(m, lump_body)
    loading.mujoco = twin.mujoco = rec
    try:
        ep = run_episode(env, policy, seed)
    finally:
        loading.mujoco = twin.mujoco = mujoco
    env.close()
    a = np.array(rec.rows)
    us = 1e6 * a[:, 0]
    X = np.column_stack((np.ones(len(a)), a[:, 1:4].sum(axis=1), a[:, 4]))
    coef, *_ = np.linalg.lstsq(X, us, rcond=None)
    falling_s = 1e-6 * coef[1] * a[:, 3].sum()
    return {
        "seed": seed,
        "episode_wall_s": ep.wall_s,
        "scene_steps": len(a),
        "scene_mj_step_s": float(a[:, 0].sum()),
        "twin_mj_step_s": rec.twin_s,
        "mean_scene_step_us": float(us.mean()),
        "mean_lumps": {
            "in_contact": float(a[:, 1].mean()),
            "airborne_after_contact": float(a[:, 2].mean()),
            "falling_since_insertion": float(a[:, 3].mean()),
        },
        "mean_nefc": float(a[:, 4].mean()),
        "cost_model_us": {"base": coef[0], "per_awake_lump": coef[1], "per_constraint_row": coef[2]},
        "cost_model_r2": float(1 - np.var(us - X @ coef) / np.var(us)),
        "falling_share_of_scene_steps": float(falling_s / a[:, 0].sum()),
        "falling_share_of_episode": float(falling_s / ep.wall_s),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json")
    ap.add_argument("--txt")
    args = ap.parse_args(argv)
    results = {label: measure(name, params, args.seed) for label, (name, params) in POLICIES.items()}
    lines = [f"full env, seed {args.seed}, MuJoCo {mujoco.__version__}: the scene's physics steps"]
    for label, r in results.items():
        c, n = r["cost_model_us"], r["mean_lumps"]
        lines += [
            f"{label}: {r['scene_steps']} scene steps, {r['mean_scene_step_us']:.0f} us each on average "
            f"({r['scene_mj_step_s']:.2f} s; the twin's steps {r['twin_mj_step_s']:.2f} s; "
            f"episode {r['episode_wall_s']:.2f} s)",
            f"  awake lumps per step: {n['in_contact']:.1f} in contact, "
            f"{n['airborne_after_contact']:.1f} airborne after a contact, "
            f"{n['falling_since_insertion']:.1f} falling since their insertion; "
            f"{r['mean_nefc']:.0f} constraint rows",
            f"  cost model (R^2 {r['cost_model_r2']:.2f}): {c['base']:.0f} us "
            f"+ {c['per_awake_lump']:.1f} per awake lump + {c['per_constraint_row']:.2f} per constraint row",
            f"  the falling lumps: {100 * r['falling_share_of_scene_steps']:.0f} % of the scene steps' time, "
            f"{100 * r['falling_share_of_episode']:.0f} % of the episode's wall time "
            "(what a flight model could save at most)",
        ]
    publish("\n".join(lines), args.txt, args.json, {"seed": args.seed, "cases": results})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
