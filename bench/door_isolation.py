"""Why the fast tier's placement door lowers a fast dump's seat VDV: when its lumps leave,
or where.

With the slope landing's own parameters (configs/fast/slope.yaml), changing only the door
from ``throughput`` to ``placement`` lowers impulse's seat VDV (docs/environment.md, "Both
options together"). The placement door changes two things at once: *when* a lump leaves
(only once a place in the opening is clear of the lumps in flight, so the stream thins) and
*where* (at that clear place, instead of the throughput door's own random place of that
lump). This bench plays a third door that launches every lump exactly
when the placement door launched it (the same substeps, recorded from the placement door's
run of the same seeds) but at the throughput door's place of that lump: if its VDV is the
placement door's, the timing is the cause; if it is the throughput door's, the place is.
(Letting the placement door decide with lumps flying from other places would change its
timing too: whether a place is clear depends on where the earlier lumps are.)

The third door is a diagnostic, not a model option: it replaces the numpy reference of the
placement door's launch (`FastLoadingSim._launch_placement_numpy`) for this bench's runs,
and all three doors run the numpy launch (the compiled kernel gives the same floats for
the two real doors; tests/test_fast_door.py). The full env's figures beside them come from
docs/results/fidelity_full_rows.jsonl (the same policies and seeds).

    python bench/door_isolation.py [--seeds 1000..1019] [--json docs/results/door_isolation.json]
"""

from __future__ import annotations

import argparse
import json
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from hislo_env.agents import make_policy
from hislo_env.config import loader
from hislo_env.evaluation.results import write_json
from hislo_env.simulation import _kernels, fast

POLICIES = {
    "impulse": ("impulse", {}),
    "constant 20 %, 1.8 m": ("constant", {"rate_fraction": 0.2, "height_m": 1.8}),
}
FULL_ROWS = Path("docs/results/fidelity_full_rows.jsonl")
FULL_NAMES = {"impulse": "impulse", "constant 20 %, 1.8 m": "constant:rate_fraction=0.2,height_m=1.8"}


def _key(env, t_s) -> tuple[int, float]:
    """A control step of an env: the step's start time to the microsecond (the swing back
    ends on a time that rounds differently when the truck's motion differs)."""
    return int(env), round(float(t_s), 6)


@contextmanager
def numpy_launch(record: dict | None = None, replay: dict | None = None):
    """The numpy launch for both doors. ``record``: the placement door's launches, keyed by
    (env, the control step's start time), each (lump, substep). ``replay``: the placement
    door's launch replaced by those launches at the throughput door's places."""
    kernel = _kernels.launch
    take_off = fast.FastLoadingSim._take_off
    placement = fast.FastLoadingSim._launch_placement_numpy

    def recording(self, env, slot, lump, x, y, plan, row, s):
        record.setdefault(_key(env, self.time_s[env]), []).append((int(lump), int(s)))
        return take_off(self, env, slot, lump, x, y, plan, row, s)

    def replaying(self, idx, plan):
        rate = plan["rate"]
        for e, k in enumerate(idx.tolist()):
            self.door_kg[k] += rate[e].sum() * self.dt
            launches = replay.get(_key(k, self.time_s[k]), [])
            for j, (col, s) in enumerate(launches):
                xy = self.spot_m[k] + self.lump_off[k, col]  # the throughput door's place
                take_off(self, k, (self.f_head[k] + j) % self.MAX_FLYING, col, xy[0], xy[1], plan, e, s)
                self.dipper_kg[k] -= self.lump_m[k, col]
            if not launches:
                continue
            self.f_head[k] = (self.f_head[k] + len(launches)) % self.MAX_FLYING
            self.next_lump[k] += len(launches)
            self.dipper_kg[k] = max(self.dipper_kg[k], 0.0)
            if self.lump_cum[k, max(int(self.next_lump[k]) - 1, 0)] >= self.shovel.pass_mass_kg:
                self.dipper_kg[k] = 0.0

    _kernels.launch = None
    if record is not None:
        fast.FastLoadingSim._take_off = recording
    if replay is not None:
        fast.FastLoadingSim._launch_placement_numpy = replaying
    try:
        yield
    finally:
        _kernels.launch = kernel
        fast.FastLoadingSim._take_off = take_off
        fast.FastLoadingSim._launch_placement_numpy = placement


def play(fast_cfg, policy: str, params: dict, seeds: list[int]) -> dict:
    """One episode per seed in one batch: seat VDV x, y, z, total, loading time and return."""
    from hislo_env.envs.gentle_dump_fast import FastBatch

    batch = FastBatch(len(seeds), None, fast_cfg)
    actors = [make_policy(policy, **params) for _ in seeds]
    for a in actors:
        a.reset()
    idx = np.arange(len(seeds))
    obs, _ = batch.reset(idx, seeds)
    live = np.ones(len(seeds), dtype=bool)
    total = np.zeros(len(seeds))
    vdv = np.zeros((len(seeds), 4))
    time_s = np.zeros(len(seeds))
    while live.any():
        go = np.flatnonzero(live)
        actions = np.array([actors[k].act(obs[k], batch.action_limits) for k in go])
        o, r, te, tr, info = batch.step(go, actions)
        obs[go] = o
        total[go] += r
        vdv[go] = info["seat_vdv"]
        time_s[go] = info["cycle_time_s"]
        live[go[te | tr]] = False
    return {
        "seat_vdv": vdv.mean(axis=0).tolist(),
        "loading_time_s": float(time_s.mean()),
        "return": float(total.mean()),
        "seat_vdv_total_per_seed": vdv[:, 3].tolist(),
        "loading_time_s_per_seed": time_s.tolist(),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1000..1019", help="first..last")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    a, b = (int(v) for v in args.seeds.split(".."))
    seeds = list(range(a, b + 1))
    slope = loader.load("fast", "slope")
    placement = slope.model_copy(update={"door_model": "placement"})
    doors = {  # (config, what the launch does: None, record the placement door's, replay it)
        "throughput (slope.yaml)": (slope, None),
        "placement (slope.yaml, door only changed)": (placement, "record"),
        "placement's timing, throughput's places": (placement, "replay"),
    }
    full = [json.loads(line) for line in FULL_ROWS.read_text().splitlines() if line.strip()]
    out: dict = {"seeds": seeds, "policies": {}}
    for label, (policy, params) in POLICIES.items():
        rows = [r for r in full if r["policy"] == FULL_NAMES[label] and r["seed"] in seeds]
        res = {"full env": {
            "seat_vdv_total": float(np.mean([r["seat_vdv_total"] for r in rows])),
            "seat_vdv_z": float(np.mean([r["seat_vdv_z"] for r in rows])),
            "loading_time_s": float(np.mean([r["loading_time_s"] for r in rows])),
            "n": len(rows),
        }}  # fmt: skip
        print(f"{label} on seeds {a}-{b}: full env seat VDV total {res['full env']['seat_vdv_total']:.3f}, "
              f"z {res['full env']['seat_vdv_z']:.3f} ({len(rows)} episodes)")  # fmt: skip
        schedule: dict = {}
        for door, (cfg, mode) in doors.items():
            t0 = time.perf_counter()
            with numpy_launch(
                record=schedule if mode == "record" else None, replay=schedule if mode == "replay" else None
            ):
                r = play(cfg, policy, params, seeds)
            r["wall_s"] = time.perf_counter() - t0
            res[door] = r
            x, y, z, tot = r["seat_vdv"]
            print(f"  {door:44s} seat VDV x {x:.3f}  y {y:.3f}  z {z:.3f}  total {tot:.3f}; "
                  f"loading {r['loading_time_s']:.2f} s; return {r['return']:.3f}")  # fmt: skip
        out["policies"][label] = res
    if args.json:
        write_json(args.json, out, indent=1)
        print(f"written to {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
