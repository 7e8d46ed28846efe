"""What domain randomisation costs per episode on GentleDump-v2: recompiling the scene for
an episode's conditions and writing its initial payload, against one episode.

    python bench/conditions_cost.py [--repeat 5]

Prints the median wall times (one core) of: building the simulation for a drawn condition
set (truck, scene, lump pool, meter), the reset that writes a new initial payload (heap,
payload, static pose), the nominal env's reset, and one impulse episode of the nominal
env, the whole reset of an env with ``randomize="default"`` (draw, checks, build, payload),
and the ratio of that reset to the episode.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import hislo_env  # noqa: E402, F401
from hislo_env.agents import make_policy  # noqa: E402
from hislo_env.config import conditions as cl  # noqa: E402
from hislo_env.evaluation.rollout import rollout  # noqa: E402
from hislo_env.simulation.loading import LoadingSim  # noqa: E402


def _median_s(fn, repeat: int) -> float:
    times = []
    for k in range(repeat):
        t0 = time.perf_counter()
        fn(k)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    env = gym.make("hislo/GentleDump-v2")
    cfg = env.unwrapped.cfg
    spec = cl.randomization_spec("default")
    drawn = [cl.resolve(cl.draw(spec, np.random.default_rng(k)), cfg) for k in range(args.repeat)]
    sims = []
    build = _median_s(lambda k: sims.append(LoadingSim(cfg, conditions=drawn[k])), args.repeat)
    payload = _median_s(
        lambda k: sims[k].reset(np.random.default_rng(k), drawn[k].initial_payload_kg), args.repeat
    )
    plain = _median_s(lambda k: env.reset(seed=k), args.repeat)
    randomized = gym.make("hislo/GentleDump-v2", randomize=spec)
    whole = _median_s(lambda k: randomized.reset(seed=k), args.repeat)
    policy = make_policy("impulse")
    episode = _median_s(lambda k: rollout(env, policy, 1000 + k), max(1, args.repeat // 2))
    print(f"build the simulation for drawn conditions: {build * 1e3:.0f} ms")
    print(f"reset writing a new initial payload (heap, payload, static pose): {payload * 1e3:.1f} ms")
    print(f"reset of the nominal env: {plain * 1e3:.1f} ms")
    print(f"reset of an env with randomize='default' (draw, check, build, payload): {whole * 1e3:.0f} ms")
    print(f"one impulse episode (nominal): {episode:.2f} s")
    print(f"per episode with new conditions: {100 * whole / episode:.1f} % of an episode")


if __name__ == "__main__":
    main()
