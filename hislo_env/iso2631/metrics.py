"""ISO 2631-1 evaluation quantities of a frequency-weighted acceleration ``aw`` (m/s^2).

Every function takes a 1-D record, or a 2-D array of records along ``axis`` (default: the last
axis), and refuses NaN or infinite samples. Integrals over time are rectangle sums
``sum(x) / fs``, the same sums :class:`~hislo_env.iso2631.streaming.StreamingWeighting` keeps.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from ._checks import choice, positive_number, signal_array

RUNNING_METHODS = ("linear", "exponential")


def rms(aw, axis: int = -1):
    """Weighted r.m.s. ``a_w = sqrt(mean(aw^2))`` (m/s^2) over the whole record."""
    samples = signal_array(aw, "aw")
    return np.sqrt(np.mean(samples**2, axis=axis))


def vdv(aw, fs_hz: float, axis: int = -1):
    """Vibration dose value ``(integral aw^4 dt)^(1/4)`` (m/s^1.75) of the whole record."""
    samples = signal_array(aw, "aw")
    fs = positive_number(fs_hz, "fs_hz")
    fourth = np.square(samples)
    np.square(fourth, out=fourth)  # in place: samples**4 would take the slow general power path
    return (np.sum(fourth, axis=axis) / fs) ** 0.25


def crest_factor(aw, axis: int = -1):
    """Crest factor ``max|aw| / a_w`` (dimensionless); NaN for an identically zero record."""
    samples = signal_array(aw, "aw")
    peak = np.max(np.abs(samples), axis=axis)
    level = np.sqrt(np.mean(samples**2, axis=axis))
    # A zero level implies a zero peak: 0/0 gives the NaN this function promises.
    with np.errstate(invalid="ignore"):
        return peak / level


def _trailing_mean_square(x: np.ndarray, window: int) -> np.ndarray:
    """Mean of ``x^2`` over the last ``window`` samples along the last axis, zeros before the start.

    A cumulative sum would give each window as a difference of two large totals: after a
    burst the result would be rounding noise (even negative) instead of exactly zero. Here
    each window is split at a multiple of ``window`` into the tail of one block and the head
    of the next, both sums of non-negative terms. The work is done in two arrays because
    touching fresh memory costs more than the arithmetic on long records.
    """
    n = x.shape[-1]
    blocks = -(-n // window)
    head = np.zeros(x.shape[:-1] + (blocks + 1, window))
    np.square(x, out=head.reshape(x.shape[:-1] + (-1,))[..., window : window + n])
    tail = np.cumsum(head[..., ::-1], axis=-1)[..., ::-1]
    np.cumsum(head, axis=-1, out=head)
    # Window ending at position r of block k: head of block k up to r, plus the tail of
    # block k-1 from r+1 on (nothing when r is the last position).
    head[..., 1:, :-1] += tail[..., :-1, 1:]
    sums = head.reshape(x.shape[:-1] + (-1,))[..., window : window + n]
    return np.divide(sums, window, out=sums)


def running_rms(aw, fs_hz: float, tau_s: float = 1.0, method: str = "linear", axis: int = -1) -> np.ndarray:
    """Running r.m.s. (m/s^2) of ``aw``, one value per sample, with integration time ``tau_s``.

    - ``"linear"``: r.m.s. over the trailing window of ``round(tau_s * fs_hz)`` samples ending
      at each sample. During the first ``tau_s`` the window reaches back before the record,
      where the signal counts as zero (the same rest the weighting filters start from), so
      the value grows from zero and a steady signal reaches its level only after ``tau_s``.
      It returns to exactly zero ``tau_s`` after the signal stops.
    - ``"exponential"``: ``y_i = (1 - alpha) y_(i-1) + alpha aw_i^2`` with
      ``alpha = 1 - exp(-1 / (tau_s fs_hz))`` and ``y_(-1) = 0``, returning ``sqrt(y_i)``;
      after the signal stops the value decays as ``exp(-t / (2 tau_s))``.
    """
    samples = signal_array(aw, "aw")
    fs = positive_number(fs_hz, "fs_hz")
    tau = positive_number(tau_s, "tau_s")
    choice(method, "method", RUNNING_METHODS)
    along_last = np.moveaxis(samples, axis, -1)
    if method == "linear":
        window = round(tau * fs)
        if window < 1:
            raise ValueError(f"tau_s={tau_s!r} is shorter than one sample at fs_hz={fs_hz!r}")
        mean_power = _trailing_mean_square(along_last, window)
    else:
        alpha = -np.expm1(-1.0 / (tau * fs))
        mean_power = signal.lfilter([alpha], [1.0, alpha - 1.0], np.square(along_last), axis=-1)
    return np.moveaxis(np.sqrt(mean_power, out=mean_power), -1, axis)


def mtvv(aw, fs_hz: float, tau_s: float = 1.0, method: str = "linear", axis: int = -1):
    """Maximum transient vibration value (m/s^2): the largest :func:`running_rms`."""
    return np.max(running_rms(aw, fs_hz, tau_s, method, axis), axis=axis)


def total_value(per_axis, k_factors, exponent: float = 2.0) -> float:
    """Combine per-axis values with multiplying factors: ``(sum (k_i v_i)^n)^(1/n)``.

    ``exponent`` 2 gives the vibration total value a_v from the a_w, 4 the total VDV.
    """
    values = np.asarray(per_axis, dtype=float)
    factors = np.asarray(k_factors, dtype=float)
    if values.shape != factors.shape:
        raise ValueError(f"k_factors {tuple(factors)} must match the {values.size} axis values")
    return float(np.sum((factors * values) ** exponent) ** (1.0 / exponent))
