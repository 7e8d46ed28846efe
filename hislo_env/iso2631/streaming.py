"""Chunk-by-chunk evaluation for simulators: weighted signals, r.m.s., VDV and ISO 2631-5 dose.

An environment calls ``process`` once per step with the accelerations of that step's physics
substeps. Each call filters only the new samples (``scipy.signal.sosfilt`` carrying its state;
with numba, `_kernels.sosfilt`, scipy's recursion term for term, the same floats in one call)
and adds their contributions to running sums, so the cost of a call does not grow with the
episode.

Guarantees, for any split of a record into chunks (one sample per chunk included):

- :class:`StreamingWeighting`: the weighted chunks put together are the output of
  :func:`~hislo_env.iso2631.weighting.weight` on the whole record (the same recursion from the
  same zero state), and ``aw`` / ``vdv`` equal :func:`~hislo_env.iso2631.metrics.rms` /
  :func:`~hislo_env.iso2631.metrics.vdv` of it to about 1e-15 relative: the sums are
  compensated (Kahan), so rounding does not grow with the number of chunks.
- :class:`StreamingSpineDose`: the dose equals
  ``acceleration_dose(record, fs_hz, method="sos")`` of the record so far. It differs from the
  standard's FFT method only by the recursive filter's gain error (within 1 % over 0.5-80 Hz;
  on the shock records of ``bench/iso2631_accuracy.py`` the doses agree within 0.04 %).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from . import _kernels
from ._checks import positive_number
from .metrics import total_value
from .spine import DOSE_FACTOR, dose_from_sixth_powers, positive_excursions, spine_sos
from .weighting import weighting_sos


class _CompensatedSum:
    """Running sums with Kahan compensation: the rounding error does not grow with the number of adds."""

    def __init__(self, shape):
        self._sum = np.zeros(shape)
        self._compensation = np.zeros(shape)

    def add(self, values) -> None:
        corrected = values - self._compensation
        total = self._sum + corrected
        self._compensation = (total - self._sum) - corrected
        self._sum = total

    @property
    def value(self) -> np.ndarray:
        return self._sum - self._compensation

    def reset(self) -> None:
        self._sum = np.zeros_like(self._sum)
        self._compensation = np.zeros_like(self._compensation)


def _chunk(values, n_axes: int | None) -> np.ndarray:
    """Validate one chunk of finite floats: ``(n_samples, n_axes)``, or 1-D if ``n_axes`` is None."""
    chunk = np.asarray(values, dtype=float)
    if chunk.ndim != (1 if n_axes is None else 2) or (n_axes is not None and chunk.shape[1] != n_axes):
        wanted = "(n_samples,)" if n_axes is None else f"(n_samples, {n_axes})"
        raise ValueError(f"chunk must have shape {wanted}, got {chunk.shape}")
    if not np.isfinite(chunk).all():
        raise ValueError("chunk contains NaN or infinite samples")
    return chunk


class StreamingWeighting:
    """Frequency weighting and running ISO 2631-1 sums of several axes, fed chunk by chunk.

    Args:
        fs_hz: sample rate (Hz); refused below the weightings'
            :func:`~hislo_env.iso2631.weighting.minimum_fs_hz`.
        weightings: one weighting name per axis (default seat pan x, y, z: Wd, Wd, Wk).
        k_factors: multiplying factors per axis for the total values (default health 1.4, 1.4, 1).

    ``process(chunk)`` takes ``(n_samples, n_axes)`` accelerations (m/s^2) and returns the
    weighted chunk. At any time: ``aw`` (m/s^2, per axis, since the start or the last
    ``reset``), ``vdv`` (m/s^1.75, per axis), ``aw_total`` and ``vdv_total`` (with the k
    factors), ``energy`` (integral of aw^2 dt, m^2/s^3) and ``fourth_power_integral``
    (integral of aw^4 dt, m^4/s^7), ``n_samples`` and ``duration_s``. Before the first sample
    ``aw`` is zero.
    """

    def __init__(self, fs_hz: float, weightings=("Wd", "Wd", "Wk"), k_factors=(1.4, 1.4, 1.0)):
        self.fs_hz = positive_number(fs_hz, "fs_hz")
        self.weightings = tuple(weightings)
        self.k_factors = tuple(float(k) for k in k_factors)
        if len(self.k_factors) != len(self.weightings) or not self.weightings:
            raise ValueError(f"k_factors {k_factors!r} must give one factor per weighting {weightings!r}")
        self.n_axes = len(self.weightings)
        # Axes sharing a weighting go through one sosfilt call: the call overhead (25-30 us)
        # dominates at the chunk sizes of an env step. Contiguous axes are addressed by a slice,
        # which avoids a fancy-index copy.
        self._sos, self._columns, self._states = [], [], []
        for name in dict.fromkeys(self.weightings):
            columns = [i for i, w in enumerate(self.weightings) if w == name]
            contiguous = columns == list(range(columns[0], columns[-1] + 1))
            self._columns.append(slice(columns[0], columns[-1] + 1) if contiguous else np.array(columns))
            self._sos.append(weighting_sos(name, self.fs_hz))
            self._states.append(np.zeros((self._sos[-1].shape[0], 2, len(columns))))
        self._sums = _CompensatedSum((2, self.n_axes))
        self.n_samples = 0

    def reset(self) -> None:
        """Return to rest: zero filter state, sums and sample count."""
        self._states = [np.zeros_like(state) for state in self._states]
        self._sums.reset()
        self.n_samples = 0

    def process(self, chunk) -> np.ndarray:
        """Weight one chunk ``(n_samples, n_axes)`` (m/s^2) and add it to the running sums."""
        samples = _chunk(chunk, self.n_axes)
        weighted = np.empty_like(samples)
        if samples.shape[0] == 0:
            return weighted
        for group, (sos, columns) in enumerate(zip(self._sos, self._columns, strict=True)):
            if _kernels.sosfilt is None:
                weighted[:, columns], self._states[group] = signal.sosfilt(
                    sos, samples[:, columns], axis=0, zi=self._states[group]
                )
            else:  # scipy's floats in one compiled call (`_kernels.sosfilt`), state in place
                block = np.array(samples[:, columns], order="C")  # a copy: the caller's samples stay
                _kernels.sosfilt(sos, block, self._states[group])
                weighted[:, columns] = block
        squared = weighted * weighted
        self._sums.add(np.array((squared.sum(axis=0), np.einsum("ij,ij->j", squared, squared))))
        self.n_samples += samples.shape[0]
        return weighted

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.fs_hz

    @property
    def energy(self) -> np.ndarray:
        """Integral of aw^2 dt per axis (m^2/s^3)."""
        return self._sums.value[0] / self.fs_hz

    @property
    def fourth_power_integral(self) -> np.ndarray:
        """Integral of aw^4 dt per axis (m^4/s^7)."""
        return self._sums.value[1] / self.fs_hz

    @property
    def aw(self) -> np.ndarray:
        """Weighted r.m.s. per axis since the start (m/s^2); zero before the first sample."""
        return np.sqrt(self._sums.value[0] / max(self.n_samples, 1))

    @property
    def vdv(self) -> np.ndarray:
        """Vibration dose value per axis since the start (m/s^1.75)."""
        return self.fourth_power_integral**0.25

    @property
    def aw_total(self) -> float:
        """Vibration total value ``sqrt(sum (k a_w)^2)`` (m/s^2)."""
        return total_value(self.aw, self.k_factors)

    @property
    def vdv_total(self) -> float:
        """Total vibration dose value ``(sum (k VDV)^4)^(1/4)`` (m/s^1.75)."""
        return total_value(self.vdv, self.k_factors, exponent=4.0)


class StreamingSpineDose:
    """ISO 2631-5 acceleration dose of a seat z record fed chunk by chunk (causal, recursive).

    ``process(az_chunk)`` takes a 1-D chunk of seat z acceleration (m/s^2, gravity removed,
    upward positive) and returns the spine response of those samples. ``dose_mps2`` is
    D_z of the record so far (the excursion in progress counts with its maximum so far),
    ``n_peaks`` the number of positive peaks in it. ``fs_hz`` must be at least
    :func:`~hislo_env.iso2631.spine.minimum_sos_fs_hz` (about 454 Hz).
    """

    def __init__(self, fs_hz: float):
        self.fs_hz = positive_number(fs_hz, "fs_hz")
        self._sos = spine_sos(self.fs_hz)
        self._state = np.zeros((self._sos.shape[0], 2))
        self._reset_peaks()

    def reset(self) -> None:
        """Return to rest: zero filter state, no peaks."""
        self._state = np.zeros_like(self._state)
        self._reset_peaks()

    def _reset_peaks(self) -> None:
        self._closed = _CompensatedSum(())
        self._open_peak = 0.0
        self.n_samples = 0
        self._n_closed = 0

    def process(self, az_chunk) -> np.ndarray:
        """Filter one 1-D chunk (m/s^2) and update the peaks; returns the response (m/s^2)."""
        samples = _chunk(az_chunk, None)
        if samples.size == 0:
            return samples.copy()
        response = self._respond(samples)
        peaks, starts_positive, ends_positive = positive_excursions(response)
        if self._open_peak > 0.0:
            if starts_positive:
                peaks[0] = max(peaks[0], self._open_peak)
            else:
                peaks = np.concatenate(([self._open_peak], peaks))
        self._open_peak = 0.0
        if ends_positive:
            self._open_peak = float(peaks[-1])
            peaks = peaks[:-1]
        self._closed.add(float(np.sum(peaks**6)))
        self._n_closed += peaks.size
        self.n_samples += samples.size
        return response

    def _respond(self, samples: np.ndarray) -> np.ndarray:
        if _kernels.sosfilt is None:
            response, self._state = signal.sosfilt(self._sos, samples, zi=self._state)
            return response
        # scipy's floats in one compiled call; the (n_sections, 2) state updated in place
        response = samples.reshape(-1, 1).copy()
        state = self._state.reshape(-1, 2, 1)  # a view, unless a scipy call left a copy-only layout
        _kernels.sosfilt(self._sos, response, state)
        self._state = state.reshape(-1, 2)
        return response.ravel()

    @property
    def n_peaks(self) -> int:
        return self._n_closed + (self._open_peak > 0.0)

    @property
    def dose_mps2(self) -> float:
        """D_z = 1.07 (sum A_i^6)^(1/6) (m/s^2) of the record so far."""
        return dose_from_sixth_powers(self._closed.value + self._open_peak**6)


class StreamingRunningRms:
    """Running r.m.s. (linear trailing window and exponential, both ``tau_s``) of several
    weighted axes, fed chunk by chunk: the same values as
    :func:`~hislo_env.iso2631.metrics.running_rms` of the whole record (the linear window
    carries the last ``window - 1`` squares over; the exponential recursion its state), and
    their maxima, the MTVV."""

    def __init__(self, fs_hz: float, n_axes: int, tau_s: float = 1.0):
        self.window = round(tau_s * positive_number(fs_hz, "fs_hz"))
        if self.window < 1:
            raise ValueError(f"tau_s={tau_s!r} is shorter than one sample at fs_hz={fs_hz!r}")
        self._alpha = -np.expm1(-1.0 / (tau_s * fs_hz))
        self._carry = np.zeros((n_axes, self.window - 1))
        self._state = np.zeros((n_axes, 1))
        self.mtvv_linear = np.zeros(n_axes)
        self.mtvv_exponential = np.zeros(n_axes)

    def process(self, weighted) -> tuple[np.ndarray, np.ndarray]:
        """``weighted`` is ``(n_samples, n_axes)``; returns the linear and exponential running
        r.m.s. of those samples, ``(n_axes, n_samples)`` each."""
        from .metrics import _trailing_mean_square

        x = np.asarray(weighted, dtype=float).T
        n = x.shape[1]
        if n == 0:
            return np.zeros_like(x), np.zeros_like(x)
        joined = np.concatenate([self._carry, x], axis=1)
        linear = np.sqrt(_trailing_mean_square(joined, self.window)[:, -n:])
        self._carry = joined[:, joined.shape[1] - (self.window - 1) :] if self.window > 1 else self._carry
        power, self._state = signal.lfilter(
            [self._alpha], [1.0, self._alpha - 1.0], x * x, axis=1, zi=self._state
        )
        exponential = np.sqrt(power)
        self.mtvv_linear = np.maximum(self.mtvv_linear, linear.max(axis=1))
        self.mtvv_exponential = np.maximum(self.mtvv_exponential, exponential.max(axis=1))
        return linear, exponential


class StreamingFftSpineDose(StreamingSpineDose):
    """ISO 2631-5 dose with the standard's FFT response, fed chunk by chunk.

    The FFT method (:func:`~hislo_env.iso2631.spine.spine_response`) is the causal
    response from rest, convolution with the impulse response of ``H``, which has decayed
    by 1e12 after the padding time (about 4.2 s). This class convolves each chunk with
    that impulse response (overlap-add, the tail carried into the next chunk), so the
    response equals the whole-record FFT method to about 5e-9 of its peak and the dose to
    about 1e-9 (the two sample the band-limited H on different grids),
    with memory bounded by the chunk and the impulse response. Needs ``fs_hz >= 160``."""

    def __init__(self, fs_hz: float):
        from scipy import fft

        from .spine import _PADDING_S, SPINE_BAND_HZ, spine_frequency_response

        fs = positive_number(fs_hz, "fs_hz")
        if fs < 2.0 * SPINE_BAND_HZ[1]:
            raise ValueError(
                f"fs_hz={fs_hz!r} is too low for ISO 2631-5: the band up to {SPINE_BAND_HZ[1]:g} Hz "
                f"needs at least {2 * SPINE_BAND_HZ[1]:g} Hz"
            )
        self.fs_hz = fs
        n_h = int(np.ceil(_PADDING_S * fs))
        n_fft = fft.next_fast_len(8 * n_h, real=True)
        self._h = fft.irfft(spine_frequency_response(fft.rfftfreq(n_fft, d=1.0 / fs)), n_fft)[:n_h]
        self._tail = np.zeros(n_h - 1)
        self._reset_peaks()

    def reset(self) -> None:
        self._tail = np.zeros_like(self._tail)
        self._reset_peaks()

    def _respond(self, samples: np.ndarray) -> np.ndarray:
        full = signal.fftconvolve(samples, self._h)
        m = min(self._tail.size, full.size)
        full[:m] += self._tail[:m]
        n = samples.size
        rest = np.zeros(self._tail.size)
        leftover = self._tail[m:]  # the part of the old tail beyond this chunk
        rest[: leftover.size] += leftover
        beyond = full[n:]
        rest[: beyond.size] += beyond
        self._tail = rest
        return full[:n]


class BatchWeighting:
    """`StreamingWeighting` of many independent records at once (one per simulated
    env), each with the same axes: chunks are ``(n_samples, n_records, n_axes)``.

    Every record's weighted signal, ``aw``, ``vdv`` and ``energy`` equal those of a
    `StreamingWeighting` fed that record alone (the same ``sosfilt`` recursion; the sums
    are plain float64 sums here, which differ from the compensated ones by rounding
    only). ``process(chunk, records=idx)`` feeds a subset of the records (the others do
    not advance), so records may run different numbers of samples."""

    def __init__(
        self, fs_hz: float, n_records: int, weightings=("Wd", "Wd", "Wk"), k_factors=(1.4, 1.4, 1.0)
    ):
        self.fs_hz = positive_number(fs_hz, "fs_hz")
        self.weightings = tuple(weightings)
        self.k_factors = np.asarray(k_factors, dtype=float)
        self.n_records, self.n_axes = int(n_records), len(self.weightings)
        self._sos = {name: weighting_sos(name, self.fs_hz) for name in dict.fromkeys(self.weightings)}
        self._axes = {name: [i for i, w in enumerate(self.weightings) if w == name] for name in self._sos}
        self.reset()

    def reset(self, records=None) -> None:
        if records is None:
            self._states = {
                name: np.zeros((sos.shape[0], 2, self.n_records, len(self._axes[name])))
                for name, sos in self._sos.items()
            }
            self._sums = np.zeros((2, self.n_records, self.n_axes))
            self.n_samples = np.zeros(self.n_records, dtype=np.int64)
            return
        for state in self._states.values():
            state[:, :, records] = 0.0
        self._sums[:, records] = 0.0
        self.n_samples[records] = 0

    def process(self, chunk: np.ndarray, records=None) -> np.ndarray:
        """Weight ``chunk`` (n_samples, n_records or len(records), n_axes) and add it to the sums."""
        sel = slice(None) if records is None else records
        x = np.asarray(chunk, dtype=float)
        out = np.empty_like(x)
        if x.shape[0] == 0:
            return out
        for name, sos in self._sos.items():
            axes = self._axes[name]
            state = self._states[name]
            out[:, :, axes], new = signal.sosfilt(sos, x[:, :, axes], axis=0, zi=state[:, :, sel])
            state[:, :, sel] = new
        self.accumulate(out, records)
        return out

    def accumulate(self, weighted: np.ndarray, records=None, fourth_only: bool = False) -> None:
        """Add already weighted samples (n_samples, n_records, n_axes) to the sums (for a
        simulator that computes the weighting itself, as a linear system of its own).
        ``fourth_only``: the samples' squares and count were added by `add_squares`."""
        sel = slice(None) if records is None else records
        sq = weighted * weighted
        self._sums[1, sel] += (sq * sq).sum(axis=0)
        if not fourth_only:
            self._sums[0, sel] += sq.sum(axis=0)
            self.n_samples[sel] += weighted.shape[0]

    def add_squares(self, record: int, sum_of_squares: np.ndarray, n_samples: int) -> None:
        """Add the sum of squares (per axis) of ``n_samples`` weighted samples of one record,
        computed elsewhere (in closed form); their fourth powers come through `accumulate`."""
        self._sums[0, record] += sum_of_squares
        self.n_samples[record] += int(n_samples)

    def sums(self, record: int) -> tuple[np.ndarray, np.ndarray]:
        """(sum of aw^2, sum of aw^4) per axis of one record, over its samples."""
        return self._sums[0, record].copy(), self._sums[1, record].copy()

    @property
    def energy(self) -> np.ndarray:
        """(n_records, n_axes) integral of aw^2 dt (m^2/s^3)."""
        return self._sums[0] / self.fs_hz

    @property
    def aw(self) -> np.ndarray:
        return np.sqrt(self._sums[0] / np.maximum(self.n_samples, 1)[:, None])

    @property
    def vdv(self) -> np.ndarray:
        return (self._sums[1] / self.fs_hz) ** 0.25

    @property
    def aw_total(self) -> np.ndarray:
        return np.sqrt(np.sum((self.k_factors * self.aw) ** 2, axis=1))

    @property
    def vdv_total(self) -> np.ndarray:
        return np.sum((self.k_factors * self.vdv) ** 4, axis=1) ** 0.25

    def record_summary(self, record: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One record's (aw per axis and total, VDV per axis and total, energy per axis)
        as `aw`, `aw_total`, `vdv`, `vdv_total`, `energy` give them (the same expressions
        on that record's row: the same floats), each computed once. A one-env simulator
        reads this every step; the properties' whole-batch arrays, each recomputing the
        others, took a fifth of its step."""
        r = slice(record, record + 1)
        sums = self._sums[:, r]
        aw = np.sqrt(sums[0] / np.maximum(self.n_samples[r], 1)[:, None])
        vdv = (sums[1] / self.fs_hz) ** 0.25
        aw_all = np.empty(self.n_axes + 1)
        aw_all[:-1] = aw[0]
        aw_all[-1] = np.sqrt(np.sum((self.k_factors * aw) ** 2, axis=1))[0]
        vdv_all = np.empty(self.n_axes + 1)
        vdv_all[:-1] = vdv[0]
        vdv_all[-1] = (np.sum((self.k_factors * vdv) ** 4, axis=1) ** 0.25)[0]
        return aw_all, vdv_all, sums[0, 0] / self.fs_hz


class BatchSpineDose:
    """`StreamingSpineDose` of many seat z records at once: chunks ``(n_samples, n_records)``;
    each record's dose equals that of a `StreamingSpineDose` fed it alone."""

    def __init__(self, fs_hz: float, n_records: int):
        self.fs_hz = positive_number(fs_hz, "fs_hz")
        self._sos = spine_sos(self.fs_hz)
        self.n_records = int(n_records)
        self.reset()

    def reset(self, records=None) -> None:
        if records is None:
            self._state = np.zeros((self._sos.shape[0], 2, self.n_records))
            self._closed = np.zeros(self.n_records)
            self._open = np.zeros(self.n_records)
            return
        self._state[:, :, records] = 0.0
        self._closed[records] = 0.0
        self._open[records] = 0.0

    def process(self, az: np.ndarray, records=None) -> np.ndarray:
        sel = np.arange(self.n_records) if records is None else np.asarray(records)
        x = np.asarray(az, dtype=float)
        if x.shape[0] == 0:
            return x.copy()
        response, self._state[:, :, sel] = signal.sosfilt(self._sos, x, axis=0, zi=self._state[:, :, sel])
        self.accumulate(response, sel)
        return response

    def accumulate(self, response: np.ndarray, records=None) -> None:
        """Add spine-response samples (n_samples, n_records), already filtered, to the peaks
        (compiled when numba is there: `_kernels.spine_accumulate`; else `accumulate_numpy`,
        its reference)."""
        if _kernels.spine_accumulate is None:
            self.accumulate_numpy(response, records)
            return
        sel = np.arange(self.n_records) if records is None else np.asarray(records, dtype=np.int64)
        response = np.asarray(response, dtype=float)
        _kernels.spine_accumulate(response, sel, self._closed, self._open)

    def accumulate_numpy(self, response: np.ndarray, records=None) -> None:
        """`accumulate` in array form (the reference of the compiled scan)."""
        sel = np.arange(self.n_records) if records is None else np.asarray(records)
        n, m = response.shape
        flat = response.T.ravel()  # record after record
        positive = flat > 0.0
        # Runs of positive samples within each record: +1 where one starts, -1 after it ends.
        edges = np.zeros((m, n + 2), dtype=np.int8)
        edges[:, 1:-1] = positive.reshape(m, n)
        edges = np.diff(edges, axis=1)
        r, c = np.nonzero(edges == 1)
        starts = r * n + c
        r, c = np.nonzero(edges == -1)
        ends = r * n + c - 1  # one per run, in the same order
        closed = np.zeros(m)
        open_peak = np.zeros(m)
        old_open = self._open[sel]
        continued = np.zeros(m, dtype=bool)
        if starts.size:
            # Each window [start_i, start_i+1) holds run i and non-positive samples (zeroed),
            # so its maximum is the run's peak.
            peaks = np.maximum.reduceat(np.where(positive, flat, 0.0), starts)
            col = starts // n
            at_start = starts % n == 0
            # A run at the chunk's start continues the excursion left open by the last chunk.
            peaks = np.where(at_start, np.maximum(peaks, old_open[col]), peaks)
            continued[col[at_start]] = True
            still_open = ends % n == n - 1  # reaches the chunk's end: may go on in the next
            np.add.at(closed, col[~still_open], peaks[~still_open] ** 6)
            open_peak[col[still_open]] = peaks[still_open]
        # An open excursion that this chunk did not continue ended with the last chunk.
        closed += np.where((old_open > 0.0) & ~continued, old_open**6, 0.0)
        self._closed[sel] += closed
        self._open[sel] = open_peak

    def sixth_power_sum(self, record: int) -> float:
        """Sum of the peaks^6 of one record so far (the open excursion included)."""
        return float(self._closed[record] + self._open[record] ** 6)

    @property
    def dose_mps2(self) -> np.ndarray:
        return DOSE_FACTOR * (self._closed + self._open**6) ** (1.0 / 6.0)
