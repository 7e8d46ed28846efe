"""``hislo-wbv FILE``: whole-body vibration report of a seat-pan acceleration CSV file.

The file has a header row; the x, y and z seat accelerations (m/s^2, gravity removed from z)
are chosen with ``--x/--y/--z`` (defaults ``ax``, ``ay``, ``az``). The sampling rate comes
from ``--fs`` or from a time column in seconds (``--time-col``, default ``t``), whose steps
must be uniform to 1 %. The report is the :class:`~hislo_env.iso2631.exposure.SeatExposure`
table plus the ISO 2631-5:2018 acceleration dose of z. ``--json`` prints JSON instead
(``--json out.json`` writes it and still prints the table); ``--plot out.png`` draws the
weighted signals and their running r.m.s. against the ISO 2631-1 Annex C comfort bands.

A file that cannot be evaluated (empty, missing column, non-numeric or non-finite value,
non-uniform time steps, sampling rate too low) gives a message naming the problem and exit
status 2.

Example::

    hislo-wbv ride.csv --time-col t --x ax --y ay --z az --exposure-hours 6 --plot ride.png
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys

import numpy as np

from .exposure import COMFORT_BANDS, K_FACTORS, SEAT_WEIGHTINGS, seat_exposure
from .metrics import running_rms
from .spine import daily_dose, dose_from_peaks, response_peaks, spine_response
from .weighting import weight

TIME_STEP_TOLERANCE = 0.01
"""Largest accepted relative deviation of one time step from the mean step."""
_PLOT_POINTS = 4000


class InputError(Exception):
    """The input file cannot be evaluated; the message says why."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hislo-wbv",
        description="ISO 2631-1 / ISO 2631-5 / Directive 2002/44/EC report of seat-pan accelerations in a CSV file.",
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


def _number_column(path: str, name: str, cells: list[str]) -> np.ndarray:
    """Column ``name`` as floats; the message of a bad cell gives its data row and file line."""
    try:
        values = np.array(cells, dtype=float)
    except ValueError:
        for row, cell in enumerate(cells, start=1):
            try:
                float(cell)
            except ValueError:
                raise InputError(
                    f"{path}: data row {row} (line {row + 1}), column {name!r}: {cell!r} is not a number"
                ) from None
        raise
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        row = int(bad[0]) + 1
        raise InputError(
            f"{path}: data row {row} (line {row + 1}), column {name!r}: {cells[row - 1].strip()!r} is not a finite number"
        )
    return values


def read_columns(path: str, names: list[str], delimiter: str = ",") -> dict[str, np.ndarray]:
    """Read the named columns of a CSV file with a header row as float arrays."""
    try:
        with open(path, newline="") as handle:
            rows = [row for row in csv.reader(handle, delimiter=delimiter) if row]
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from exc
    if not rows:
        raise InputError(f"{path} is empty")
    header = [cell.strip() for cell in rows[0]]
    missing = [name for name in names if name not in header]
    if missing:
        raise InputError(
            f"{path}: column {missing[0]!r} not found; the header has {', '.join(map(repr, header))}"
        )
    data = rows[1:]
    if not data:
        raise InputError(f"{path} has a header but no data rows")
    for row, cells in enumerate(data, start=1):
        if len(cells) != len(header):
            raise InputError(
                f"{path}: data row {row} (line {row + 1}) has {len(cells)} fields, the header has {len(header)}"
            )
    return {name: _number_column(path, name, [cells[header.index(name)] for cells in data]) for name in names}


def sampling_rate_hz(path: str, time_s: np.ndarray, name: str) -> float:
    """Sampling rate (Hz) from a time column, which must increase in uniform steps."""
    if time_s.size < 2:
        raise InputError(f"{path}: column {name!r} needs at least two samples to give a sampling rate")
    steps = np.diff(time_s)
    if np.any(steps <= 0.0):
        row = int(np.flatnonzero(steps <= 0.0)[0]) + 2
        raise InputError(
            f"{path}: time column {name!r} does not increase at data row {row} (t = {time_s[row - 1]!r} s)"
        )
    mean_step = (time_s[-1] - time_s[0]) / (time_s.size - 1)
    deviation = float(np.max(np.abs(steps - mean_step)) / mean_step)
    if deviation > TIME_STEP_TOLERANCE:
        raise InputError(
            f"{path}: time steps in column {name!r} are not uniform: they range from {steps.min():.6g} s to "
            f"{steps.max():.6g} s around the mean {mean_step:.6g} s, a deviation of {deviation:.1%} "
            f"(at most {TIME_STEP_TOLERANCE:.0%} is accepted)"
        )
    return 1.0 / mean_step


def _envelope(x: np.ndarray, bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bin centres (sample index) and the minimum and maximum of ``x`` in each bin, for plotting."""
    size = max(1, math.ceil(x.size / bins))
    padded = np.concatenate([x, np.full(-x.size % size, x[-1])]).reshape(-1, size)
    centres = (np.arange(padded.shape[0]) + 0.5) * size
    return centres, padded.min(axis=1), padded.max(axis=1)


def plot_report(out_path: str, records: list[np.ndarray], fs_hz: float, purpose: str) -> None:
    """Save the weighted signals, their running r.m.s. and the total value against the comfort bands."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(10, 9), layout="constrained")
    FigureCanvasAgg(figure)
    panels = figure.subplots(4, 1, sharex=True)
    totals = np.zeros(records[0].size)
    for panel, record, axis, weighting, k in zip(
        panels[:3], records, "xyz", SEAT_WEIGHTINGS, K_FACTORS[purpose], strict=True
    ):
        aw = weight(record, fs_hz, weighting)
        running = running_rms(aw, fs_hz, 1.0, "linear")
        totals += (k * running) ** 2
        centres, low, high = _envelope(aw, _PLOT_POINTS)
        panel.fill_between(
            centres / fs_hz, low, high, color="0.6", lw=0, label=f"weighted a_{axis} ({weighting})"
        )
        step = max(1, running.size // _PLOT_POINTS)
        panel.plot(
            np.arange(0, running.size, step) / fs_hz,
            running[::step],
            color="C3",
            label="running r.m.s. (1 s)",
        )
        panel.set_ylabel("m/s$^2$")
        panel.legend(loc="upper right", fontsize="small")
    total = np.sqrt(totals)
    step = max(1, total.size // _PLOT_POINTS)
    bottom = panels[-1]
    bottom.plot(
        np.arange(0, total.size, step) / fs_hz,
        total[::step],
        color="k",
        label=f"running total value ({purpose} k)",
    )
    top = max(float(total.max()) * 1.2, COMFORT_BANDS[1][2])
    for index, (label, low, high) in enumerate(COMFORT_BANDS):
        if low < top:
            bottom.axhspan(low, min(high, top), color=f"C{index}", alpha=0.15, lw=0, label=label)
    bottom.set_ylim(0.0, top)
    bottom.set_ylabel("m/s$^2$")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper right", fontsize="x-small", ncol=2)
    bottom.set_title("ISO 2631-1 Annex C comfort bands (overlapping)", fontsize="small")
    figure.savefig(out_path, dpi=110)


def main(argv=None) -> int:
    """Run ``hislo-wbv``; returns 0, or exits with status 2 on input that cannot be evaluated."""
    parser = _parser()
    args = parser.parse_args(argv)
    axis_columns = [args.x, args.y, args.z]
    try:
        if args.fs is not None:
            columns = read_columns(args.file, axis_columns, args.delimiter)
            fs_hz, time_column = args.fs, None
        else:
            columns = read_columns(args.file, [args.time_col, *axis_columns], args.delimiter)
            fs_hz, time_column = (
                sampling_rate_hz(args.file, columns[args.time_col], args.time_col),
                args.time_col,
            )
        records = [columns[name] for name in axis_columns]
        try:
            exposure = seat_exposure(
                *records, fs_hz, exposure_hours=args.exposure_hours, purpose=args.purpose
            )
            response = spine_response(records[2], fs_hz)
        except ValueError as exc:
            raise InputError(f"{args.file} (sampling rate {fs_hz:g} Hz): {exc}") from exc
    except InputError as exc:
        parser.error(str(exc))

    peaks = response_peaks(response)
    dose = dose_from_peaks(peaks)
    spine = {
        "method": "fft",
        "dose_mps2": dose,
        "daily_dose_mps2": daily_dose(dose, exposure.duration_s, exposure.exposure_hours * 3600.0),
        "n_peaks": int(peaks.size),
    }
    report = {
        "file": args.file,
        "fs_hz": fs_hz,
        "n_samples": int(records[0].size),
        "columns": {"time": time_column, "x": args.x, "y": args.y, "z": args.z},
        "seat_exposure": exposure.to_dict(),
        "iso2631_5": spine,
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
        plot_report(args.plot, records, fs_hz, args.purpose)
    return 0


if __name__ == "__main__":
    sys.exit(main())
