"""`hislo-report`: regenerate docs/validation.md, the validation report.

    hislo-report                  # 20 impulse episodes (seeds 1000-1019): docs/validation.md + figures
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
        "## 1. Impulse baseline on GentleDump-v2 (falling lumps)",
        "",
        "Policy `impulse` (each pass released at the maximum rate from the top dumping height on arrival), "
        f"{n} episode(s) on seeds {res['episodes'][0]['seed']}..{res['episodes'][-1]['seed']}, default "
        f"configuration. Unweighted r.m.s. of the raw simulated signal over {res['reference']['window_s']} s "
        "from 0.1 s before each pass's first impact (Kumar's window length), mean ± standard deviation "
        "over the episodes; the comparisons that count, with the instrument chain, follow in the next "
        "table.",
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


TRUCK_BAR = 0.25  # cab floor, chassis and body z against ADAMS section 7.1


def comparisons(res: dict) -> list[dict]:
    """The 21 comparisons a reader of the dissertation makes first, with the bar of each.

    Against Kumar (Table 6.6, both passes, seat pan, lumbar and cervical, x/y/z) the model's
    signal goes through a measuring instrument's chain (band limiting 0.4-100 Hz, ISO 8041-1),
    since Kumar's r.m.s. values come from accelerometers and an analyser; against ADAMS
    (section 7.1, cab floor, chassis and body z) the raw signal, since ADAMS reports its own
    simulated accelerations. Both values are kept in each row.
    """
    passes = res["summary"]["passes"]
    rows = []
    for k, bars in ((0, FIELD_BAR), (1, dict.fromkeys("xyz", SECOND_PASS_BAR))):
        p = passes[k] if k < len(passes) and passes[k].get("episodes") else None
        for site in SITES:
            for ax, name in enumerate("xyz"):
                ref = diss.KUMAR_RMS_MPS2[site][k][ax]
                value = p["rms_band_mps2"][site][ax]["mean"] if p else None
                raw = p["rms_mps2"][site][ax]["mean"] if p else None
                rows.append(_comparison(f"pass {k + 1} {site} {name} vs Kumar", value, raw, ref, bars[name]))
    p1 = passes[0]
    for site, ref in diss.ADAMS_FIRST_PASS_Z_RMS_MPS2.items():
        raw = p1["rms_mps2"][site][2]["mean"]
        band = p1["rms_band_mps2"][site][2]["mean"]
        rows.append(_comparison(f"pass 1 {site} z vs ADAMS", raw, band, ref, TRUCK_BAR, instrument=False))
    return rows


def _comparison(check, value, other, ref, bar, instrument=True) -> dict:
    diff = None if value is None else _pct(value, ref)
    return {
        "check": check,
        "signal": "band-limited 0.4-100 Hz" if instrument else "raw",
        "model": value,
        "model_other_signal": other,
        "reference": ref,
        "difference_pct": diff,
        "bar_pct": 100 * bar,
        "met": diff is not None and abs(diff) <= 100 * bar,
    }


def bar_check(rows: list[dict]) -> list[str]:
    lines = [
        "### Against the fidelity bar: the 21 comparisons",
        "",
        "Against Kumar the model's signal passes a measuring instrument's chain (ISO 2631-1 / "
        "ISO 8041-1 band limiting, 0.4 Hz high-pass and 100 Hz low-pass, applied from the start of the "
        "episode); against ADAMS, whose values are its own simulated accelerations, the raw signal. "
        "The other signal's value is shown beside it so that neither misleads.",
        "",
        "| check | model | signal | other signal | reference | difference | bar | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r["model"] is None:
            lines.append(
                f"| {r['check']} | (no such pass) |  |  | {r['reference']} |  | ±{r['bar_pct']:.0f}% | no |"
            )
            continue
        lines.append(
            f"| {r['check']} | {r['model']:.2f} | {r['signal']} | {r['model_other_signal']:.2f} | "
            f"{r['reference']} | {r['difference_pct']:+.0f} % | ±{r['bar_pct']:.0f}% | "
            f"{'yes' if r['met'] else 'no'} |"
        )
    met = sum(r["met"] for r in rows)
    return lines + ["", f"**{met} of {len(rows)} comparisons met.**", ""]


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


def discussion(
    res: dict,
    rows: list[dict],
    split: dict[str, list[float]],
    psd: list,
    dirac: dict,
    streamed: dict,
    alt_rows: list[dict] | None = None,
) -> list[str]:
    """What the differences say, computed from this run's numbers."""
    p1 = res["summary"]["passes"][0]
    band = {s: p1["rms_band_mps2"][s][2]["mean"] for s in (*SITES, *diss.ADAMS_FIRST_PASS_Z_RMS_MPS2)}
    per_ep = [
        e["passes"][0]["rms_band_mps2"]["seat"][2]
        for e in res["episodes"]
        if e["passes"] and e["passes"][0].get("window_s")
    ]
    kumar = {s: diss.KUMAR_RMS_MPS2[s][0][2] for s in SITES}
    adams = diss.ADAMS_FIRST_PASS_Z_RMS_MPS2
    chain = [
        abs(r["model"] / r["model_other_signal"] - 1) for r in rows if r["model"] and r["model_other_signal"]
    ]
    kumar_rows = [r for r in rows if r["check"].endswith("vs Kumar") and r["model"]]
    chain_kumar = max(abs(r["model"] / r["model_other_signal"] - 1) for r in kumar_rows)
    body_psd = next(p for p in psd if p[0] == "body")
    cab_psd = next(p for p in psd if p[0] == "cab_floor")
    seat_psd = next(p for p in psd if p[0] == "seat")
    above_10 = sum(body_psd[3][2:])
    met = sum(r["met"] for r in rows)
    operator = res["config"]["operator"]
    lines = [
        "## 4. What the differences say",
        "",
        f"{met} of the {len(rows)} comparisons {'is' if met == 1 else 'are'} met with the default "
        f"operator `{operator}`"
        + (
            f" ({sum(r['met'] for r in alt_rows)} with the dissertation's two-mass operator: a body that "
            "resonates near 3 Hz, below the 4-6 Hz of seated people, passes less of the seat's 8 Hz motion "
            "to its lumbar point, which is closer to Kumar's dummy; the default is chosen by the operator's "
            "own validation, section 5, not by this count)"
            if alt_rows
            else ""
        )
        + ". For each that is not, what stands in the way:",
        "",
        f"- **The instrument chain is not the explanation.** Band limiting (0.4-100 Hz) changes the "
        f"operator and seat values by at most {100 * chain_kumar:.0f} % and the truck sites by at most "
        f"{100 * max(chain):.0f} % (the body, whose lump impacts reach above 100 Hz). Kumar's record "
        "(Diss. section 6.2): three tri-axial accelerometers, +-5 g on the cervical and lumbar regions of a "
        "full-size human dummy in the driver's seat and +-25 g on the seat, r.m.s. over 5.6 s for the "
        "first pass (up to 9.7 s for the third); the dissertation states no filter, sampling rate or "
        "mounting beyond that, so ISO 2631-1's band limiting is the assumption here. ADAMS's values are "
        "its own simulated accelerations; section 7.1 quotes them over the loading (seat x over the first "
        "3 s, seat y over 2 s), and this report uses Kumar's window for both, as the dissertation's Table "
        "6.9 compares the two directly.",
        f"- **Seat z** is {band['seat']:.2f} m/s² against Kumar's {kumar['seat']} "
        f"({_pct(band['seat'], kumar['seat']):+.0f} %); single episodes range from {min(per_ep):.2f} to "
        f"{max(per_ep):.2f} m/s², since which lumps hit first, and where, is chaotic: Kumar's single dump is "
        "one draw from such a spread. The seat suspension (1.2-2 Hz) isolates the cab floor's energy, "
        f"which sits at {cab_psd[2]:.1f} Hz in the PSD above (seat PSD peak {seat_psd[2]:.1f} Hz); Kumar "
        "reports 8.1 Hz as the seat's first-pass z frequency (Table 6.7), and ADAMS's seat (3.56) is close "
        "to its cab (4.19), so in both the seat follows the cab far more than a 1.2-2 Hz suspension seat "
        "lets it here. The seat's parameters are the calibrated ones of section 3, inside the published "
        "ranges; within those ranges the seat cannot pass 8 Hz cab motion one to one. If Kumar's seat "
        "accelerometer sat on the seat's base or frame rather than under the dummy (the dissertation does "
        "not say), the comparable model value is the cab floor's: "
        f"{band['cab_floor']:.2f} m/s² ({_pct(band['cab_floor'], kumar['seat']):+.0f} % from Kumar's seat "
        f"value) with its energy at {cab_psd[2]:.1f} Hz, against Kumar's 8.1 Hz.",
        f"- **Lumbar and cervical** are {band['lumbar'] / kumar['lumbar']:.1f}x and "
        f"{band['cervical'] / kumar['cervical']:.1f}x Kumar's in z with the operator `{operator}`. Kumar's "
        f"lumbar-to-seat ratio is {kumar['lumbar'] / kumar['seat']:.2f} and cervical-to-seat "
        f"{kumar['cervical'] / kumar['seat']:.2f} at a seat frequency of 8.1 Hz, where a seated person's "
        "seat-to-head transmissibility is about 1.0 (ISO 5982:2001's mean, section 5) and the validated "
        "four-mass model's seat-to-lumbar transmissibility about 0.8. Such low ratios need isolation "
        "between the seat "
        "accelerometer and the body: an accelerometer on the seat frame below the cushion, and a dummy, "
        "whose body is not a person's, on the cushion. Neither the cushion nor the dummy is described in "
        "the dissertation, so they are not modelled; a human-body model validated on people cannot, and "
        "should not be made to, reproduce these two numbers. In the first episode the seat's z motion below "
        f"2 Hz alone has an r.m.s. of {split['seat'][0]:.2f} m/s² (above 2 Hz: {split['seat'][1]:.2f}), "
        f"which every seated body follows one to one (lumbar below 2 Hz: {split['lumbar'][0]:.2f}).",
        "- **x and y** (predictions: the published operator is vertical only, its fore-aft and lateral links "
        "are the isotropic assumption, and no fore-aft reference could be obtained, section 5): "
        + ", ".join(
            f"{site} x/y "
            + " / ".join(
                f"{_pct(p1['rms_band_mps2'][site][a]['mean'], diss.KUMAR_RMS_MPS2[site][0][a]):+.0f} %"
                for a in (0, 1)
            )
            for site in SITES
        )
        + " against Kumar.",
        f"- **Truck sites against ADAMS**: cab floor {band['cab_floor']:.2f} (ADAMS {adams['cab_floor']}), "
        f"chassis {p1['rms_mps2']['chassis'][2]['mean']:.2f} ({adams['chassis']}), body "
        f"{p1['rms_mps2']['body'][2]['mean']:.2f} ({adams['body']}) m/s², raw. {100 * above_10:.0f} % of "
        "the body's mean square lies above 10 Hz (PSD table): single lumps of up to 3.6 t striking a rigid "
        "body, which ADAMS never saw: it loaded the body with a force spread over 3 s (section 7.1). A real "
        "body is a flexible steel structure with liners whose modes absorb part of that; this body is rigid "
        "and its pads are the dissertation's (Table 6.5). "
        + _sensitivity_sentence(
            Path("docs/results/truck_sensitivity.json"), p1["rms_mps2"]["body"][2]["mean"]
        )
        + " The chassis, below the pads and struts, sees "
        "the load's low-frequency content, where the two models agree. ADAMS's cab floor is 2.5 times its "
        "chassis, this model's "
        f"{band['cab_floor'] / p1['rms_band_mps2']['chassis'][2]['mean']:.1f} times: the cab mounts "
        "amplify less here, with the mount values of Table 6.5.",
        second_pass_sentence(res),
        "- **Scripted load (section 2)**: on the same truck, "
        "the dissertation's input (a Dirac impulse of pass mass × impact speed) "
        f"gives a first-pass seat z of {dirac['windows'][0]['model_3d']['seat'][2]:.2f} m/s², "
        f"the same momentum streamed over 3 s {streamed['windows'][0]['model_3d']['seat'][2]:.2f}, and "
        f"{res['pass_mass_kg'] / 1000:.0f} t of lumps {band['seat']:.2f}: how the load arrives matters "
        "more than any truck parameter. The 9-DOF model (vertical and pitch only, operator on the cab) "
        f"gives {dirac['windows'][0]['ninedof_z']['seat']:.2f} m/s² under the Dirac load.",
        "",
        "What would close the gaps: Kumar's seat-sensor mounting and dummy (or a new field record with a "
        "seat pad and people), field records of the truck's own response (chassis, body, cab floor), and a "
        "flexible body with liners.",
        "",
    ]
    return lines


def second_pass_sentence(res: dict) -> str:
    passes = res["summary"]["passes"]
    if len(passes) < 2 or not passes[1].get("episodes"):
        return "- **Second pass**: not in this configuration."
    z1, z2 = passes[0]["rms_band_mps2"]["seat"][2]["mean"], passes[1]["rms_band_mps2"]["seat"][2]["mean"]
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
    ap.add_argument(
        "--episodes", type=int, default=20, help="impulse episodes (20, as in the published report)"
    )
    ap.add_argument("--seed", type=int, default=1000, help="the first episode's seed (the held-out 1000)")
    ap.add_argument("--config", help="YAML of GentleDump settings overriding the default configuration")
    ap.add_argument("--out", type=Path, default=Path("docs/validation.md"))
    ap.add_argument(
        "--scripted-end-s", type=float, default=60.0, help="simulated time of the scripted-load cases"
    )
    ap.add_argument(
        "--before",
        type=Path,
        default=None,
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
    ap.add_argument(
        "--alt-operator",
        default="two_mass",
        help="an operator config to run the same episodes with, side by side ('' to skip)",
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
    if args.before is not None and args.before.is_file():
        lines += before_after_section(
            json.loads(args.before.read_text()), args.before, res, args.before_label
        )
    rows = comparisons(res)
    alt_rows = None
    lines += env_section(res) + bar_check(rows) + cushioning_section(res)
    if args.alt_operator:
        res_alt, _ = ev.evaluate(
            make_policy("impulse"),
            f"impulse, operator {args.alt_operator}",
            {},
            {**overrides, "operator": args.alt_operator},
            args.episodes,
            args.seed,
            8.0,
        )
        alt_rows = comparisons(res_alt)
        lines += alt_operator_section(args.alt_operator, rows, alt_rows)
    psd_lines, psd_rows = psd_section(history, res, fig_dir / "validation_psd.png")
    lines += psd_lines
    lines += [
        "![r.m.s. by site and axis](figures/validation_rms_bars.png)",
        "",
        "![seat x, y, z, weighted running r.m.s. against the comfort bands, impact force, around each "
        "pass](figures/validation_impulse_episode.png)",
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
    lines += [""] + discussion(res, rows, band_split(history, res), psd_rows, dirac, streamed, alt_rows)
    lines += operator_section(Path("docs/results/operator_validation.json"))
    lines += impact_section(Path("docs/results/impact_scaling.json"))
    args.out.write_text("\n".join(lines))
    write_json(
        out_dir / "validation.json",
        {
            "impulse": res["summary"],
            "comparisons": rows,
            "scripted_dirac": dirac,
            "scripted_streamed": streamed,
        },
        indent=1,
    )
    print(f"report written to {args.out} (figures in {fig_dir}/, numbers in {out_dir / 'validation.json'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())


PSD_BANDS_HZ = ((0.0, 2.0), (2.0, 10.0), (10.0, 30.0), (30.0, 100.0), (100.0, 250.0))
PSD_SITES = ("body", "chassis", "cab_floor", "seat")


def psd_section(history: dict, res: dict, path: Path) -> tuple[list[str], list]:
    """Welch PSD of z at body, chassis, cab floor and seat in the first episode's first-pass
    window, the figure, and the share of each site's mean square in frequency bands."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import signal

    from hislo_env.model.truck_mjcf import SENSOR_SITES

    t = history["t_s"]
    fs = 1.0 / float(t[1] - t[0])
    window = res["episodes"][0]["passes"][0]["window_s"]
    sel = (t >= window[0]) & (t < window[1])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    rows = []
    for k, site in enumerate(PSD_SITES):
        z = history["acc_mps2"][sel, SENSOR_SITES.index(site), 2]
        f, p = signal.welch(z, fs=fs, nperseg=min(1024, z.size), detrend="constant")
        ax.loglog(f[1:], p[1:], color=f"C{k}", label=site.replace("_", " "))
        df = f[1] - f[0]
        total = float(np.sum(p) * df)
        shares = [float(np.sum(p[(f >= lo) & (f < hi)]) * df / total) for lo, hi in PSD_BANDS_HZ]
        peak = float(f[1:][np.argmax(p[1:])])
        rows.append((site, np.sqrt(total), peak, shares))
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("PSD of z acceleration, (m/s²)²/Hz")
    ax.set_title(f"first pass, seed {res['episodes'][0]['seed']}, {window[1] - window[0]:.1f} s window")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    head = " | ".join(f"{lo:g}-{hi:g} Hz" for lo, hi in PSD_BANDS_HZ)
    lines = [
        "### Where the truck's response sits in frequency",
        "",
        f"Welch power spectral density of z in the first pass's window (first episode, seed "
        f"{res['episodes'][0]['seed']}), and the share of each site's mean square by band.",
        "",
        f"| site | r.m.s., m/s² | PSD peak, Hz | {head} |",
        "|---|---|---|" + "---|" * len(PSD_BANDS_HZ),
    ]
    for site, rms, peak, shares in rows:
        lines.append(
            f"| {site} | {rms:.2f} | {peak:.1f} | " + " | ".join(f"{100 * s:.0f} %" for s in shares) + " |"
        )
    return lines + ["", f"![z PSD at body, chassis, cab floor and seat](figures/{path.name})", ""], rows


def cushioning_section(res: dict) -> list[str]:
    """Second pass against the first: peak force and seat z, model vs ADAMS and Kumar."""
    passes = res["summary"]["passes"]
    if len(passes) < 2 or not passes[1].get("episodes"):
        return []
    p1, p2 = passes
    f1, f2 = p1["bed_force_peak_n"]["mean"], p2["bed_force_peak_n"]["mean"]
    z1, z2 = p1["rms_band_mps2"]["seat"][2]["mean"], p2["rms_band_mps2"]["seat"][2]["mean"]
    a1, a2 = diss.ADAMS_RMS_MPS2["seat"][0][2], diss.ADAMS_RMS_MPS2["seat"][1][2]
    k1, k2 = diss.KUMAR_RMS_MPS2["seat"][0][2], diss.KUMAR_RMS_MPS2["seat"][1][2]
    return [
        "### The second pass, cushioned by the first pass's pile",
        "",
        "| quantity | pass 1 | pass 2 | pass 2 / pass 1 |",
        "|---|---|---|---|",
        "| model: peak force of the material on the body, MN | "
        f"{f1 / 1e6:.2f} | {f2 / 1e6:.2f} | {f2 / f1:.2f} |",
        f"| model: seat z r.m.s. (band-limited), m/s² | {z1:.2f} | {z2:.2f} | {z2 / z1:.2f} |",
        f"| ADAMS (Table 6.8): seat z r.m.s., m/s² | {a1} | {a2} | {a2 / a1:.2f} |",
        f"| Kumar (Table 6.6): seat z r.m.s., m/s² | {k1} | {k2} | {k2 / k1:.2f} |",
        "",
    ]


def operator_section(path: Path) -> list[str]:
    """The operator models' own validation (hislo-operator), if its results file exists."""
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    lines = [
        "## 5. The seated operator on its own",
        "",
        f"From `{path}` (`hislo-operator --json {path} --plot docs/figures/operator_validation.png`): "
        "each operator on a seat pan driven in z and x, its apparent mass and transmissibilities from the "
        "MuJoCo model (`hislo_env.model.operator_bench`). The standard's ranges (ISO 5982:2019) could not "
        "be obtained, so the checks are those of `hislo_env.evaluation.operator_validation`: the seated "
        "body's z resonance (4-6 Hz, peak about 1.5 x static) and ISO 5982:2001's mean seat-to-head "
        "transmissibility.",
        "",
        "| operator | check | value | allowed | met |",
        "|---|---|---|---|---|",
    ]
    for op in data["operators"]:
        for c in op["checks"]:
            lines.append(
                f"| {op['operator']} | {c['check']} | {c['value']:.2f} | "
                f"{c['allowed'][0]:g}-{c['allowed'][1]:g} | {'yes' if c['met'] else 'no'} |"
            )
    return lines + [
        "",
        "![operator models against the seated-body references](figures/operator_validation.png)",
        "",
    ]


def impact_section(path: Path) -> list[str]:
    """The impact-scaling study (hislo-impact), if its results file exists."""
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    lines = [
        "## 6. Impact physics: one pass into the empty body",
        "",
        f"From `{path}` (`hislo-impact`, `hislo_env.evaluation.impact_scaling`): lower-then-release at "
        "door height h above the floor and a fraction of the door's maximum rate, one 100 t pass, "
        "mean over the seeds. Stream estimate: mdot sqrt(2 g h), the momentum flux of the stream "
        "stopped on the floor (the simulated force counts loose material only: settled lumps join the "
        "body's payload, so the weight in it is that of material landed and not yet settled).",
        "",
        "| rate | h, m | mean flow, t/s | peak force, MN | peak of 0.1 s mean, MN | stream, MN "
        "| seat VDV z |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in data["summary"]:
        for r in s["rows"]:
            lines.append(
                f"| {s['rate_fraction']:.0%} | {r['height_m']:.1f} | {r['mean_flow_kg_s'] / 1e3:.1f} | "
                f"{r['peak_force_n'] / 1e6:.2f} ± {r['peak_force_std_n'] / 1e6:.2f} | "
                f"{r['peak_force_100ms_n'] / 1e6:.2f} | {r['estimate_n'] / 1e6:.2f} | {r['seat_vdv_z']:.2f} |"
            )
    lines += [
        "",
        "| rate | exponent of peak force in h | of the 0.1 s mean | of the stream estimate | of seat VDV |",
        "|---|---|---|---|---|",
    ]
    for s in data["summary"]:
        lines.append(
            f"| {s['rate_fraction']:.0%} | {s['exponent_peak_force']:.2f} | "
            f"{s['exponent_peak_100ms']:.2f} | {s['exponent_estimate']:.2f} | {s['exponent_seat_vdv']:.2f} |"
        )
    full = next(
        x for x in data["summary"] if x["rate_fraction"] == max(y["rate_fraction"] for y in data["summary"])
    )
    lines += [
        "",
        "Against first principles and the literature found (citations as read; the papers' full texts were "
        "not available here):",
        "",
        "- A steady stream's momentum flux grows as h^0.5 and does not depend on how the stream is cut "
        f"up; the peak of the 0.1 s mean force grows as h^{full['exponent_peak_100ms']:.2f} at the full "
        "rate because "
        "it also holds the weight of the loose material (landed, not yet settled), which the estimate "
        "leaves out and which is not a fixed share of the pass.",
        "- The lump-by-lump peak is set by single lumps and by lumps landing together: one lump on a linear "
        "spring-damper contact (MuJoCo's) peaks as h^0.5, an elastic (Hertzian) one as h^0.6, and rockfall "
        "design formulas use H^0.6 (Japan Road Association; Labiouse et al. 1996); the simulated exponent "
        f"{full['exponent_peak_force']:.2f} at the full rate is steeper, probably (not separated here) "
        "because at a low door more lumps land on the heap under the door (30 ms material contact instead "
        "of steel's 8 ms) rather than on the floor, and because lumps falling farther arrive together.",
        "- Aouad & Frimpong's DEM (PFC3D) of a P&H 4100XPC dipper dumping into a CAT 793D: lowering the dump "
        "height from 7.33 m to 4.9 m cut the peak impact force by 17.3 % (local exponents 0.34-0.47, derived "
        "here from their reported reductions), and material already in the body cut it by a further "
        "8.2-10.5 %. Their heights are above this model's range (door 1.8-5.5 m above the floor) and their "
        "force measure is not stated in the abstract; this model's exponent is steeper, and its second-pass "
        "cushioning far stronger (section 1), because lumps here are up to 3.6 t and the first pass's heap "
        "lies under the door.",
    ]
    return lines + ["", "![peak force and seat VDV against drop height](figures/impact_scaling.png)", ""]


def alt_operator_section(name: str, rows: list[dict], alt: list[dict]) -> list[str]:
    """The 21 comparisons with another operator config on the same episodes."""
    lines = [
        f"### The same 21 comparisons with the operator `{name}`",
        "",
        f"Same episodes and seeds, only the operator replaced by `configs/operator/{name}.yaml`; the truck, "
        "material and seat are unchanged (the seat is re-preloaded for the new mass).",
        "",
        f"| check | default | {name} | reference | {name} difference | bar | met |",
        "|---|---|---|---|---|---|---|",
    ]
    for r, a in zip(rows, alt, strict=True):
        if r["model"] is None or a["model"] is None:
            continue
        lines.append(
            f"| {r['check']} | {r['model']:.2f} | {a['model']:.2f} | {a['reference']} | "
            f"{a['difference_pct']:+.0f} % | ±{a['bar_pct']:.0f}% | {'yes' if a['met'] else 'no'} |"
        )
    met = sum(a["met"] for a in alt)
    return lines + ["", f"**{met} of {len(alt)} comparisons met with `{name}`.**", ""]


def _sensitivity_sentence(path: Path, body_z: float) -> str:
    """What `bench/truck_sensitivity.py` found, if its results exist."""
    if not path.is_file():
        return ""
    rows = json.loads(path.read_text())["rows"]
    base = rows[0]["z_rms_mps2"]
    change = {r["variant"]: 100 * (r["z_rms_mps2"]["body"] / base["body"] - 1) for r in rows[1:]}
    top = max(change, key=lambda k: abs(change[k]))
    return (
        f"Changed one at a time by a factor of two (`{path}`, bench/truck_sensitivity.py: contact time "
        "constants, pads, struts, tires, cab mounts, ground), no parameter moves the body's z by more "
        f"than {abs(change[top]):.0f} % ({top}), about the spread between seeds, against the "
        f"{_pct(body_z, diss.ADAMS_FIRST_PASS_Z_RMS_MPS2['body']):+.0f} % that separates it from ADAMS."
    )
