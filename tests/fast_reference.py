"""Reference episodes of the fast tier (hislo/GentleDumpFast-v2): every step's observation,
reward and numeric info value of a few fixed-seed episodes, stored so that a change made
for speed can be shown to leave the results alone (tests/test_fast_tier.py).

    python tests/fast_reference.py            # compare the installed code with the fixture
    python tests/fast_reference.py --write    # (re)write it (only on purpose: say why in the commit)

The comparison is to ``RTOL`` of each quantity's largest magnitude over its episode, not
bit for bit: the fast tier's modal state is carried through eigenvector bases of condition
~5e5 at every payload change, so a product evaluated in another order (or another CPU's
vector instructions) moves the results by ~1e-14 of their size, and the per-step reward, a
difference of two nearly equal VDVs, by more than that relative to itself.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).parent / "fixtures" / "fast_tier_reference.npz"
RTOL = 1e-9
# The env configuration the episodes were played with, beyond the defaults: pinned where
# a default may change for reasons of its own (a changed physics parameter on purpose
# means rewriting the fixture).
CONFIG: dict = {}
# (policy spec of hislo_env.evaluation.fidelity, seed)
EPISODES: tuple[tuple[str, int], ...] = (
    ("impulse", 1),
    ("random", 5),
    ("lower-then-release:height_m=2.0,rate_fraction=0.5", 1003),
)


def play(spec: str, seed: int) -> dict[str, np.ndarray]:
    """One episode through gymnasium.make: arrays over its steps (the reset first)."""
    import gymnasium as gym

    import hislo_env
    from hislo_env.evaluation import fidelity
    from hislo_env.evaluation.rollout import rollout

    env = gym.make(hislo_env.FAST_ENV_ID, config=CONFIG)
    rows = []
    rollout(
        env,
        fidelity.actor_for(spec, seed),
        seed,
        on_reset=lambda obs, info: rows.append((obs, 0.0, False, False, info)),
        on_step=lambda st: rows.append((st.next_obs, st.reward, st.terminated, st.truncated, st.next_info)),
    )
    out = {
        "obs": np.array([r[0] for r in rows], dtype=np.float64),
        "reward": np.array([r[1] for r in rows], dtype=np.float64),
        "terminated": np.array([r[2] for r in rows]),
        "truncated": np.array([r[3] for r in rows]),
    }
    for key in rows[0][4]:
        values = [r[4][key] for r in rows]
        out["info." + key] = np.array(values, dtype=str if key == "phase" else None)
    return out


def key_of(spec: str, seed: int) -> str:
    return f"{spec}|{seed}"


def load() -> dict[str, dict[str, np.ndarray]]:
    with np.load(FIXTURE) as data:
        stored: dict[str, dict[str, np.ndarray]] = {}
        for name in data.files:
            episode, quantity = name.split("::")
            stored.setdefault(episode, {})[quantity] = data[name]
    return stored


def differences(expected: dict[str, np.ndarray], actual: dict[str, np.ndarray]) -> dict[str, float]:
    """Per quantity: the largest difference over the episode / the quantity's largest
    magnitude (inf if the shapes, the discrete values or the NaNs differ)."""
    out = {}
    for q in sorted(set(expected) | set(actual)):
        a, b = expected.get(q), actual.get(q)
        if a is None or b is None or a.shape != b.shape:
            out[q] = np.inf
        elif a.dtype.kind not in "fc":
            out[q] = 0.0 if np.array_equal(a, b) else np.inf
        elif not np.array_equal(np.isnan(a), np.isnan(b)):
            out[q] = np.inf
        else:
            ok = ~np.isnan(a)
            scale = max(np.abs(a[ok]).max(initial=0.0), np.abs(b[ok]).max(initial=0.0))
            d = np.abs(a[ok] - b[ok]).max(initial=0.0)
            out[q] = d / scale if scale > 0 else d
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite the fixture from the installed code")
    args = ap.parse_args(argv)
    episodes = {key_of(spec, seed): play(spec, seed) for spec, seed in EPISODES}
    if args.write:
        FIXTURE.parent.mkdir(parents=True, exist_ok=True)
        flat = {f"{e}::{q}": v for e, ep in episodes.items() for q, v in ep.items()}
        np.savez_compressed(FIXTURE, **flat)
        print(f"wrote {FIXTURE}")
        return 0
    stored = load()
    worst = 0.0
    for name, actual in episodes.items():
        diff = differences(stored[name], actual)
        q = max(diff, key=diff.get)
        worst = max(worst, diff[q])
        print(f"{name:60s} largest difference {diff[q]:.3g} of its scale ({q})")
    return 0 if worst <= RTOL else 1


if __name__ == "__main__":
    sys.exit(main())
