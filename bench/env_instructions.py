"""The full env's cost against the truck alone, counted in instructions (valgrind's
callgrind): a machine-independent form of bench/env_speed.py's ratio.

Wall-clock ratios on these shared machines move by 20-30 % from run to run (the host's
load is invisible from inside), and by several times between machines. An instruction
count is the same every time for the same binaries and inputs, whatever else the machine
does. It is not the time: MuJoCo's tight loops retire more instructions per cycle than
the Python and numpy glue, so the instruction ratio is lower than the wall-clock one.
Both are reported (docs/environment.md, Performance).

For each case (the default two-pass episode of seed 1: impulse, and slow low dumping at
20 % of the rate from 1.8 m), one process each under callgrind:

- ``setup``: imports, the env built and reset, the compiled kernels loaded (subtracted
  from the others);
- ``twin``: the episode, as the env plays it (the truck twin stepping the quiet steps);
- ``scene``: the same episode with the whole scene stepped throughout (``use_twin =
  False``; the same floats);
- ``truck``: the truck alone (the env's own truck, ground, operator and integrator
  configs) stepped over the episode's whole simulated time.

Reported: the instructions of each, the env's over the truck's (``x truck sim``, the
issue's measure: same integrator, timestep and simulated time), and the share inside
``mj_step`` (from ``callgrind_annotate``). ``--workers`` processes run at once (each is
single-threaded; about 4-6 min each under callgrind here).

    python bench/env_instructions.py --json docs/results/env_instructions.json \\
        --txt docs/results/env_instructions.txt
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

CASES = {
    "impulse (full rate, top)": ("impulse", {}),
    "slow low (20 %, 1.8 m)": ("constant", {"rate_fraction": 0.2, "height_m": 1.8}),
}
MODES = ("setup", "twin", "scene", "truck")

# The program each callgrind process runs: argv = case, mode, seed.
CHILD = r"""
import json, os, sys
os.environ.setdefault("OMP_NUM_THREADS", "1")
import gymnasium as gym, mujoco, numpy as np
import hislo_env
from hislo_env.agents.scripted import make_policy
from hislo_env.model.truck import TruckModel, TruckSetup
name, params, mode, seed = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], int(sys.argv[4])
policy = make_policy(name, **params)
env = gym.make(hislo_env.ENV_ID)
sim = env.unwrapped.sim
sim.use_twin = mode != "scene"
obs, info = env.reset(seed=seed)
# Every compiled kernel the episode calls, loaded in every mode (setup included: loading one
# from numba's cache is setup, not the episode's cost); none of these calls changes the state.
from hislo_env.iso2631 import StreamingSpineDose, StreamingWeighting
sim.pile._slumped(np.zeros(sim.pile.heights_m.shape))
sim.pile._ceiling(np.zeros((0, 3)), np.zeros(0))
sim.pile.heights_at(np.zeros(1), np.zeros(1))
sim._first_clear(np.zeros((1, 2)), 0.0, 0.1, 0.0)
StreamingWeighting(1.0 / sim.dt).process(np.zeros((2, 3)))
StreamingSpineDose(1.0 / sim.dt).process(np.zeros(2))
cfg = env.unwrapped.cfg.model_dump()
truck = TruckModel(TruckSetup.default(cfg["truck"], cfg["ground"], cfg["operator"], cfg["simulation"]))
d = mujoco.MjData(truck.model)
d.qpos[:] = truck.empty_qpos
d.qvel[2] = -0.5  # as bench/env_speed.py: an impact-like start
out = {"mujoco": mujoco.__version__}
if mode in ("twin", "scene"):
    done = False
    while not done:
        obs, r, term, trunc, info = env.step(policy.act(obs, env.unwrapped.action_limits))
        done = term or trunc
    out.update(
        simulated_s=float(info["time_s"]),
        physics_steps_in_simulated_time=int(round(info["time_s"] / sim.dt)),
        twin_steps=sim.twin.steps,
        seat_vdv_total=float(info["seat_vdv"][-1]),
    )
elif mode == "truck":
    for _ in range(int(sys.argv[5])):
        mujoco.mj_step(truck.model, d)
print("RESULT " + json.dumps(out))
"""


def _run(args: tuple[str, dict, str, int, int, Path]) -> dict:
    name, params, mode, seed, n_truck, workdir = args
    out = workdir / f"{name}.{mode}.cg"
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={out}",
        sys.executable,
        "-c",
        CHILD,
        name,
        json.dumps(params),
        mode,
        str(seed),
        str(n_truck),
    ]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"{name} {mode}: callgrind run failed:\n{p.stderr[-2000:]}")
    total = int(re.findall(r"Collected : (\d+)", p.stderr)[-1])
    result = json.loads(re.findall(r"RESULT (.*)", p.stdout)[-1])
    ann = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", str(out)], capture_output=True, text=True, check=False
    ).stdout
    m = re.search(r"^\s*([\d,]+) \([\d.]+%\)\s+\?\?\?:mj_step \[", ann, re.MULTILINE)
    mj_step = int(m.group(1).replace(",", "")) if m else 0
    return {"mode": mode, "instructions": total, "mj_step_instructions": mj_step,
            "wall_s_under_callgrind": time.perf_counter() - t0, **result}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--txt", type=Path, default=None)
    args = ap.parse_args(argv)
    for tool in ("valgrind", "callgrind_annotate"):
        if shutil.which(tool) is None:
            ap.error(f"{tool} is not installed (Debian: apt install valgrind)")
    import mujoco

    rows = {}
    t0 = time.perf_counter()
    # numba's on-disk cache (``cache=True``) holds machine code per CPU: the one valgrind
    # emulates (no AVX-512, LLVM's "haswell" here) gets its own entries, which a process
    # outside valgrind does not write. After a change of the kernels' source the first
    # process under valgrind compiles them (about 1 G instructions a kernel): that must not
    # be counted in whichever callgrind run comes first, so a process under valgrind's
    # uninstrumented tool (`none`, a few times faster) plays the episode first and brings
    # that cache up to date for every kernel and argument type it meets.
    # (Do not edit the package while the bench runs: numba recompiles a changed file's kernels.)
    name, params = next(iter(CASES.values()))
    subprocess.run(["valgrind", "--tool=none", sys.executable, "-c", CHILD, name, json.dumps(params), "twin",
                    str(args.seed), "0"], check=True, capture_output=True)  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.workers) as pool:
        work = Path(tmp)
        # The episode first (it says how many steps the truck alone must take), then the rest.
        first = {
            label: pool.submit(_run, (name, params, "twin", args.seed, 0, work))
            for label, (name, params) in CASES.items()
        }
        later = {}
        for label, (name, params) in CASES.items():
            twin = first[label].result()
            n = twin["physics_steps_in_simulated_time"]
            later[label] = {
                mode: pool.submit(_run, (name, params, mode, args.seed, n, work))
                for mode in ("setup", "scene", "truck")
            }
            rows[label] = {"twin": twin}
        for label in CASES:
            for mode, fut in later[label].items():
                rows[label][mode] = fut.result()
    wall = time.perf_counter() - t0
    results = []
    lines = [
        f"Instructions (callgrind) of the default two-pass episode, seed {args.seed}, against the truck "
        "alone over the same simulated time (same integrator and timestep); setup subtracted.",
        "",
        f"{'case':26s} {'episode G':>10s} {'scene throughout G':>19s} {'truck alone G':>14s} "
        f"{'x truck sim':>12s} {'without twin':>13s} {'in mj_step':>11s}",
    ]
    for label, r in rows.items():
        base = r["setup"]["instructions"]
        ep, scene, truck = (r[m]["instructions"] - base for m in ("twin", "scene", "truck"))
        res = {
            "case": label,
            "policy": CASES[label][0],
            "params": CASES[label][1],
            "seed": args.seed,
            "simulated_s": r["twin"]["simulated_s"],
            "truck_steps": r["twin"]["physics_steps_in_simulated_time"],
            "twin_steps": r["twin"]["twin_steps"],
            "episode_instructions": ep,
            "episode_without_twin_instructions": scene,
            "truck_alone_instructions": truck,
            "cost_vs_truck_alone_simulated_time": ep / truck,
            "cost_vs_truck_alone_simulated_time_without_twin": scene / truck,
            "mj_step_share": r["twin"]["mj_step_instructions"] / ep,
            "same_episode_without_twin": r["twin"]["seat_vdv_total"] == r["scene"]["seat_vdv_total"],
            "runs": r,
        }
        results.append(res)
        lines.append(
            f"{label:26s} {ep / 1e9:10.2f} {scene / 1e9:19.2f} {truck / 1e9:14.2f} "
            f"{res['cost_vs_truck_alone_simulated_time']:12.2f} "
            f"{res['cost_vs_truck_alone_simulated_time_without_twin']:13.2f} "
            f"{100 * res['mj_step_share']:10.0f}%"
        )
    lines.append(
        f"{len(CASES) * len(MODES)} callgrind runs in {wall:.0f} s on {args.workers} workers; "
        f"MuJoCo {mujoco.__version__}; the same episode with and without the twin: "
        f"{all(r['same_episode_without_twin'] for r in results)}"
    )
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.txt:
        args.txt.write_text(text)
    if args.json:
        from hislo_env.evaluation.results import write_json

        write_json(
            args.json,
            {
                "results": results,
                "wall_s": wall,
                "command": " ".join(["python", "bench/env_instructions.py", *(argv or sys.argv[1:])]),
                "mujoco": mujoco.__version__,
                "cpu_flags_avx512": "avx512f" in Path("/proc/cpuinfo").read_text()
                if os.path.exists("/proc/cpuinfo")
                else None,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
