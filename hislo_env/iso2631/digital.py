"""Analog second-order sections and their digital counterparts, one biquad per section.

The ISO 2631-1 weightings and the ISO 2631-5 seat-to-spine model are products of analog
sections of at most second order. :func:`digital_section` turns one such section into one
digital second-order section ("magnitude-matched" design, after M. Vicanek, *Matched Second
Order Digital Filters*, 2016, extended here to sections with finite zeros):

- poles map exactly, ``z = exp(p / fs)`` (impulse invariance), so every resonance keeps its
  frequency and damping;
- finite analog zeros map the same way; a zero at ``s = 0`` lands on ``z = 1``, so a high-pass
  still blocks DC exactly;
- the zeros the section has at infinity (one per degree the numerator lacks) and the gain are
  free; they are chosen so that the digital gain equals the analog gain at DC, at the top of
  the band of interest and at the Nyquist frequency, taking as many of these points, in this
  order, as there are free coefficients (DC is skipped for a section that blocks it).

The bilinear transform would also give one biquad per section, but it compresses the whole
frequency axis into the Nyquist interval: pre-warped at each section's own corner it is exact
there only, and the Wk and Wd gains come out up to 5.7 % wrong in 0.5-80 Hz at fs = 500 Hz
(1.4 % at 1 kHz). The matched design stays within 0.08 % at 500 Hz (``bench/iso2631_accuracy.py``
prints both; ``docs/iso2631.md`` has the table). Its price is a phase lead that is almost a
pure time advance of 0.5-1.5 samples (3.5 for the ISO 2631-5 model); the ISO quantities
(r.m.s., VDV, MTVV, crest factor, ISO 2631-5 peaks) do not depend on a time shift.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

# Frequencies at which the gain error is evaluated; the error curves are smooth, the
# largest error sits at the band top, which the grid contains.
_GRID_POINTS = 400


@dataclass(frozen=True)
class AnalogSection:
    """Analog transfer function ``num(s) / den(s)`` with ``s`` in rad/s, degree at most 2.

    Coefficients are listed highest power first without leading zeros, as for ``numpy.polyval``.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]

    def response(self, f_hz) -> np.ndarray:
        """Complex gain at the frequencies ``f_hz`` (Hz)."""
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s)


def analog_response(sections, f_hz) -> np.ndarray:
    """Complex gain of the product of ``sections`` at the frequencies ``f_hz`` (Hz)."""
    gain = np.ones(np.shape(f_hz), dtype=complex)
    for section in sections:
        gain = gain * section.response(f_hz)
    return gain


def _mapped_factors(roots_s, f_hz, fs_hz) -> np.ndarray:
    """``|prod_k (1 - exp(r_k / fs) z^-1)|`` at ``z = exp(j 2 pi f / fs)``, for each ``f_hz``.

    Each factor equals ``|expm1(r_k / fs - j 2 pi f / fs)|``, evaluated without the
    cancellation that the polynomial coefficients suffer when the roots sit close to z = 1
    (a 0.4 Hz pole at a high sample rate).
    """
    x = np.asarray(roots_s)[:, None] / fs_hz - 2j * np.pi * np.asarray(f_hz)[None, :] / fs_hz
    real = np.expm1(x.real) * np.cos(x.imag) - 2.0 * np.sin(x.imag / 2.0) ** 2
    return np.prod(np.hypot(real, np.exp(x.real) * np.sin(x.imag)), axis=0)


def digital_section(section: AnalogSection, fs_hz: float, f_top_hz: float) -> np.ndarray:
    """One digital second-order section ``[b0, b1, b2, 1, a1, a2]`` for an analog ``section``.

    ``f_top_hz`` is the top of the band where the gain must be right; it has to lie below the
    Nyquist frequency ``fs_hz / 2``. Raises ValueError if no real minimum-phase section can meet
    the gain targets, which only happens far below the sample rates
    :func:`lowest_rate_hz` accepts.
    """
    nyquist_hz = fs_hz / 2.0
    if not 0.0 < f_top_hz < nyquist_hz:
        raise ValueError(f"f_top_hz={f_top_hz} must lie between 0 and the Nyquist frequency {nyquist_hz} Hz")
    poles_s, zeros_s = np.roots(section.den), np.roots(section.num)
    a = np.poly(np.exp(poles_s / fs_hz)).real
    b_mapped = np.atleast_1d(np.poly(np.exp(zeros_s / fs_hz)).real)
    free = len(section.den) - len(section.num)

    blocks_dc = section.num[-1] == 0.0
    match_hz = np.array([f for f in (0.0, f_top_hz, nyquist_hz) if not (blocks_dc and f == 0.0)][: free + 1])
    target = (
        np.abs(section.response(match_hz))
        * _mapped_factors(poles_s, match_hz, fs_hz)
        / _mapped_factors(zeros_s, match_hz, fs_hz)
    )

    # The free factor c(z) = c0 + c1 z^-1 + c2 z^-2 has |c|^2 = B0 phi0 + B1 phi1 + B2 phi2 with
    # phi1 = sin^2(w/2), phi0 = 1 - phi1, phi2 = 4 phi0 phi1 and B0 = (c0+c1+c2)^2 (DC),
    # B1 = (c0-c1+c2)^2 (Nyquist), B2 = -4 c0 c2. That is linear in B, so matching the squared
    # gain at the chosen points is a small linear solve, and the factorisation back to c is
    # closed-form. A first-order c has B2 = 0; a constant c has also B0 = B1.
    phi1 = np.sin(np.pi * match_hz / fs_hz) ** 2
    phi0 = 1.0 - phi1
    basis = {0: [phi0 + phi1], 1: [phi0, phi1], 2: [phi0, phi1, 4.0 * phi0 * phi1]}[free]
    solved = np.linalg.solve(np.stack(basis, axis=-1), target**2)
    b_dc, b_nyquist, b_cross = {0: (solved[0], solved[0], 0.0), 1: (*solved, 0.0), 2: tuple(solved)}[free]
    # At high sample rates an exact zero (e.g. at Nyquist) comes out as rounding noise of
    # either sign; only a clearly negative value means the targets cannot be met.
    noise = 1e-9 * (abs(b_dc) + abs(b_nyquist) + abs(b_cross))
    b_dc, b_nyquist = (0.0 if -noise < b < 0.0 else b for b in (b_dc, b_nyquist))
    mean_root = (np.sqrt(max(b_dc, 0.0)) + np.sqrt(max(b_nyquist, 0.0))) / 2.0
    discriminant = mean_root**2 + b_cross
    if min(b_dc, b_nyquist) < 0.0 or discriminant < -noise:
        raise ValueError(f"no minimum-phase section matches {section} at fs_hz={fs_hz}")
    c0 = (mean_root + np.sqrt(max(discriminant, 0.0))) / 2.0
    c = np.array([c0, (np.sqrt(b_dc) - np.sqrt(b_nyquist)) / 2.0, -b_cross / (4.0 * c0)])[: free + 1]

    b = np.convolve(b_mapped, c)
    return np.concatenate([b, np.zeros(3 - b.size), a, np.zeros(3 - a.size)])


def digital_sos(sections, fs_hz: float, f_top_hz: float) -> np.ndarray:
    """Second-order sections, one row per analog section, for ``scipy.signal.sosfilt``."""
    return np.array([digital_section(section, fs_hz, f_top_hz) for section in sections])


def gain_error(sections, fs_hz: float, band_hz: tuple[float, float]) -> float:
    """Largest relative gain error ``| |H_digital| / |H_analog| - 1 |`` over ``band_hz``."""
    f_hz = np.geomspace(band_hz[0], band_hz[1], _GRID_POINTS)
    _, digital = signal.sosfreqz(digital_sos(sections, fs_hz, band_hz[1]), worN=f_hz, fs=fs_hz)
    return float(np.max(np.abs(np.abs(digital) / np.abs(analog_response(sections, f_hz)) - 1.0)))


def lowest_rate_hz(sections, band_hz: tuple[float, float], max_error: float) -> float:
    """Lowest sample rate (Hz, to 0.01 %) at which :func:`gain_error` stays within ``max_error``.

    The error falls monotonically with the sample rate for every section product in this
    package (checked by the tests), so a bisection finds the boundary.
    """

    def accurate(fs_hz: float) -> bool:
        try:
            return gain_error(sections, fs_hz, band_hz) <= max_error
        except ValueError:
            return False

    low = 2.0 * band_hz[1] * (1.0 + 1e-6)
    high = 2.0 * low
    while not accurate(high):
        low, high = high, 2.0 * high
    while high - low > 1e-4 * high:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if accurate(middle) else (middle, high)
    return high
