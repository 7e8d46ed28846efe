"""`hislo-modes`: natural frequencies side by side, from the dissertation to the 3D model.

Columns: the dissertation's reported frequencies (A.6) and its ADAMS tables (A.1 9-DOF,
A.2 38-DOF); the roots of its polynomial A.5 as printed; the eigenvalues of its matrix
A.3 as printed; the project's 9-DOF model with the dissertation's parameters and with
the project's parameters; the MuJoCo build of each 9-DOF model linearised with
`mjd_transitionFD`; and the lowest modes of the full 3D MuJoCo truck, empty and loaded.
All frequencies are undamped natural frequencies in Hz.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

import numpy as np

from hislo_env.config import loader
from hislo_env.evaluation.results import write_json
from hislo_env.model.truck import TruckSetup
from hislo_env.reference.modes import N_3D_MODES, compute


def _fmt(x: float) -> str:
    return f"{x:7.3f}"


def render_text(res: dict) -> str:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="Natural frequencies, Hz (undamped)", show_lines=False)
    cols = [
        ("Diss. A.6", res["dissertation_A6_hz"]),
        ("ADAMS 9-DOF (A.1)", res["dissertation_tableA1_adams_9dof_hz"]),
        ("ADAMS 38-DOF (A.2)", res["dissertation_tableA2_adams_38dof_hz"]),
        ("roots of A.5", res["A5_roots_hz"]),
        ("eig of A.3", res["A3_eigen_hz"]),
        ("9-DOF diss. params", res["ninedof_dissertation_parameters"]["frequencies_hz"]),
        ("  MuJoCo 9-DOF", res["ninedof_dissertation_parameters"]["mujoco_frequencies_hz"]),
        ("9-DOF project", res["ninedof_project_parameters"]["frequencies_hz"]),
        ("  MuJoCo 9-DOF", res["ninedof_project_parameters"]["mujoco_frequencies_hz"]),
    ]
    table.add_column("#", justify="right")
    for name, _ in cols:
        table.add_column(name, justify="right")
    table.add_column("3D empty", justify="right")
    table.add_column("3D loaded", justify="right")
    neg = set(res["A5_negative_roots"])
    roots = res["A5_roots_lambda"]
    order = np.argsort(res["A5_roots_hz"])
    a5_sorted = [(res["A5_roots_hz"][i], roots[i] in neg) for i in order]
    for i in range(max(9, N_3D_MODES)):
        row = [str(i + 1)]
        for name, values in cols:
            if i >= len(values):
                row.append("")
            elif name == "roots of A.5":
                f, negative = a5_sorted[i]
                row.append(_fmt(f) + ("*" if negative else " "))
            else:
                row.append(_fmt(values[i]))
        for key in ("mujoco_3d_empty", "mujoco_3d_loaded"):
            modes = res[key]
            row.append(
                f"{modes[i]['frequency_hz']:6.2f} {modes[i]['dominant_dof']}" if i < len(modes) else ""
            )
        table.add_row(*row)
    console = Console(record=True, width=230, file=io.StringIO())
    console.print(table)
    nine_p = res["ninedof_project_parameters"]["mujoco_max_relative_difference"]
    nine_d = res["ninedof_dissertation_parameters"]["mujoco_max_relative_difference"]
    console.print(
        f"* negative root lambda = {res['A5_negative_roots'][0]:.1f} (rad/s)^2: "
        "A.6 reports sqrt(|lambda|) as a frequency.\n"
        f"MuJoCo 9-DOF vs 9-DOF matrices, largest frequency difference: {100 * nine_d:.2e} % (dissertation "
        f"parameters), {100 * nine_p:.2e} % (project parameters).\n"
        f"3D model: {res['configs']['truck']}, {res['configs']['ground']}, "
        f"loaded = {res['loaded_payload_kg'] / 1000:.0f} t payload; "
        "see docs/truck_model.md for what every column means and why they differ."
    )
    return console.export_text()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-modes", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the table as JSON")
    ap.add_argument("--truck", default="cat793d", help="truck config name or YAML path")
    ap.add_argument("--ground", default="frozen", help="ground config name or YAML path")
    ap.add_argument("--operator", default="two_mass", help="operator config name or YAML path")
    ap.add_argument("--output", type=Path, help="also write the JSON to this file")
    args = ap.parse_args(argv)
    try:
        setup = TruckSetup.default(args.truck, args.ground, args.operator)
    except loader.ConfigError as err:
        print(f"hislo-modes: {err}", file=sys.stderr)
        return 2
    res = compute(setup)
    if args.output:
        write_json(args.output, res)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(render_text(res), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
