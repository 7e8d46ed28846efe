"""`hislo-report`: regenerate docs/validation.md, the validation report.

    hislo-report                          # 5 impulse episodes, writes docs/validation.md + figures
    hislo-report --episodes 1 --out /tmp/report/validation.md --config short.yaml

Every number in the report is computed by this command: the impulse baseline on the
GentleDump env (falling lumps, default configuration) against the dissertation's ADAMS
results (Table 6.8, both passes) and Kumar's field data (Table 6.6); the same truck
under the dissertation's scripted load (Dirac impulses and the 3 s streamed variant)
next to the project's 9-DOF reference model under the same load; and the calibrated
parameters with their provenance, read from the configs.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path

import numpy as np

from hislo_env.evaluation.results import write_json
from hislo_env.reference import dissertation as diss

SITES = ("seat", "lumbar", "cervical")
FIELD_BAR = {"z": 0.10, "x": 0.25, "y": 0.25}  # the bar against Kumar, first pass
SECOND_PASS_BAR = 0.25  # against the dissertation's second pass


def _pct(model: float, ref: float) -> float:
    return 100.0 * (model / ref - 1.0)


def _fmt_pct(p: float, bar: float | None = None) -> str:
    mark = "" if bar is None else (" ✓" if abs(p) <= 100 * bar else " ✗")
    return f"{p:+.0f} %{mark}"


def calibration_notes() -> list[tuple[str, str]]:
    """(parameter, provenance) of every calibrated value in the embedded configs."""
    from hislo_env.config import loader
    from hislo_env.evaluation.calibration import PARAMETERS, current_values

    out = []
    for p, value in zip(PARAMETERS, current_values(PARAMETERS), strict=True):
        _, sources = loader.load_with_sources(p.kind, p.name)
        out.append((f"`{p.kind}/{p.name}.yaml` {p.path} = {value:.5g}", loader.source_of(sources, p.path)))
    return out


def env_section(res: dict) -> list[str]:
    s = res["summary"]
    n = s["total_reward"]["n"]
    lines = [
        "## 1. Impulse baseline on GentleDump-v1 (falling lumps)",
        "",
        "Policy `impulse` (each pass released at the maximum rate from the top dumping height on arrival), "
        f"{n} episode(s) on seeds {res['episodes'][0]['seed']}..{res['episodes'][-1]['seed']}, default "
        f"configuration. Unweighted r.m.s. over {res['reference']['window_s']} s from 0.1 s before "
        "each pass's first impact (Kumar's window length), mean ± standard deviation over the episodes. "
        "The bar: first pass within 10 % of Kumar in z and 25 % in x, y; "
        "second pass within 25 % of the dissertation's ADAMS values.",
        "",
    ]
    for p in s["passes"]:
        k = p["pass"] - 1
        if not p.get("episodes"):
            lines += [f"Pass {p['pass']}: the material never hit the body.", ""]
            continue
        lines += [
            f"### Pass {p['pass']}",
            "",
            "| site | axis | model | ADAMS (Table 6.8) | "
            "model vs ADAMS | Kumar (Table 6.6) | model vs Kumar |",
            "|---|---|---|---|---|---|---|",
        ]
        for site in SITES:
            for ax, name in enumerate("xyz"):
                m = p["rms_mps2"][site][ax]
                adams = diss.ADAMS_RMS_MPS2[site][k][ax] if k < 2 else None
                kumar = diss.KUMAR_RMS_MPS2[site][k][ax] if k < 3 else None
                bar_adams = SECOND_PASS_BAR if k == 1 else None
                bar_kumar = FIELD_BAR[name] if k == 0 else None
                lines.append(
                    f"| {site} | {name} | {m['mean']:.2f} ± {m['std']:.2f} | "
                    f"{adams if adams is not None else ''} | "
                    f"{_fmt_pct(_pct(m['mean'], adams), bar_adams) if adams else ''} | "
                    f"{kumar if kumar is not None else ''} | "
                    f"{_fmt_pct(_pct(m['mean'], kumar), bar_kumar) if kumar else ''} |"
                )
        if k == 0:
            for site, ref in diss.ADAMS_FIRST_PASS_Z_RMS_MPS2.items():
                m = p["rms_mps2"][site][2]
                lines.append(
                    f"| {site} | z | {m['mean']:.2f} ± {m['std']:.2f} | "
                    f"{ref} | {_fmt_pct(_pct(m['mean'], ref))} |  |  |"
                )
        sw = p["seat_weighted"]
        lines += [
            "",
            "ISO 2631-1 at the seat pan (health weighting): a_w x/y/z = "
            + " / ".join(f"{v['mean']:.2f}" for v in sw["aw_mps2"])
            + f" m/s², a_v = {sw['a_v_mps2']['mean']:.2f} m/s², "
            f"VDV x/y/z = " + " / ".join(f"{v['mean']:.2f}" for v in sw["vdv"]) + " m/s^1.75, MTVV z = "
            f"{sw['mtvv_mps2'][2]['mean']:.2f} m/s², crest factor z = {sw['crest_factor'][2]['mean']:.1f}; "
            f"peak impact force {p['bed_force_peak_n']['mean'] / 1e6:.2f} ± "
            f"{p['bed_force_peak_n']['std'] / 1e6:.2f} MN.",
            "",
        ]
    lines += ["### Whole cycle", "", "| quantity | mean | std |", "|---|---|---|"]
    for label, key, scale in (
        ("seat VDV total (health k), m/s^1.75", "seat_vdv_total", 1.0),
        ("seat a_v, m/s²", "seat_aw_total_mps2", 1.0),
        ("A(8), cycle repeated over 8 h, m/s²", "a8_mps2", 1.0),
        ("ISO 2631-5 dose D_z, m/s²", "spine_dose_mps2", 1.0),
        ("loading time, s", "cycle_time_s", 1.0),
        ("dipper over the truck, s", "over_truck_s", 1.0),
        ("spilled, t", "spilled_kg", 1e-3),
        ("peak impact force, MN", "bed_force_peak_n", 1e-6),
        ("return", "total_reward", 1.0),
    ):
        lines.append(f"| {label} | {s[key]['mean'] * scale:.2f} | {s[key]['std'] * scale:.2f} |")
    return lines + [""]


def bar_check(res: dict) -> list[str]:
    p1 = res["summary"]["passes"][0]
    rows = [
        "### Against the fidelity bar",
        "",
        "| check | model | reference | difference | bar | met |",
        "|---|---|---|---|---|---|",
    ]
    met = 0
    total = 0
    for site in SITES:
        for ax, name in enumerate("xyz"):
            m = p1["rms_mps2"][site][ax]["mean"]
            ref = diss.KUMAR_RMS_MPS2[site][0][ax]
            d = _pct(m, ref)
            ok = abs(d) <= 100 * FIELD_BAR[name]
            met += ok
            total += 1
            rows.append(
                f"| pass 1 {site} {name} vs Kumar | {m:.2f} | {ref} | "
                f"{d:+.0f} % | ±{FIELD_BAR[name]:.0%} | {'yes' if ok else 'no'} |"
            )
    if len(res["summary"]["passes"]) > 1 and res["summary"]["passes"][1].get("episodes"):
        p2 = res["summary"]["passes"][1]
        for site in SITES:
            for ax, name in enumerate("xyz"):
                m = p2["rms_mps2"][site][ax]["mean"]
                ref = diss.ADAMS_RMS_MPS2[site][1][ax]
                d = _pct(m, ref)
                ok = abs(d) <= 100 * SECOND_PASS_BAR
                met += ok
                total += 1
                rows.append(
                    f"| pass 2 {site} {name} vs ADAMS | {m:.2f} | {ref} | "
                    f"{d:+.0f} % | ±{SECOND_PASS_BAR:.0%} | {'yes' if ok else 'no'} |"
                )
    return rows + ["", f"**{met} of {total} checks met.**", ""]


def scripted_load_section(report_dirac: dict, report_streamed: dict) -> list[str]:
    lines = [
        "## 2. The same truck under the dissertation's scripted load, and the 9-DOF reference",
        "",
        "The dissertation's load case on the 3D MuJoCo truck without lumps (forces applied to the body: "
        "a Dirac impulse of pass mass × impact speed plus the weight that stays, "
        "at 0.1 s and 38 s; and the same momentum and weight streamed in over 3 s) "
        "next to the project's 9-DOF model (eq. 3.35, corrected parameters, exact solution) "
        "under the same load. z r.m.s., m/s², Kumar's window from each pass time.",
        "",
        "| load | pass | model | seat | cab floor | chassis | body |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, rep in (("Dirac", report_dirac), ("streamed 3 s", report_streamed)):
        for w in rep["windows"]:
            m3 = w["model_3d"]
            lines.append(
                f"| {name} | {w['pass']} | 3D MuJoCo | {m3['seat'][2]:.2f} | "
                f"{m3['cab_floor'][2]:.2f} | {m3['chassis'][2]:.2f} | {m3['body'][2]:.2f} |"
            )
            n9 = w["ninedof_z"]
            lines.append(
                f"| {name} | {w['pass']} | 9-DOF | {n9['seat']:.2f} | "
                f"{n9['cab_floor']:.2f} | {n9['chassis']:.2f} | {n9['body']:.2f} |"
            )
    adams = diss.ADAMS_FIRST_PASS_Z_RMS_MPS2
    lines.append(
        "| ADAMS (seat: Table 6.8; cab, chassis, body: section 7.1) | 1 | 38-DOF | "
        f"{diss.ADAMS_RMS_MPS2['seat'][0][2]} | {adams['cab_floor']} | {adams['chassis']} | {adams['body']} |"
    )
    return lines + [""]


def band_split(history: dict, res: dict, split_hz: float = 2.0) -> dict[str, list[float]]:
    """Unweighted z r.m.s. below and above ``split_hz`` at seat, lumbar and cervical in the
    first episode's first-pass window (zero-phase Butterworth, 4th order)."""
    from scipy import signal

    from hislo_env.model.truck_mjcf import SENSOR_SITES

    window = res["episodes"][0]["passes"][0]["window_s"]
    t = history["t_s"]
    fs = 1.0 / float(t[1] - t[0])
    sos = signal.butter(4, split_hz, btype="low", fs=fs, output="sos")
    sel = (t >= window[0]) & (t < window[1])
    out = {}
    for site in SITES:
        z = history["acc_mps2"][:, SENSOR_SITES.index(site), 2]
        low = signal.sosfiltfilt(sos, z)
        high = z - low
        out[site] = [float(np.sqrt(np.mean(low[sel] ** 2))), float(np.sqrt(np.mean(high[sel] ** 2)))]
    return out


def discussion(res: dict, split: dict[str, list[float]], dirac: dict, streamed: dict) -> list[str]:
    p1 = res["summary"]["passes"][0]
    zs = {s: p1["rms_mps2"][s][2] for s in SITES}
    per_ep = [
        e["passes"][0]["rms_mps2"]["seat"][2]
        for e in res["episodes"]
        if e["passes"] and e["passes"][0].get("window_s")
    ]
    kumar = {s: diss.KUMAR_RMS_MPS2[s][0][2] for s in SITES}
    lines = [
        "## 4. What the differences say",
        "",
        f"- **Seat z** is {zs['seat']['mean']:.2f} ± {zs['seat']['std']:.2f} m/s² against "
        f"Kumar's {kumar['seat']} ({_pct(zs['seat']['mean'], kumar['seat']):+.0f} %). "
        f"Single episodes range from {min(per_ep):.2f} to {max(per_ep):.2f} m/s²: which lumps hit first, "
        "and where, is chaotic, so a single measured dump (Kumar's) is one draw from such a spread.",
        f"- **Lumbar and cervical z** are {zs['lumbar']['mean'] / kumar['lumbar']:.1f}x and "
        f"{zs['cervical']['mean'] / kumar['cervical']:.1f}x Kumar's. In the first episode the seat's z "
        "motion below 2 Hz (the truck's bounce and pitch after the load's weight and momentum arrive) "
        f"alone has an r.m.s. of {split['seat'][0]:.2f} m/s² (above 2 Hz: {split['seat'][1]:.2f}); a seated "
        f"body follows motion that slow one to one (lumbar below 2 Hz: {split['lumbar'][0]:.2f}), so no "
        "seat-to-torso link with a resonance in the physical 4-6 Hz range can bring the lumbar value down "
        f"to {kumar['lumbar']} m/s². Kumar's lumbar-to-seat ratio ({kumar['lumbar'] / kumar['seat']:.2f}) "
        "is at the bottom of the seat-to-body transmissibilities measured on haul trucks (0.31-1.17, "
        "hislo-facts.md section 5); it points at skin-mounted sensors, posture and backrest support that "
        "a two-mass operator does not have, and at a truck whose low-frequency response to a pass is "
        f"smaller than this model's (chassis z: ADAMS {diss.ADAMS_FIRST_PASS_Z_RMS_MPS2['chassis']}, this "
        f"model {p1['rms_mps2']['chassis'][2]['mean']:.2f} m/s²). The fit minimises the squared log "
        "ratios of all three z values, so it gives up some seat accuracy for lumbar and cervical; "
        + (
            "lumbar and cervical z stay outside the 10 % bar."
            if any(abs(_pct(zs[s]["mean"], kumar[s])) > 10 for s in ("lumbar", "cervical"))
            else "all three z values are within the 10 % bar."
        ),
        "- **The calibration predates the lump-inertia fix** (section 0): the three parameters of "
        "section 3 were fitted when every lump hit the body with the inertia of the largest one, "
        "a harder load (section 0 compares the two); on the corrected physics the first-pass seat z "
        f"is {_pct(zs['seat']['mean'], kumar['seat']):+.0f} % from Kumar's with the same parameters. "
        "They are kept until the fidelity work refits them on many seeds, "
        "so that this report shows the effect of the physics fix alone.",
        "- **x and y** are predictions (no horizontal parameter was fitted): seat x/y "
        + " / ".join(
            f"{_pct(p1['rms_mps2']['seat'][a]['mean'], diss.KUMAR_RMS_MPS2['seat'][0][a]):+.0f} %"
            for a in (0, 1)
        )
        + ", lumbar x/y "
        + " / ".join(
            f"{_pct(p1['rms_mps2']['lumbar'][a]['mean'], diss.KUMAR_RMS_MPS2['lumbar'][0][a]):+.0f} %"
            for a in (0, 1)
        )
        + ", cervical x/y "
        + " / ".join(
            f"{_pct(p1['rms_mps2']['cervical'][a]['mean'], diss.KUMAR_RMS_MPS2['cervical'][0][a]):+.0f} %"
            for a in (0, 1)
        )
        + (
            " against Kumar; the operator's horizontal values "
            "suffer from the same low-frequency following as z."
        ),
        second_pass_sentence(res),
        "- **Scripted load (section 2)**: on the same truck, "
        "the dissertation's input (a Dirac impulse of pass mass × impact speed) "
        f"gives a first-pass seat z of {dirac['windows'][0]['model_3d']['seat'][2]:.2f} m/s², "
        f"the same momentum streamed over 3 s {streamed['windows'][0]['model_3d']['seat'][2]:.2f}, and "
        f"{res['pass_mass_kg'] / 1000:.0f} t of lumps {zs['seat']['mean']:.2f}: how the load arrives matters "
        "more than any truck parameter. The 9-DOF model (vertical and pitch only, operator on the cab) "
        f"gives {dirac['windows'][0]['ninedof_z']['seat']:.2f} m/s² under the Dirac load.",
        "",
        "What would close the gap: a validated richer seated-human model (e.g. Boileau & Rakheja's "
        "4-DOF with a backrest), the body's structural flexibility, and field records of the truck's "
        "own response (chassis and body accelerations) to calibrate the truck rather than the operator.",
        "",
    ]
    return lines


def second_pass_sentence(res: dict) -> str:
    passes = res["summary"]["passes"]
    if len(passes) < 2 or not passes[1].get("episodes"):
        return "- **Second pass**: not in this configuration."
    z1, z2 = passes[0]["rms_mps2"]["seat"][2]["mean"], passes[1]["rms_mps2"]["seat"][2]["mean"]
    f1, f2 = passes[0]["bed_force_peak_n"]["mean"], passes[1]["bed_force_peak_n"]["mean"]
    return (
        f"- **Second pass**: seat z {z2:.2f} against {z1:.2f} m/s² in the first pass, "
        f"peak impact force {f2 / 1e6:.2f} against {f1 / 1e6:.2f} MN: the pile of the first pass (30 ms "
        f"contact instead of steel's 8 ms) {'cushions' if z2 < z1 else 'does not cushion'} the second, "
        f"{'as' if z2 < z1 else 'unlike'} the dissertation (ADAMS "
        f"{diss.ADAMS_RMS_MPS2['seat'][1][2]} against {diss.ADAMS_RMS_MPS2['seat'][0][2]}) and the "
        f"field (Kumar {diss.KUMAR_RMS_MPS2['seat'][1][2]} against {diss.KUMAR_RMS_MPS2['seat'][0][2]})."
    )


BEFORE_AFTER_ROWS = (
    ("pass 1 seat x r.m.s., m/s²", ("passes", 0, "rms_mps2", "seat", 0)),
    ("pass 1 seat y r.m.s., m/s²", ("passes", 0, "rms_mps2", "seat", 1)),
    ("pass 1 seat z r.m.s., m/s²", ("passes", 0, "rms_mps2", "seat", 2)),
    ("pass 1 cab floor z r.m.s., m/s²", ("passes", 0, "rms_mps2", "cab_floor", 2)),
    ("pass 1 chassis z r.m.s., m/s²", ("passes", 0, "rms_mps2", "chassis", 2)),
    ("pass 1 body z r.m.s., m/s²", ("passes", 0, "rms_mps2", "body", 2)),
    ("pass 2 seat z r.m.s., m/s²", ("passes", 1, "rms_mps2", "seat", 2)),
    ("peak bed force, MN", ("bed_force_peak_n",)),
    ("seat VDV total, m/s^1.75", ("seat_vdv_total",)),
    ("seat a_w total, m/s²", ("seat_aw_total_mps2",)),
    ("spilled, t", ("spilled_kg",)),
    ("loading time, s", ("cycle_time_s",)),
)


def _summary_value(summary: dict, path: tuple) -> float | None:
    node = summary
    for key in path:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return None
    scale = 1e-6 if path[-1] == "bed_force_peak_n" else 1e-3 if path[-1] == "spilled_kg" else 1.0
    return node["mean"] * scale


def before_after_section(before: dict, before_path: Path, res: dict, label: str | None = None) -> list[str]:
    """The impulse case of an earlier ``hislo-eval --json`` next to this run's, same seeds
    (``label`` says what made the earlier file when it carries no provenance)."""
    made = before.get("provenance") or {}
    origin = (
        f"hislo_env {made.get('hislo_env')}, mujoco {made.get('mujoco')}"
        if made
        else (label or "no provenance recorded")
    )
    n_before = before["summary"]["seat_vdv_total"]["n"]
    lines = [
        "## 0. Before and after the lump-inertia fix",
        "",
        f"`{before_path}` ({origin}; {n_before} episodes) against this run, the impulse policy on the "
        "same seeds. Until hislo_env 0.2 every lump carried the inertia of the largest one (3,622 kg) "
        "while gravity pulled on its real mass (docs/environment.md, run-time changes of the model).",
        "",
        "| quantity (mean over the episodes) | before | after | change |",
        "|---|---|---|---|",
    ]
    for label, path in BEFORE_AFTER_ROWS:
        b, a = _summary_value(before["summary"], path), _summary_value(res["summary"], path)
        if b is None or a is None:
            continue
        lines.append(f"| {label} | {b:.2f} | {a:.2f} | {_pct(a, b):+.0f} % |")
    return lines + [""]


def bar_plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), sharey=False)
    for k, ax in enumerate(axes):
        passes = res["summary"]["passes"]
        if k >= len(passes) or not passes[k].get("episodes"):
            ax.set_visible(False)
            continue
        p = passes[k]
        labels = [f"{s}\n{a}" for s in SITES for a in "xyz"]
        model = [p["rms_mps2"][s][i]["mean"] for s in SITES for i in range(3)]
        err = [p["rms_mps2"][s][i]["std"] for s in SITES for i in range(3)]
        adams = [diss.ADAMS_RMS_MPS2[s][k][i] for s in SITES for i in range(3)]
        kumar = [diss.KUMAR_RMS_MPS2[s][k][i] for s in SITES for i in range(3)]
        x = np.arange(len(labels))
        ax.bar(
            x - 0.27, model, 0.27, yerr=err, capsize=2, label="this simulator (impulse baseline)", color="C0"
        )
        ax.bar(x, adams, 0.27, label="ADAMS 38-DOF (Table 6.8)", color="C1")
        ax.bar(x + 0.27, kumar, 0.27, label="Kumar field data (Table 6.6)", color="C2")
        ax.set_xticks(x, labels, fontsize=8)
        ax.set_ylabel("r.m.s. acceleration, m/s²")
        ax.set_title(f"pass {k + 1}, {res['reference']['window_s']} s window")
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from hislo_env.agents import make_policy
    from hislo_env.config import loader
    from hislo_env.config.loader import load_overrides
    from hislo_env.evaluation import policy_eval as ev
    from hislo_env.model.truck import TruckSetup
    from hislo_env.reference import ninedof as nd
    from hislo_env.reference import truck_study as ts

    ap = argparse.ArgumentParser(
        prog="hislo-report", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--config", help="YAML of GentleDump settings overriding the default configuration")
    ap.add_argument("--out", type=Path, default=Path("docs/validation.md"))
    ap.add_argument(
        "--scripted-end-s", type=float, default=60.0, help="simulated time of the scripted-load cases"
    )
    ap.add_argument(
        "--before",
        type=Path,
        default=Path("docs/results/impulse_v0.json"),
        help=(
            "an earlier hislo-eval --json of the impulse policy on the same seeds, "
            "shown before/after (skipped if absent)"
        ),
    )
    ap.add_argument(
        "--before-label",
        default=(
            "hislo_env 0.1.0 at commit 6c95e93, mujoco 4.1.0: "
            "`hislo-eval --policy impulse --episodes 20 --json` on that commit"
        ),
        help="what made --before, for a file without provenance",
    )
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {args.episodes}")
    try:
        overrides = load_overrides(args.config)
        # Bad settings inside a readable file only surface when the env is built.
        res, history = ev.evaluate(
            make_policy("impulse"), "impulse", {}, overrides, args.episodes, args.seed, 8.0
        )
    except (FileNotFoundError, ValueError, loader.ConfigError) as err:
        print(f"hislo-report: {err}", file=sys.stderr)
        return 2
    out_dir = args.out.parent
    fig_dir = out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)

    if (
        not res["summary"]["passes"]
        or not res["summary"]["passes"][0].get("episodes")
        or any(not e["passes"] or not e["passes"][0].get("window_s") for e in res["episodes"])
    ):
        print(
            "hislo-report: the first pass never hit the body in some episode; nothing to compare",
            file=sys.stderr,
        )
        return 2
    res["pass_mass_kg"] = loader.load("shovel", res["config"]["shovel"]).pass_mass_kg
    ev.plot(history, res, fig_dir / "validation_impulse_episode.png")
    bar_plot(res, fig_dir / "validation_rms_bars.png")

    cfg = res["config"]
    setup = TruckSetup.default(cfg["truck"], cfg["ground"], cfg["operator"], "default")
    case = nd.dissertation_case(loader.load("shovel", cfg["shovel"]).pass_mass_kg, 5.0)
    case = nd.ImpulseCase(
        case.passes, max(args.scripted_end_s, case.passes[-1].time_s + diss.KUMAR_FIRST_PASS_WINDOW_S + 1.0)
    )
    dirac, series = ts.impulse_report(setup, case)
    streamed, streamed_series = ts.impulse_report(setup, case, 3.0)
    ts.plot({"dirac": series, "streamed": streamed_series}, fig_dir / "validation_scripted_load.png", 3.0)

    import importlib.metadata as md

    lines = [
        "# Validation report",
        "",
        f"Generated by `hislo-report --episodes {args.episodes} --seed {args.seed}"
        + (f" --config {args.config}" if args.config else "")
        + (f" --scripted-end-s {args.scripted_end_s:g}" if args.scripted_end_s != 60.0 else "")
        + f"` on {datetime.date.today().isoformat()} "
        f"(hislo_env {md.version('hislo_env')}, mujoco {md.version('mujoco')}). "
        "Do not edit by hand: re-run the command.",
        "",
        "References: the dissertation's ADAMS 38-DOF model (Table 6.8) and Kumar's field measurements on "
        "a CAT 793 in the oil sands (Table 6.6, seat pan, L3 and C7, 5.6 s window for the first pass).",
        "",
    ]
    if args.before.is_file():
        lines += before_after_section(
            json.loads(args.before.read_text()), args.before, res, args.before_label
        )
    lines += env_section(res) + bar_check(res)
    lines += [
        "![r.m.s. by site and axis](figures/validation_rms_bars.png)",
        "",
        "![seat z, running r.m.s. against the comfort bands, "
        "impact force](figures/validation_impulse_episode.png)",
        "",
    ]
    lines += scripted_load_section(dirac, streamed)
    lines += ["![3D truck and 9-DOF model under the scripted load](figures/validation_scripted_load.png)", ""]
    lines += [
        "## 3. Calibrated parameters",
        "",
        "At most three physical parameters are fitted, to Kumar's three first-pass z values only, by "
        "`hislo-calibrate` (hislo_env/evaluation/calibration.py); every other number above is a prediction.",
        "",
        "| parameter | provenance |",
        "|---|---|",
    ]
    for param, text in calibration_notes():
        lines.append(f"| {param} | {text} |")
    lines += [""] + discussion(res, band_split(history, res), dirac, streamed)
    args.out.write_text("\n".join(lines))
    write_json(
        out_dir / "validation.json",
        {"impulse": res["summary"], "scripted_dirac": dirac, "scripted_streamed": streamed},
        indent=1,
    )
    print(f"report written to {args.out} (figures in {fig_dir}/, numbers in {out_dir / 'validation.json'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
