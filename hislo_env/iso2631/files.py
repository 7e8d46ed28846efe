"""Whole-body vibration of a seat-pan acceleration CSV file, read in bounded memory
(what ``hislo-wbv`` reports; the command itself is `hislo_env.cli.wbv`).

`evaluate_file` reads the file in chunks of ``CHUNK_ROWS`` rows and accumulates every
quantity chunk by chunk (`hislo_env.iso2631.streaming`), so memory stays bounded whatever
the file's length; the results equal the whole-record functions (`seat_exposure`,
`acceleration_dose`) to rounding. With a time column the sampling rate is the mean step
of the whole record: the first pass filters at the rate of the first chunk and, if the
whole record's rate differs, a second pass repeats the evaluation at the exact rate. A
file that cannot be evaluated raises `InputError` naming the problem.
"""

from __future__ import annotations

import csv

import numpy as np

from .exposure import COMFORT_BANDS, K_FACTORS, SEAT_WEIGHTINGS
from .streaming import StreamingFftSpineDose, StreamingRunningRms, StreamingWeighting

TIME_STEP_TOLERANCE = 0.01
"""Largest accepted relative deviation of one time step from the mean step."""
MAX_ABS_ACCELERATION_MPS2 = 1.0e5
"""Larger values (10,000 g) are no seat-pan acceleration but a wrong unit or column; they
are refused, also because their fourth and sixth powers overflow the sums."""
SHORT_RECORD_S = 60.0
"""A record shorter than this (a project choice: ISO 2631-1 asks for a measurement long
enough to be typical of the exposure, without a number) is extrapolated to the daily
exposure with a warning."""
RATE_TOLERANCE = 1e-9
"""Relative difference between the first chunk's sampling rate and the whole record's
above which the file is read a second time at the exact rate."""
CHUNK_ROWS = 16384  # rows per chunk: ~5 MB of parsed cells
_PLOT_POINTS = 4000


class InputError(Exception):
    """The input file cannot be evaluated; the message says why."""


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
            f"{path}: data row {row} (line {row + 1}), column {name!r}: "
            f"{cells[row - 1].strip()!r} is not a finite number"
        )
    return values


def _check_magnitude(path: str, name: str, values: np.ndarray, first_row: int) -> None:
    big = np.flatnonzero(np.abs(values) > MAX_ABS_ACCELERATION_MPS2)
    if big.size:
        row = first_row + int(big[0])
        raise InputError(
            f"{path}: data row {row} (line {row + 1}), column {name!r}: "
            f"{float(values[big[0]])!r} m/s^2 is beyond +-{MAX_ABS_ACCELERATION_MPS2:g} m/s^2 (10,000 g): "
            "not a seat acceleration (wrong unit or column?)"
        )


def stream_columns(path: str, names: list[str], delimiter: str = ",", chunk_rows: int = CHUNK_ROWS):
    """Yield ``(first_data_row, {name: float array})`` chunks of the named columns of a
    CSV file with a header row, checked as `read_columns` checks the whole file."""
    try:
        handle = open(path, newline="")  # noqa: SIM115 - closed in the finally below
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from exc
    try:
        reader = (row for row in csv.reader(handle, delimiter=delimiter) if row)
        first = next(reader, None)
        if first is None:
            raise InputError(f"{path} is empty")
        header = [cell.strip() for cell in first]
        missing = [name for name in names if name not in header]
        if missing:
            raise InputError(
                f"{path}: column {missing[0]!r} not found; the header has {', '.join(map(repr, header))}"
            )
        index = [header.index(name) for name in names]
        row, chunk = 1, []
        for cells in reader:
            if len(cells) != len(header):
                raise InputError(
                    f"{path}: data row {row + len(chunk)} (line {row + len(chunk) + 1}) "
                    f"has {len(cells)} fields, the header has {len(header)}"
                )
            chunk.append(cells)
            if len(chunk) == chunk_rows:
                yield row, _chunk_columns(path, names, index, chunk, row)
                row, chunk = row + len(chunk), []
        if chunk:
            yield row, _chunk_columns(path, names, index, chunk, row)
        elif row == 1:
            raise InputError(f"{path} has a header but no data rows")
    finally:
        handle.close()


def _chunk_columns(
    path: str, names: list[str], index: list[int], rows: list[list[str]], first_row: int
) -> dict:
    out = {}
    for name, i in zip(names, index, strict=True):
        try:
            out[name] = _number_column(path, name, [cells[i] for cells in rows])
        except InputError as exc:
            # _number_column counts rows from 1 within the chunk: shift to the file's rows.
            message = str(exc)
            local = int(message.split("data row ")[1].split(" ")[0])
            raise InputError(
                message.replace(
                    f"data row {local} (line {local + 1})",
                    f"data row {first_row + local - 1} (line {first_row + local})",
                )
            ) from None
    return out


class _Envelope:
    """Per-bin minimum and maximum of several series fed chunk by chunk, for plotting a
    record of any length with a bounded number of points: bins of ``size`` samples, and
    when there are more than ``3 * points`` bins, neighbours are merged pairwise."""

    def __init__(self, n_series: int, size: int, points: int = _PLOT_POINTS):
        self.size, self.points = max(1, size), points
        self.centres = np.zeros(0)
        self.low = np.zeros((n_series, 0))
        self.high = np.zeros((n_series, 0))
        self._pending = np.zeros((n_series, 0))
        self._start = 0  # sample index of the first pending sample

    def add(self, x: np.ndarray) -> None:
        x = np.concatenate([self._pending, x], axis=1)
        full = (x.shape[1] // self.size) * self.size
        if full:
            blocks = x[:, :full].reshape(x.shape[0], -1, self.size)
            centres = self._start + (np.arange(blocks.shape[1]) + 0.5) * self.size
            self.centres = np.concatenate([self.centres, centres])
            self.low = np.concatenate([self.low, blocks.min(axis=2)], axis=1)
            self.high = np.concatenate([self.high, blocks.max(axis=2)], axis=1)
        self._pending = x[:, full:]
        self._start += full
        while self.centres.size > 3 * self.points:
            even = self.centres.size // 2 * 2
            tail = slice(even, None)
            self.centres = np.concatenate(
                [self.centres[:even].reshape(-1, 2).mean(axis=1), self.centres[tail]]
            )
            self.low = np.concatenate(
                [self.low[:, :even].reshape(self.low.shape[0], -1, 2).min(axis=2), self.low[:, tail]], axis=1
            )
            self.high = np.concatenate(
                [self.high[:, :even].reshape(self.high.shape[0], -1, 2).max(axis=2), self.high[:, tail]],
                axis=1,
            )
            self.size *= 2

    def finish(self) -> None:
        if self._pending.shape[1]:
            self.centres = np.append(self.centres, self._start + self._pending.shape[1] / 2)
            self.low = np.concatenate([self.low, self._pending.min(axis=1, keepdims=True)], axis=1)
            self.high = np.concatenate([self.high, self._pending.max(axis=1, keepdims=True)], axis=1)
            self._start += self._pending.shape[1]
            self._pending = self._pending[:, :0]


class _Evaluation:
    """Everything `hislo-wbv` reports, accumulated chunk by chunk at one sampling rate."""

    def __init__(self, fs_hz: float, purpose: str, plot_bin: int | None):
        self.fs_hz, self.purpose = fs_hz, purpose
        self.k = K_FACTORS[purpose]
        self.weighting = StreamingWeighting(fs_hz, SEAT_WEIGHTINGS, self.k)
        self.running = StreamingRunningRms(fs_hz, 3)
        self.spine = StreamingFftSpineDose(fs_hz)
        self.peak = np.zeros(3)
        # Plot series: weighted x, y, z; their 1 s running r.m.s.; the running total value.
        self.trace = _Envelope(7, plot_bin) if plot_bin else None

    def process(self, ax: np.ndarray, ay: np.ndarray, az: np.ndarray) -> None:
        weighted = self.weighting.process(np.column_stack([ax, ay, az]))
        linear, _ = self.running.process(weighted)
        self.peak = np.maximum(self.peak, np.abs(weighted).max(axis=0))
        self.spine.process(az)
        if self.trace is not None:
            total = np.sqrt(np.sum((np.asarray(self.k)[:, None] * linear) ** 2, axis=0))
            self.trace.add(np.vstack([weighted.T, linear, total]))

    def exposure(self, hours: float):
        from .exposure import AxisExposure, assemble_exposure

        aw, vdvs = self.weighting.aw, self.weighting.vdv
        axes = []
        for i, (name, weighting, k) in enumerate(zip("xyz", SEAT_WEIGHTINGS, self.k, strict=True)):
            with np.errstate(invalid="ignore", divide="ignore"):
                crest = float(self.peak[i] / aw[i]) if aw[i] > 0 else float("nan")
            axes.append(
                AxisExposure(
                    axis=name,
                    weighting=weighting,
                    k=k,
                    a_w=float(aw[i]),
                    vdv=float(vdvs[i]),
                    mtvv_linear=float(self.running.mtvv_linear[i]),
                    mtvv_exponential=float(self.running.mtvv_exponential[i]),
                    crest_factor=crest,
                )
            )
        return assemble_exposure(tuple(axes), self.fs_hz, self.weighting.duration_s, hours, self.purpose)


class _TimeSteps:
    """Online checks of a time column: increasing, and (at the end) uniform steps."""

    def __init__(self, path: str, name: str):
        self.path, self.name = path, name
        self.first = self.last = None
        self.n = 0
        self.min_step, self.max_step = np.inf, -np.inf

    def add(self, t: np.ndarray, first_row: int) -> None:
        joined = t if self.last is None else np.concatenate([[self.last], t])
        steps = np.diff(joined)
        if steps.size and np.any(steps <= 0.0):
            k = int(np.flatnonzero(steps <= 0.0)[0])
            row = first_row + k + (1 if self.last is None else 0)
            raise InputError(
                f"{self.path}: time column {self.name!r} does not increase at data row {row} "
                f"(t = {float(joined[k + 1])!r} s)"
            )
        if steps.size:
            self.min_step, self.max_step = min(self.min_step, steps.min()), max(self.max_step, steps.max())
        self.first = t[0] if self.first is None else self.first
        self.last = t[-1]
        self.n += t.size

    def rate_hz(self) -> float:
        if self.n < 2:
            raise InputError(
                f"{self.path}: column {self.name!r} needs at least two samples to give a sampling rate"
            )
        mean_step = (self.last - self.first) / (self.n - 1)
        deviation = float(max(self.max_step - mean_step, mean_step - self.min_step) / mean_step)
        if deviation > TIME_STEP_TOLERANCE:
            raise InputError(
                f"{self.path}: time steps in column {self.name!r} are not uniform: they range from "
                f"{self.min_step:.6g} s to {self.max_step:.6g} s around the mean {mean_step:.6g} s, "
                f"a deviation of {deviation:.1%} (at most {TIME_STEP_TOLERANCE:.0%} is accepted)"
            )
        return 1.0 / mean_step


def evaluate_file(
    path: str,
    axis_columns: list[str],
    fs_hz: float | None,
    time_col: str,
    delimiter: str,
    purpose: str,
    plot: bool,
    chunk_rows: int = CHUNK_ROWS,
) -> tuple[_Evaluation, int]:
    """Stream the file through an `_Evaluation`; returns it and the number of samples."""
    import os

    names = axis_columns if fs_hz is not None else [time_col, *axis_columns]
    rate = fs_hz
    for _attempt in range(2):
        evaluation = None
        times = _TimeSteps(path, time_col) if fs_hz is None else None
        n = 0
        waiting = []  # chunks read before the rate is known (a first chunk of one row)
        for first_row, cols in stream_columns(path, names, delimiter, chunk_rows):
            for name in axis_columns:
                _check_magnitude(path, name, cols[name], first_row)
            if times is not None:
                times.add(cols[time_col], first_row)
                if rate is None:
                    if times.n < 2:
                        waiting.append(cols)
                        continue
                    rate = 1.0 / ((times.last - times.first) / (times.n - 1))
            if evaluation is None:
                bin_size = None
                if plot:
                    rows_estimate = os.path.getsize(path) / _bytes_per_row(path)
                    bin_size = max(1, int(rows_estimate // _PLOT_POINTS))
                evaluation = _make_evaluation(path, rate, purpose, bin_size)
            for part in [*waiting, cols]:
                evaluation.process(*(part[name] for name in axis_columns))
                n += part[axis_columns[0]].size
            waiting = []
        n += sum(part[axis_columns[0]].size for part in waiting)
        if times is None:
            break
        exact = times.rate_hz()
        # Within 1e-9 the weighted results differ by about as much: keep the first pass.
        if evaluation is not None and abs(exact - rate) <= RATE_TOLERANCE * exact:
            break
        rate = exact  # the first chunk's rate was not the record's: evaluate again at the exact rate
    if evaluation is None:
        evaluation = _make_evaluation(path, rate, purpose, None)
    if evaluation.trace is not None:
        evaluation.trace.finish()
    return evaluation, n


def _bytes_per_row(path: str) -> float:
    # From the first 64 kB, to size the plot bins before the end of the file is known.
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
    return max(1.0, len(head) / max(1, head.count(b"\n")))


def _make_evaluation(path: str, fs_hz: float, purpose: str, plot_bin: int | None) -> _Evaluation:
    try:
        return _Evaluation(fs_hz, purpose, plot_bin)
    except ValueError as exc:
        raise InputError(f"{path} (sampling rate {fs_hz:g} Hz): {exc}") from exc


def plot_report(out_path: str, evaluation: _Evaluation) -> None:
    """Save the weighted signals, their running r.m.s. and the total value against the comfort bands."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    trace, fs_hz = evaluation.trace, evaluation.fs_hz
    t = trace.centres / fs_hz
    figure = Figure(figsize=(10, 9), layout="constrained")
    FigureCanvasAgg(figure)
    panels = figure.subplots(4, 1, sharex=True)
    for i, (panel, axis, weighting) in enumerate(zip(panels[:3], "xyz", SEAT_WEIGHTINGS, strict=True)):
        panel.fill_between(
            t, trace.low[i], trace.high[i], color="0.6", lw=0, label=f"weighted a_{axis} ({weighting})"
        )
        panel.plot(t, trace.high[3 + i], color="C3", label="running r.m.s. (1 s)")
        panel.set_ylabel("m/s$^2$")
        panel.legend(loc="upper right", fontsize="small")
    total = trace.high[6]
    bottom = panels[-1]
    bottom.plot(t, total, color="k", label=f"running total value ({evaluation.purpose} k)")
    top = max(float(total.max()) * 1.2 if total.size else 0.0, COMFORT_BANDS[1][2])
    for index, (label, low, high) in enumerate(COMFORT_BANDS):
        if low < top:
            bottom.axhspan(low, min(high, top), color=f"C{index}", alpha=0.15, lw=0, label=label)
    bottom.set_ylim(0.0, top)
    bottom.set_ylabel("m/s$^2$")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper right", fontsize="x-small", ncol=2)
    bottom.set_title("ISO 2631-1 Annex C comfort bands (overlapping)", fontsize="small")
    figure.savefig(out_path, dpi=110)
