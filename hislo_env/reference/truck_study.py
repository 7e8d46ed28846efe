"""The truck study: the 3D truck's mass distribution and static sag, and the
dissertation's two-pass impulse case on the 3D model and the 9-DOF reference, with the
dissertation's tables beside them (what ``hislo-truck`` prints and ``hislo-report``
reuses)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.reference import dissertation as diss
from hislo_env.reference import impulse_case
from hislo_env.reference import ninedof as nd

SITES_XYZ = ("seat", "lumbar", "cervical")
SITES_Z = ("cab_floor", "chassis", "body")


def static_report(setup: TruckSetup) -> dict:
    truck = TruckModel(setup)
    lay = truck.layout
    empty_sag = truck.sag(truck.empty_qpos, truck.design_qpos)
    payload = lay.payload(setup.truck.masses.rated_payload_kg)
    truck.set_payload(payload)
    loaded_q = truck.static_pose()
    loaded_sag = truck.sag(loaded_q, truck.empty_qpos)
    return {
        "empty_mass_kg": lay.empty_mass_kg,
        "loaded_mass_kg": lay.empty_mass_kg + payload.mass_kg,
        "gross_machine_mass_kg": setup.truck.masses.gross_machine_mass_kg,
        "front_axle_share_empty": lay.front_axle_share(),
        "front_axle_share_loaded": lay.front_axle_share(payload),
        "payload_cg_m": payload.com_m.tolist(),
        "empty_vs_unloaded_springs": empty_sag.as_dict(),
        "loaded_vs_empty": loaded_sag.as_dict(),
    }


def impulse_report(setup: TruckSetup, case: nd.ImpulseCase, spread_s: float = 0.0) -> tuple[dict, dict]:
    """Run the case as Dirac impulses or, with ``spread_s`` > 0, as passes streaming in
    over ``spread_s`` each; r.m.s. windows start at the pass times either way."""
    windows = impulse_case.pass_windows(tuple(ps.time_s for ps in case.passes))
    if spread_s > 0:
        case = nd.spread(case, spread_s, setup.simulation.timestep_s)
    rec, _ = impulse_case.run_3d(setup, case)
    p9 = nd.from_truck(setup.truck, setup.ground, setup.operator)
    t9 = np.arange(0.0, case.end_time_s + 1e-9, setup.simulation.timestep_s)
    r9 = nd.exact_response(p9, case, t9)
    coord = {"seat": nd.SEAT, "cab_floor": nd.CAB, "chassis": nd.CHASSIS, "body": nd.BODY}
    passes = []
    for k, w in enumerate(windows):
        rms3d = impulse_case.window_rms(rec, w)
        mask = (t9 >= w.start_s) & (t9 < w.end_s)
        rms9 = {
            site: float(np.sqrt(np.mean(r9.acceleration_mps2[mask, i] ** 2))) for site, i in coord.items()
        }
        entry = {
            "pass": k + 1,
            "window_s": [w.start_s, w.end_s],
            "model_3d": {s: v.tolist() for s, v in rms3d.items()},
            "ninedof_z": rms9,
        }
        entry["adams_table_6_8"] = {s: list(diss.ADAMS_RMS_MPS2[s][k]) for s in SITES_XYZ} if k < 2 else {}
        entry["kumar_table_6_6"] = {s: list(diss.KUMAR_RMS_MPS2[s][k]) for s in SITES_XYZ}
        if k == 0:
            entry["adams_z_first_pass"] = dict(diss.ADAMS_FIRST_PASS_Z_RMS_MPS2)
        passes.append(entry)
    series = {
        "t_s": rec.t_s,
        "seat_z": rec.acc_mps2["seat"][:, 2],
        "lumbar_z": rec.acc_mps2["lumbar"][:, 2],
        "cervical_z": rec.acc_mps2["cervical"][:, 2],
        "t9_s": t9,
        "seat_z_9dof": r9.acceleration_mps2[:, nd.SEAT],
    }
    report = {"spread_s": spread_s, "windows": passes}
    return report, series


def plot(series: dict, path: Path, spread_s: float) -> None:
    """Seat vertical acceleration and its running r.m.s. (the dissertation's Figures
    7.1/7.2) for the Dirac and the streamed case, with the 9-DOF model's seat."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hislo_env.iso2631 import running_rms

    fig, axes = plt.subplots(2, 2, figsize=(13, 7), sharex=True)
    for col, (key, label) in enumerate(
        (("dirac", "Dirac impulse (eq. 3.1)"), ("streamed", f"streamed over {spread_s:.1f} s"))
    ):
        s = series[key]
        t = s["t_s"]
        fs = 1.0 / (t[1] - t[0])
        ax = axes[0, col]
        ax.plot(t, s["seat_z"], lw=0.5, label="3D model, seat z")
        ax.plot(s["t9_s"], s["seat_z_9dof"], lw=0.5, alpha=0.7, label="9-DOF, seat z")
        ax.set_title(label)
        ax.set_ylabel("acceleration, m/s$^2$")
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[1, col]
        for name in ("seat_z", "lumbar_z", "cervical_z"):
            ax.plot(t, running_rms(s[name], fs, 1.0, method="linear"), label=name.replace("_", " "))
        ax.set_ylabel("running r.m.s. (1 s), m/s$^2$")
        ax.set_xlabel("time, s")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("Two-pass case on the 3D CAT 793D model, unweighted (passes at 0.1 s and 38 s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
