"""What makes a lump spill in the full env, and the fast tier's spill model fitted to it.

The full env traces every lump it wakes (`MaterialModel.lump_trace`: where and when it
enters the physics, its size, the material already in the body, and whether it settled or
spilled). A per-lump logistic regression of the outcome, by maximum likelihood
(scipy.optimize, trust-region Newton with the exact gradient and Hessian; standard errors
from the inverse Hessian),
on features that mean the same on both tiers:

- ``body_t``: material in the truck body when the lump arrives (t);
- ``forward_m``: its landing point's x forward of the payload's design centre (truck frame, m);
- ``radius_m``: its radius (m);
- ``impact_mps``: its speed when it reaches what lies under it (m/s; for the record: the
  full env's spill hardly depends on it once the others are known, docs/environment.md).

gives the fast tier's probability that a landing lump spills
(`hislo_env.simulation.spill.spill_probability`). Traces are JSON lines, one episode a line,
so a fit can be repeated without re-running the full env (`hislo-fit-fast --spill`).
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Iterable
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

from hislo_env.evaluation import fidelity
from hislo_env.simulation.loading import INSERT_HEIGHT_M

# The features of the fast tier's model, in the order of its coefficients after the intercept.
FEATURES = ("body_t", "forward_m", "radius_m")
ALL_FEATURES = (*FEATURES, "impact_mps")


def trace_episode(env: gym.Env, spec: str, seed: int) -> dict:
    """One full-env episode of ``spec`` with its lumps traced: the `fidelity.summary` row
    and the lumps' records (as columns)."""
    material = env.unwrapped.sim.material
    material.lump_trace = []
    try:
        row = fidelity.summary(env, spec, seed)
        records = [dataclasses.asdict(r) for r in material.lump_trace]
    finally:
        material.lump_trace = None
    g = float(-env.unwrapped.sim.scene.model.opt.gravity[2])
    centre = float(env.unwrapped.sim.scene.truck.layout.payload_cg_x_m)
    cols = {k: [r[k] for r in records] for k in records[0]} if records else {}
    cols["forward_m"] = (np.array(cols.get("x_m", []), dtype=float) - centre).tolist()
    spilled = sum(
        m for m, o in zip(cols.get("mass_kg", []), cols.get("outcome", []), strict=True) if o == "spilled"
    )
    if abs(spilled - row["spilled_kg"]) > 1e-6 * max(1.0, row["spilled_kg"]):
        raise RuntimeError(
            f"spill trace of {spec} seed {seed}: {spilled} kg traced, ledger {row['spilled_kg']} kg"
        )
    return {
        "policy": spec,
        "seed": int(seed),
        "row": row,
        "lumps": cols,
        "g_mps2": g,
        "mujoco": mujoco.__version__,
    }


def collect(path: Path, specs: Iterable[str], seeds: Iterable[int], progress: bool = True) -> list[dict]:
    """Traces of every (spec, seed) in ``path`` (JSON lines), running those not there yet."""
    from tqdm import tqdm

    import hislo_env

    path = Path(path)
    have = read(path) if path.exists() else []
    done = {(t["policy"], t["seed"]) for t in have}
    jobs = [(s, int(k)) for s in specs for k in seeds if (s, int(k)) not in done]
    if jobs:
        env = gym.make(hislo_env.ENV_ID)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("a") as f:
            for spec, seed in tqdm(jobs, desc="full-env spill traces", disable=not progress):
                t0 = time.perf_counter()
                tr = trace_episode(env, spec, seed)
                tr["wall_s"] = time.perf_counter() - t0
                f.write(json.dumps(tr) + "\n")
                f.flush()
                have.append(tr)
    want = {(s, int(k)) for s in specs for k in seeds}
    return [t for t in have if (t["policy"], t["seed"]) in want]


def read(path: Path) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]


def design(traces: list[dict], features: tuple[str, ...] = FEATURES) -> tuple[np.ndarray, np.ndarray]:
    """(X, y): the lumps' features (body in t) and whether each spilled."""
    X, y = [], []
    for t in traces:
        c = t["lumps"]
        if not c:
            continue
        cols = []
        for f in features:
            if f == "body_t":
                cols.append(np.asarray(c["body_kg"], dtype=float) / 1000.0)
            elif f == "impact_mps":
                # a lump enters the physics INSERT_HEIGHT_M above what lies under it and
                # falls that far more (one lifted out of the pile or inserted late, less)
                vz = np.asarray(c["vz_mps"], dtype=float)
                cols.append(np.sqrt(vz * vz + 2.0 * t.get("g_mps2", 9.81) * INSERT_HEIGHT_M))
            else:
                cols.append(np.asarray(c[f], dtype=float))
        X.append(np.column_stack(cols))
        y.append(np.array([o == "spilled" for o in c["outcome"]], dtype=float))
    return np.vstack(X), np.concatenate(y)


def fit_logistic(X: np.ndarray, y: np.ndarray) -> dict:
    """Maximum-likelihood logistic regression of ``y`` on ``X`` (with an intercept): the
    coefficients, their standard errors (inverse Hessian at the optimum) and the negative
    log-likelihood, with that of the intercept alone. The likelihood is convex: scipy's
    trust-region Newton method with the exact gradient and Hessian, on standardised
    features (the material in the body spans 0-200 t, a radius 0.2-0.8 m)."""
    from scipy.optimize import minimize
    from scipy.special import expit

    X = np.asarray(X, dtype=float)
    mu, sd = X.mean(axis=0), X.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    Z = np.column_stack((np.ones(len(X)), (X - mu) / sd))

    def nll(b):
        s = Z @ b
        return float(np.sum(np.logaddexp(0.0, s) - y * s)), Z.T @ (expit(s) - y)

    def hess(b):
        p = expit(Z @ b)
        return (Z * (p * (1 - p))[:, None]).T @ Z

    p0 = min(max(float(np.mean(y)), 1e-9), 1 - 1e-9)
    b0 = np.zeros(Z.shape[1])
    b0[0] = np.log(p0 / (1 - p0))
    res = minimize(nll, b0, jac=True, hess=hess, method="trust-exact", options={"gtol": 1e-6})
    # back to the features' own units: s = c0 + sum c_k (x_k - mu_k) / sd_k
    T = np.eye(Z.shape[1])
    T[0, 1:] = -mu / sd
    T[1:, 1:] = np.diag(1.0 / sd)
    coef = T @ res.x
    cov = T @ np.linalg.inv(hess(res.x)) @ T.T
    null = float(np.sum(np.logaddexp(0.0, b0[0]) - y * b0[0]))
    return {
        "coef": coef.tolist(),
        "se": np.sqrt(np.diag(cov)).tolist(),
        "nll": float(res.fun),
        "nll_intercept_only": null,
        "n_lumps": int(len(y)),
        "n_spilled": int(np.sum(y)),
        "converged": bool(res.success),
    }


def binned(X: np.ndarray, y: np.ndarray, mass: np.ndarray, column: int, edges) -> list[dict]:
    """The spilled fraction of the mass in bins of one feature (the study's table): ``y`` the
    lumps' outcomes (0 or 1), or a model's probabilities for them."""
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (X[:, column] >= a) & (X[:, column] < b)
        if sel.any():
            out.append(
                {
                    "from": float(a),
                    "to": float(b),
                    "lumps": int(sel.sum()),
                    "spilled_mass_fraction": float((mass[sel] * y[sel]).sum() / mass[sel].sum()),
                }
            )
    return out


def policy_effect(spilled_kg: dict[str, dict[int, float]]) -> dict:
    """Does the policy change the spillage, beyond what episodes scatter by? ``spilled_kg``
    maps each policy to its episodes' spillage by seed (one env, the same seeds for all).

    Over the seeds every policy has: each policy's mean and standard error (t), and three
    tests of "all policies spill alike": Kruskal-Wallis (ranks, no normality), Friedman
    (ranks within each seed: a seed's lumps are drawn from the same stream for every
    policy) and one-way ANOVA (scipy.stats). The pooled within-policy standard deviation
    gives the smallest difference between two policies' means that these seeds resolve
    (two-sided 5 %, power 80 %: 2.8 sd sqrt(2 / n))."""
    from scipy import stats

    seeds = sorted(set.intersection(*(set(v) for v in spilled_kg.values())))
    if len(spilled_kg) < 2 or len(seeds) < 3:
        raise ValueError(
            f"policy_effect needs >= 2 policies on >= 3 common seeds, got {len(spilled_kg)} on {len(seeds)}"
        )
    names = list(spilled_kg)
    M = np.array([[spilled_kg[p][k] / 1000.0 for k in seeds] for p in names])
    n = len(seeds)
    pooled_sd = float(np.sqrt(np.mean(M.var(axis=1, ddof=1))))
    return {
        "seeds": seeds,
        "per_policy_t": {
            p: {"mean": float(r.mean()), "se": float(r.std(ddof=1) / np.sqrt(n)), "n": n}
            for p, r in zip(names, M, strict=True)
        },
        "pooled_sd_t": pooled_sd,
        "resolvable_difference_t": float(2.8 * pooled_sd * np.sqrt(2.0 / n)),
        "kruskal_p": float(stats.kruskal(*M).pvalue),
        "friedman_p": float(stats.friedmanchisquare(*M).pvalue) if len(names) >= 3 else float("nan"),
        "anova_p": float(stats.f_oneway(*M).pvalue),
    }


def against_scripted(episodes: dict[int, float], spilled_kg: dict[str, dict[int, float]]) -> dict:
    """One policy's spillage (``episodes``: seed -> kg, e.g. a trained agent's evaluation)
    against the scripted policies' mean on the same seeds: both means (t), the paired
    difference with its standard error, and the Wilcoxon signed-rank p value."""
    from scipy import stats

    seeds = sorted(set(episodes).intersection(*(set(v) for v in spilled_kg.values())))
    if len(seeds) < 3:
        raise ValueError(f"against_scripted needs >= 3 seeds shared with the scripted rows, got {len(seeds)}")
    a = np.array([episodes[k] for k in seeds]) / 1000.0
    s = np.array([np.mean([v[k] for v in spilled_kg.values()]) for k in seeds]) / 1000.0
    d = a - s
    return {
        "n": len(seeds),
        "mean_t": float(a.mean()),
        "scripted_mean_t": float(s.mean()),
        "difference_t": float(d.mean()),
        "difference_se_t": float(d.std(ddof=1) / np.sqrt(len(d))),
        # (all differences zero: nothing to test, and scipy would return nan)
        "wilcoxon_p": float(stats.wilcoxon(a, s).pvalue) if np.any(d != 0) else 1.0,
    }
