"""Evaluate a policy on GentleDump: episodes, their metrics, the summary over seeds and
the dissertation's reference values beside them (what ``hislo-eval`` prints and writes,
and what ``hislo-sweep``, ``hislo-report`` and the benches reuse)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hislo_env.reference import dissertation as diss

SITES = ("seat", "lumbar", "cervical")
Z_SITES = ("cab_floor", "chassis", "body")
SCHEMA_VERSION = 1


def evaluate(
    actor,
    policy_label: str,
    params: dict,
    overrides: dict,
    episodes: int,
    seed: int,
    shift_hours: float,
    progress: bool = True,
    tier: str = "full",
    fast: str | None = None,
) -> dict:
    from tqdm import tqdm

    from hislo_env.envs import make_gentle_dump
    from hislo_env.envs.gentle_dump_fast import make_gentle_dump_fast
    from hislo_env.evaluation.episode import run_episode
    from hislo_env.evaluation.metrics import episode_metrics

    if tier not in ("full", "fast"):
        raise ValueError(f"tier must be 'full' or 'fast', got {tier!r}")
    if fast is not None and tier != "fast":
        raise ValueError(f"a fast-tier config ({fast!r}) needs the fast tier, not tier {tier!r}")
    if tier == "full":
        env = make_gentle_dump(overrides, record=True)
    else:
        env = make_gentle_dump_fast(overrides, record=True, fast=fast)
    fs = env.unwrapped.sample_rate_hz
    pass_kg = env.unwrapped.pass_mass_kg
    results, first_history = [], None
    for k in tqdm(
        range(episodes), desc=f"{policy_label}", unit="episode", disable=not progress, file=sys.stderr
    ):
        ep = run_episode(env, actor, seed + k)
        results.append(episode_metrics(ep, fs, pass_kg, shift_hours))
        if first_history is None:
            first_history = ep.history
    env.close()
    env_id = (
        env.spec.id if env.spec else ("hislo/GentleDump-v2" if tier == "full" else "hislo/GentleDumpFast-v2")
    )
    config = env.unwrapped.cfg.model_dump()
    summary = summarise(results)
    summary["normalised_score"] = normalised_score_of(results, env_id, config)
    out = {
        "schema_version": SCHEMA_VERSION,
        "policy": {"name": policy_label, "params": params},
        "env": env_id,
        "config": config,
        "episodes": results,
        "summary": summary,
        "reference": {
            "adams_table_6_8_rms_mps2": {s: [list(v) for v in diss.ADAMS_RMS_MPS2[s]] for s in SITES},
            "kumar_table_6_6_rms_mps2": {s: [list(v) for v in diss.KUMAR_RMS_MPS2[s]] for s in SITES},
            "adams_first_pass_z_rms_mps2": dict(diss.ADAMS_FIRST_PASS_Z_RMS_MPS2),
            "window_s": diss.KUMAR_FIRST_PASS_WINDOW_S,
        },
    }
    if tier == "fast":  # which of the fast tier's configs (configs/fast) played the episodes
        out["fast_config"] = env.unwrapped.fast_cfg.model_dump()
    return out, first_history


def normalised_score_of(results: list[dict], env_id: str, config: dict) -> dict:
    """The benchmark's normalised score of these episodes (`hislo_env.evaluation.scores`),
    or why there is none (another env or config, seeds outside the reference)."""
    from hislo_env.evaluation import scores

    try:
        return scores.score({int(r["seed"]): float(r["total_reward"]) for r in results}, env_id, config)
    except FileNotFoundError:
        return {"available": False, "reason": f"no score reference shipped ({scores.REFERENCE_FILE})"}


def mean_std(values: list[float]) -> dict:
    """Mean, sample standard deviation (0 for one value) and count."""
    arr = np.asarray(values, dtype=float)
    return {
        "mean": float(arr.mean()),
        "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0,
        "n": int(arr.size),
    }


def summarise(results: list[dict]) -> dict:
    out = {
        key: mean_std([r[key] for r in results])
        for key in (
            "total_reward",
            "seat_vdv_total",
            "seat_aw_total_mps2",
            "spine_dose_mps2",
            "cycle_time_s",
            "over_truck_s",
            "spilled_kg",
            "bed_force_peak_n",
        )
    }
    out["a8_mps2"] = mean_std([r["seat_exposure"]["a8"] for r in results])
    out["vdv_daily"] = mean_std([r["seat_exposure"]["vdv_daily"] for r in results])
    n_pass = max(len(r["passes"]) for r in results)
    passes = []
    for k in range(n_pass):
        got = [r["passes"][k] for r in results if k < len(r["passes"]) and r["passes"][k].get("window_s")]
        if not got:
            passes.append({"pass": k + 1, "episodes": 0})
            continue
        entry = {"pass": k + 1, "episodes": len(got)}
        for key in ("rms_mps2", "rms_band_mps2"):
            entry[key] = {
                site: [mean_std([g[key][site][ax] for g in got]) for ax in range(3)]
                for site in (*SITES, *Z_SITES)
                if all(key in g for g in got)
            }
        sw = {
            key: [mean_std([g["seat_weighted"][key][ax] for g in got]) for ax in range(3)]
            for key in ("aw_mps2", "vdv", "mtvv_mps2", "crest_factor")
        }
        sw["a_v_mps2"] = mean_std([g["seat_weighted"]["a_v_mps2"] for g in got])
        entry["seat_weighted"] = sw
        entry["bed_force_peak_n"] = mean_std([g["bed_force_peak_n"] for g in got])
        passes.append(entry)
    out["passes"] = passes
    return out


def _pass_windows(res: dict, t_end_s: float, before_s: float = 1.0, after_s: float = 12.0) -> list:
    """A time window (s) around each pass of the first episode: from ``before_s`` ahead of its
    first impact to ``after_s`` past it, or the next pass, or the record's end. The swing
    between passes, half a minute of a truck ringing down, is what the windows leave out."""
    starts = [float(p["window_s"][0]) for p in res["episodes"][0]["passes"]]
    out = []
    for k, t0 in enumerate(starts):
        nxt = starts[k + 1] - before_s if k + 1 < len(starts) else t_end_s
        out.append((max(0.0, t0 - before_s), min(t0 + after_s, nxt, t_end_s)))
    return out or [(0.0, t_end_s)]


def plot(history: dict, res: dict, path: Path) -> None:
    """The first episode at the seat, a column per pass: the acceleration on all three axes,
    its weighted 1 s running r.m.s. (x and y with the health factor 1.4, as the printed a_v
    and A(8)) and their total against ISO 2631-1's comfort bands, and the material's force on
    the body."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hislo_env.iso2631 import running_rms
    from hislo_env.iso2631.exposure import COMFORT_BANDS, K_FACTORS
    from hislo_env.model.truck_mjcf import SENSOR_SITES

    t = history["t_s"]
    fs = 1.0 / float(t[1] - t[0])
    seat = history["acc_mps2"][:, SENSOR_SITES.index("seat"), :]
    k = np.asarray(K_FACTORS["health"])
    rw = np.stack(
        [running_rms(history["seat_weighted_mps2"][:, i], fs, 1.0, method="linear") for i in range(3)]
    )
    total = np.sqrt(((k[:, None] * rw) ** 2).sum(axis=0))
    windows = _pass_windows(res, float(t[-1]))
    fig, axes = plt.subplots(
        3, len(windows), figsize=(7 * len(windows), 9), sharey="row", squeeze=False, constrained_layout=True
    )
    axis_style = {"x": ("tab:green", 0.6), "y": ("tab:purple", 0.6), "z": ("tab:blue", 0.9)}
    top = max(2.0, float(np.nanmax(total)) * 1.15)
    bands = [
        (
            name if name in ("uncomfortable", "not uncomfortable") else name.removesuffix(" uncomfortable"),
            lo,
            hi,
        )
        for name, lo, hi in COMFORT_BANDS
    ]
    colors = plt.cm.RdYlGn_r(np.linspace(0.05, 0.95, len(bands)))
    for j, (a, b) in enumerate(windows):
        sel = (t >= a) & (t <= b)
        ts = t[sel]
        ax = axes[0, j]
        for i, name in enumerate("xyz"):
            color, lw = axis_style[name]
            ax.plot(
                ts, seat[sel, i], lw=lw * 0.6, color=color, label=f"{name}", alpha=0.9 if name == "z" else 0.7
            )
        ax.set_title(f"pass {j + 1} ({a:.0f}-{b:.0f} s)")
        ax = axes[1, j]
        for (_, lo, hi), col in zip(bands, colors, strict=True):
            ax.axhspan(lo, min(hi, top), color=col, alpha=0.16, lw=0)
        for i, name in enumerate("xyz"):
            color, _ = axis_style[name]
            ax.plot(ts, k[i] * rw[i, sel], lw=1.0, color=color, label=f"{k[i]:g} x a_w{name}")
        ax.plot(ts, total[sel], lw=1.8, color="black", label="total a_v")
        ax.set_ylim(0, top)
        axes[2, j].plot(ts, history["bed_force_n"][sel] / 1e6, lw=0.5, color="tab:brown")
        axes[2, j].set_xlabel("time, s")
        for row in axes[:, j]:
            row.grid(alpha=0.25)
    last = axes[1, -1]
    for name, lo, hi in bands:  # band names at the right edge, inside
        mid = (lo + min(hi, top)) / 2
        if mid < top:
            last.text(
                0.995,
                mid / top,
                name,
                transform=last.transAxes,
                ha="right",
                va="center",
                fontsize=7,
                color="0.25",
            )
    axes[0, 0].set_ylabel("seat acceleration, m/s$^2$\n(unweighted, gravity removed)")
    axes[1, 0].set_ylabel("weighted 1 s running r.m.s., m/s$^2$\n(ISO 2631-1 comfort bands, overlapping)")
    axes[2, 0].set_ylabel("force of the material\non the body, MN")
    axes[0, 0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[1, 0].legend(loc="upper left", fontsize=8)
    fig.suptitle(
        f"{res['policy']['name']} on {res.get('env', 'GentleDump')}: the seat in the first episode, "
        "around each pass (the swing between them left out)"
    )
    fig.savefig(path, dpi=120)
    plt.close(fig)
