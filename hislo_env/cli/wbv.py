"""`hislo-wbv FILE`: whole-body vibration report of a seat-pan acceleration CSV file.

The file has a header row; the x, y and z seat accelerations (m/s^2, gravity removed from z)
are chosen with ``--x/--y/--z`` (defaults ``ax``, ``ay``, ``az``). The sampling rate comes
from ``--fs`` or from a time column in seconds (``--time-col``, default ``t``), whose steps
must be uniform to 1 %. The report is the :class:`~hislo_env.iso2631.exposure.SeatExposure`
table plus the ISO 2631-5:2018 acceleration dose of z. ``--json`` prints JSON instead
(``--json out.json`` writes it and still prints the table); ``--plot out.png`` draws the
weighted signals and their running r.m.s. against the ISO 2631-1 Annex C comfort bands.

A file that cannot be evaluated (empty, missing column, non-numeric, non-finite or
implausibly large value, non-uniform time steps, sampling rate too low) gives a message
naming the problem and exit status 2. A record shorter than ``SHORT_RECORD_S`` is
evaluated with a warning when it is extrapolated to the daily exposure.

The file is read in chunks of ``CHUNK_ROWS`` rows and every quantity is accumulated
chunk by chunk (`hislo_env.iso2631.streaming`), so memory stays bounded whatever the
file's length; the results equal the whole-record functions (`seat_exposure`,
`acceleration_dose`) to rounding. With a time column the sampling rate is the mean step
of the whole record: the first pass filters at the rate of the first chunk and, if the
whole record's rate differs, a second pass repeats the evaluation at the exact rate.

Example::

    hislo-wbv ride.csv --time-col t --x ax --y ay --z az --exposure-hours 6 --plot ride.png
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from hislo_env.iso2631.exposure import K_FACTORS
from hislo_env.iso2631.files import SHORT_RECORD_S, InputError, evaluate_file, plot_report
from hislo_env.iso2631.spine import daily_dose


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hislo-wbv",
        description=(
            "ISO 2631-1 / ISO 2631-5 / Directive 2002/44/EC report of seat-pan accelerations in a CSV file."
        ),
    )
    parser.add_argument("file", help="CSV file with a header row")
    parser.add_argument("--fs", type=float, help="sampling rate in Hz (otherwise taken from the time column)")
    parser.add_argument(
        "--time-col", default="t", help="time column in seconds (default: t), ignored with --fs"
    )
    parser.add_argument(
        "--x", default="ax", help="column of the x (fore-aft) acceleration, m/s^2 (default: ax)"
    )
    parser.add_argument(
        "--y", default="ay", help="column of the y (lateral) acceleration, m/s^2 (default: ay)"
    )
    parser.add_argument(
        "--z", default="az", help="column of the z (vertical) acceleration, m/s^2 (default: az)"
    )
    parser.add_argument("--delimiter", default=",", help="field separator (default: ,)")
    parser.add_argument(
        "--exposure-hours", type=float, default=8.0, help="daily exposure the record stands for (default: 8)"
    )
    parser.add_argument(
        "--purpose", choices=tuple(K_FACTORS), default="health", help="multiplying factors (default: health)"
    )
    parser.add_argument(
        "--json",
        nargs="?",
        const="-",
        metavar="OUT",
        help="print JSON instead of the table, or write it to OUT",
    )
    parser.add_argument(
        "--plot", metavar="PNG", help="save a figure of the weighted signals and running r.m.s."
    )
    return parser


def main(argv=None) -> int:
    """Run ``hislo-wbv``; returns 0, or exits with status 2 on input that cannot be evaluated."""
    parser = _parser()
    args = parser.parse_args(argv)
    axis_columns = [args.x, args.y, args.z]
    try:
        if not (math.isfinite(args.exposure_hours) and 0.0 < args.exposure_hours <= 24.0):
            raise InputError(f"--exposure-hours must be in (0, 24] hours, got {args.exposure_hours}")
        if args.fs is not None and not (math.isfinite(args.fs) and args.fs > 0.0):
            raise InputError(f"--fs must be a positive sampling rate in Hz, got {args.fs}")
        evaluation, n_samples = evaluate_file(
            args.file,
            axis_columns,
            args.fs,
            args.time_col,
            args.delimiter,
            args.purpose,
            plot=bool(args.plot),
        )
        fs_hz, time_column = evaluation.fs_hz, (None if args.fs is not None else args.time_col)
        if n_samples < 2:
            raise InputError(f"{args.file}: {n_samples} sample; a record needs at least two")
        exposure = evaluation.exposure(args.exposure_hours)
    except InputError as exc:
        parser.error(str(exc))

    warnings = []
    if exposure.duration_s < SHORT_RECORD_S:
        warnings.append(
            f"the record lasts {exposure.duration_s:.3g} s (< {SHORT_RECORD_S:g} s): A(8) and the daily VDV "
            f"extrapolate it to {args.exposure_hours:g} h, which assumes it is typical of the whole exposure"
        )
    for warning in warnings:
        print(f"hislo-wbv: warning: {warning}", file=sys.stderr)
    dose = evaluation.spine.dose_mps2
    spine = {
        "method": "fft",
        "dose_mps2": dose,
        "daily_dose_mps2": daily_dose(dose, exposure.duration_s, exposure.exposure_hours * 3600.0),
        "n_peaks": int(evaluation.spine.n_peaks),
    }
    report = {
        "file": args.file,
        "fs_hz": fs_hz,
        "n_samples": int(n_samples),
        "columns": {"time": time_column, "x": args.x, "y": args.y, "z": args.z},
        "seat_exposure": exposure.to_dict(),
        "iso2631_5": spine,
        "warnings": warnings,
    }
    text = (
        f"{exposure}\n"
        f"ISO 2631-5:2018 (z): D_z = {spine['dose_mps2']:.4f} m/s2 from {spine['n_peaks']} peaks, "
        f"daily dose D_zd({exposure.exposure_hours:g} h) = {spine['daily_dose_mps2']:.4f} m/s2"
    )
    if args.json == "-":
        print(json.dumps(report, indent=2))
    else:
        print(text)
        if args.json is not None:
            with open(args.json, "w") as handle:
                json.dump(report, handle, indent=2)
    if args.plot:
        plot_report(args.plot, evaluation)
    return 0


if __name__ == "__main__":
    sys.exit(main())
