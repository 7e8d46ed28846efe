"""What a policy does, step by step: release rate and door height over each pass, the
material under the door and the seat's running VDV (what ``hislo-profiles`` plots)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def profile(actor, seed: int, overrides: dict | None = None) -> dict:
    """Per-step rate, height, pile and seat VDV of one episode, split by pass.

    A row is one control step of the pass it started in: door height, material under
    the door, time in the pass and seat VDV as the step began (the observation), the
    commanded rate, the door's flow at the end of the step (info ``release_rate_kg_s``: the
    rate its opening carries) and the outflow, the mass that left the dipper as lumps over
    the step per second (from the mass ledger: a lump leaves only where the opening has
    room, so the outflow lags the door's flow and can go on after it has stopped). The state
    after the step is not used for the row because the step that empties the dipper
    ends with the next pass already over the truck.
    """
    from hislo_env.envs import OBSERVATION_NAMES, SEAT_TOTAL, make_gentle_dump
    from hislo_env.evaluation.rollout import Step, rollout

    col = {
        name: OBSERVATION_NAMES.index(name)
        for name in ("dipper_height_m", "time_in_pass_s", "pile_under_door_m", "seat_vdv_total")
    }
    env = make_gentle_dump(overrides)
    limits = env.unwrapped.action_limits
    rows = []

    def row(step: Step) -> None:
        before = step.obs
        rows.append(
            {
                "pass": int(step.info["pass_index"]),
                "t_in_pass_s": float(before[col["time_in_pass_s"]]),
                "rate_cmd_kg_s": limits.rate_kg_per_s(float(np.clip(step.action[0], -1, 1))),
                "rate_kg_s": float(step.next_info["release_rate_kg_s"]),
                "outflow_kg_s": _outflow(step.info, step.next_info),
                "step_s": float(step.next_info["step_duration_s"]),
                "height_m": float(before[col["dipper_height_m"]]),
                "pile_under_door_m": float(before[col["pile_under_door_m"]]),
                "seat_vdv": float(before[col["seat_vdv_total"]]),
                "reward": step.reward,
            }
        )

    try:
        info = rollout(env, actor, seed, on_step=row).final_info
    finally:
        env.close()
    return {
        "seed": seed,
        "rows": rows,
        "cycle_time_s": float(info["cycle_time_s"]),
        "seat_vdv_total": float(info["seat_vdv"][SEAT_TOTAL]),
        "spilled_kg": float(info["mass_spilled_kg"]),
    }


def _outflow(before: dict, after: dict) -> float:
    """Mass that left the dipper over a step, per second: what was dug into it minus what
    it gained (a pass arriving within the step refills it)."""
    dug = float(after["mass_dug_kg"]) - float(before["mass_dug_kg"])
    left = dug - (float(after["mass_dipper_kg"]) - float(before["mass_dipper_kg"]))
    return max(left, 0.0) / float(after["step_duration_s"])


def _mean_outflow(rows: list[dict]) -> float:
    """Mean outflow (kg/s) from the step the first lump left to the step the last one did:
    lumps of up to several tonnes leave one at a time, so a single step's outflow is not a
    rate worth quoting. The pass's last step, which holds the swing back (tens of seconds),
    is left out: what leaves then, the last lumps, is no rate either."""
    if not rows:
        return 0.0
    period = float(np.median([r["step_s"] for r in rows]))
    rows = [r for r in rows if r["step_s"] <= 1.5 * period]
    flowing = [i for i, r in enumerate(rows) if r["outflow_kg_s"] * r["step_s"] > 1.0]  # > 1 kg left
    if not flowing:
        return 0.0
    span = rows[flowing[-1]]["t_in_pass_s"] - rows[flowing[0]]["t_in_pass_s"] + rows[flowing[-1]]["step_s"]
    return sum(r["outflow_kg_s"] * r["step_s"] for r in rows[flowing[0] : flowing[-1] + 1]) / span


def smoothed_outflow(rows: list[dict], window_s: float = 0.5) -> np.ndarray:
    """Outflow averaged over the last ``window_s`` of control steps, kg/s: what the plot draws."""
    x = np.array([r["outflow_kg_s"] for r in rows])
    window = max(1, round(window_s / rows[0]["step_s"])) if rows else 1
    c = np.cumsum(np.concatenate(([0.0], x)))
    k = np.minimum(np.arange(1, x.size + 1), window)
    return (c[1:] - c[np.arange(1, x.size + 1) - k]) / k


def pass_summary(rows: list[dict]) -> list[dict]:
    """Per pass: when the door first released and from how high above floor and pile,
    the mean rate over the first second of release and the peak rate, and when the
    dipper was empty (times since the pass arrived)."""
    out = []
    for p in sorted({r["pass"] for r in rows}):
        rs = [r for r in rows if r["pass"] == p]
        releasing = [r for r in rs if r["rate_kg_s"] > 1.0]
        if not releasing:
            continue
        first = releasing[0]
        t0 = first["t_in_pass_s"]
        early = [r["rate_kg_s"] for r in releasing if r["t_in_pass_s"] < t0 + 1.0]
        out.append(
            {
                "pass": p + 1,
                "release_s": t0,
                "height_m": first["height_m"],
                "above_material_m": first["height_m"] - first["pile_under_door_m"],
                "first_second_rate_t_s": float(np.mean(early)) / 1000.0,
                "peak_rate_t_s": max(r["rate_kg_s"] for r in releasing) / 1000.0,
                "mean_outflow_t_s": _mean_outflow(rs) / 1000.0,
                "empty_s": rs[-1]["t_in_pass_s"] + 0.1,
            }
        )
    return out


def plot(results: dict[str, list[dict]], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_pass = max(r["pass"] for runs in results.values() for run in runs for r in run["rows"]) + 1
    fig, axes = plt.subplots(3, n_pass, figsize=(6 * n_pass, 9), sharex="col", squeeze=False)
    for k, (label, runs) in enumerate(results.items()):
        color = f"C{k}"
        for j, run in enumerate(runs):
            for p in range(n_pass):
                rows = [r for r in run["rows"] if r["pass"] == p]
                if not rows:
                    continue
                t = np.array([r["t_in_pass_s"] for r in rows])
                kw = {
                    "color": color,
                    "alpha": 1.0 if j == 0 else 0.45,
                    "lw": 1.6 if j == 0 else 1.0,
                    "label": f"{label} (VDV {run['seat_vdv_total']:.2f}, {run['cycle_time_s']:.1f} s)"
                    if p == 0
                    else None,
                }
                axes[0, p].plot(t + rows[0]["step_s"], smoothed_outflow(rows) / 1000, **kw)
                for key, ls in (("rate_kg_s", "--"), ("rate_cmd_kg_s", ":")):  # door flow, command
                    rate_t_s = [r[key] / 1000 for r in rows]
                    axes[0, p].step(t, rate_t_s, where="post", color=color, ls=ls, lw=0.8, alpha=kw["alpha"])
                axes[1, p].plot(t, [r["height_m"] for r in rows], **kw)
                axes[1, p].plot(
                    t, [r["pile_under_door_m"] for r in rows], color=color, ls=":", lw=0.8, alpha=kw["alpha"]
                )
                axes[2, p].plot(t, [r["seat_vdv"] for r in rows], **kw)
    axes[0, 0].set_ylabel("outflow from the dipper, t/s, 0.5 s mean\n(dashed: door flow; dotted: commanded)")
    axes[1, 0].set_ylabel("door above floor, m\n(dotted: material under the door)")
    axes[2, 0].set_ylabel("seat VDV since start, m/s$^{1.75}$")
    for p in range(n_pass):
        axes[0, p].set_title(f"pass {p + 1}")
        axes[2, p].set_xlabel("time since the pass arrived, s")
        for ax in axes[:, p]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle("What each policy does: release rate and door height per pass (legend: first seed)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
