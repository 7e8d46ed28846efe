"""ISO 2631-5:2018 lumbar-spine response to multiple shocks (z axis only) and its health risk.

Input: unweighted seat-pan z acceleration (m/s^2), gravity removed, positive upward (towards
compressing the spine). The chain is

1. :func:`spine_response`: the seat-to-spine transfer function
   ``H(w) = (1 + 2 z1 (jw/w1) + (jw/w1)^2) / prod_k (1 + 2 zk (jw/wk) + (jw/wk)^2)``
   (one zero pair, six pole pairs, w in rad/s; |H| = 1 at DC, peak about 1.59 near 4.7 Hz);
2. :func:`response_peaks`: the positive peaks, the maximum of each excursion above zero
   between consecutive zero crossings; negative excursions do not count;
3. :func:`dose_from_peaks`, :func:`dose_from_response`, :func:`acceleration_dose`:
   ``D_z = 1.07 (sum A_i^6)^(1/6)``;
4. :func:`daily_dose`: ``D_zd = D_z (t_d / t_m)^(1/6)``;
5. :func:`risk_factor`: the informative health assessment, factor R and injury probability.

Edge convention for the peaks: the record boundaries count as zero crossings. The response
starts from rest (zero initial state), and an excursion still open at the end of the record
counts with its maximum so far; so the dose of a record is the dose a running evaluation
(:class:`~hislo_env.iso2631.streaming.StreamingSpineDose`) shows at its last sample.

This is the 2018 edition. The withdrawn 2004 edition (a neural network for z, a 2.125 Hz
single-degree-of-freedom model for x and y, other stress and strength constants) gives
different numbers and is not implemented.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy import fft, signal

from ._checks import choice, positive_number, signal_array
from .digital import AnalogSection, analog_response, digital_sos, lowest_rate_hz

SPINE_ZERO = (34.0, 0.35)
"""(natural frequency rad/s, damping ratio) of the transfer function's zero pair."""
SPINE_POLES = ((31.0, 0.21), (230.0, 0.88), (260.0, 0.80), (320.0, 0.40), (380.0, 0.75), (420.0, 0.65))
"""(natural frequency rad/s, damping ratio) of its six pole pairs."""
DOSE_FACTOR = 1.07
RESPONSE_METHODS = ("fft", "sos")

SPINE_BAND_HZ = (0.5, 80.0)
"""Band in which the recursive (``"sos"``) response is held to 1 % of the analog gain; at
80 Hz the analog gain is already down to 0.6 % of its DC value."""
_MAX_GAIN_ERROR = 0.01
# The slowest pole pair (31 rad/s, damping 0.21) decays as exp(-6.5 t); zero padding of this
# length lets the impulse response fall by 1e12 before the FFT wraps it around.
_PADDING_S = math.log(1e12) / min(w * z for w, z in SPINE_POLES)


def _quadratic(omega_rad_s: float, damping: float) -> tuple[float, float, float]:
    """Coefficients of ``1 + 2 z s / w + (s / w)^2``, highest power first."""
    return (1.0 / omega_rad_s**2, 2.0 * damping / omega_rad_s, 1.0)


SPINE_SECTIONS = (AnalogSection(_quadratic(*SPINE_ZERO), _quadratic(*SPINE_POLES[0])),) + tuple(
    AnalogSection((1.0,), _quadratic(*pole)) for pole in SPINE_POLES[1:]
)
"""The transfer function as second-order sections: the zero pair over the 31 rad/s pole pair,
then the other five pole pairs."""


def spine_frequency_response(f_hz) -> np.ndarray:
    """Complex seat-to-spine gain (dimensionless) at the frequencies ``f_hz`` (Hz)."""
    return analog_response(SPINE_SECTIONS, np.asarray(f_hz, dtype=float))


@cache
def minimum_sos_fs_hz() -> float:
    """Lowest sample rate (Hz) at which :func:`spine_sos` stays within 1 % over the band (about 454 Hz)."""
    return lowest_rate_hz(SPINE_SECTIONS, SPINE_BAND_HZ, _MAX_GAIN_ERROR)


def spine_sos(fs_hz: float) -> np.ndarray:
    """Causal digital form of the transfer function, one matched biquad per section.

    Same design as the ISO 2631-1 weightings (:mod:`hislo_env.iso2631.digital`); it leads the
    analog response by 3.3-3.6 samples, which does not change any peak value.
    """
    fs = positive_number(fs_hz, "fs_hz")
    if fs < minimum_sos_fs_hz():
        raise ValueError(
            f"fs_hz={fs_hz!r} is too low for the recursive ISO 2631-5 filter: "
            f"below {minimum_sos_fs_hz():.0f} Hz its gain deviates by more than "
            f"{_MAX_GAIN_ERROR:.0%} somewhere in {SPINE_BAND_HZ[0]:g}-{SPINE_BAND_HZ[1]:g} Hz"
        )
    return digital_sos(SPINE_SECTIONS, fs, SPINE_BAND_HZ[1])


def spine_response(az, fs_hz: float, method: str = "fft") -> np.ndarray:
    """Lumbar-spine response acceleration A_z(t) (m/s^2) to seat z acceleration ``az`` (1-D, m/s^2).

    ``"fft"`` (the standard's method): multiply the spectrum of the zero-padded record by the
    exact ``H`` and transform back; the padding (about 4.2 s) exceeds the time in which the
    impulse response decays by 1e12, so the result is the causal response from rest. Needs
    ``fs_hz >= 160`` so that the band up to 80 Hz is represented.
    ``"sos"``: the causal recursive filter :func:`spine_sos`, what the streaming dose uses.
    """
    samples = signal_array(az, "az", ndims=(1,))
    fs = positive_number(fs_hz, "fs_hz")
    if choice(method, "method", RESPONSE_METHODS) == "sos":
        return signal.sosfilt(spine_sos(fs), samples)
    if fs < 2.0 * SPINE_BAND_HZ[1]:
        raise ValueError(
            f"fs_hz={fs_hz!r} is too low for ISO 2631-5: "
            f"the band up to {SPINE_BAND_HZ[1]:g} Hz needs at least {2 * SPINE_BAND_HZ[1]:g} Hz"
        )
    n = samples.size
    n_fft = fft.next_fast_len(n + math.ceil(_PADDING_S * fs), real=True)
    gain = spine_frequency_response(fft.rfftfreq(n_fft, d=1.0 / fs))
    return fft.irfft(fft.rfft(samples, n_fft) * gain, n_fft)[:n]


def positive_excursions(response) -> tuple[np.ndarray, bool, bool]:
    """Peaks of the runs of samples above zero, and whether the first and last run touch the ends.

    Returns ``(peaks, starts_positive, ends_positive)``; samples equal to zero separate runs.
    """
    x = np.asarray(response)
    positive = x > 0.0
    starts = np.flatnonzero(positive & ~np.concatenate(([False], positive[:-1])))
    if starts.size == 0:
        return np.empty(0), False, False
    # Between one run's start and the next, the non-positive samples are set to zero, so each
    # reduced maximum is the peak of its run.
    peaks = np.maximum.reduceat(np.where(positive, x, 0.0), starts)
    return peaks, bool(positive[0]), bool(positive[-1])


def response_peaks(response_mps2) -> np.ndarray:
    """Positive peaks A_z,i (m/s^2) of a spine response, record ends counting as crossings."""
    return positive_excursions(signal_array(response_mps2, "response_mps2", ndims=(1,)))[0]


def dose_from_sixth_powers(sum_of_sixth_powers: float) -> float:
    """Acceleration dose ``D_z = 1.07 (sum A_z,i^6)^(1/6)`` (m/s^2) from the sum of the peaks^6."""
    return DOSE_FACTOR * float(sum_of_sixth_powers) ** (1.0 / 6.0)


def dose_from_peaks(peaks_mps2) -> float:
    """Acceleration dose D_z (m/s^2) from the positive peaks A_z,i (m/s^2)."""
    return dose_from_sixth_powers(np.sum(np.asarray(peaks_mps2, dtype=float) ** 6))


def dose_from_response(response_mps2) -> float:
    """Acceleration dose D_z (m/s^2) from a spine response (see :func:`response_peaks`)."""
    return dose_from_peaks(response_peaks(response_mps2))


def acceleration_dose(az, fs_hz: float, method: str = "fft") -> float:
    """Acceleration dose D_z (m/s^2) of the seat z record ``az`` (see :func:`spine_response`)."""
    return dose_from_response(spine_response(az, fs_hz, method))


def daily_dose(dose_mps2: float, measured_s: float, daily_s: float) -> float:
    """Daily dose ``D_zd = D_z (daily_s / measured_s)^(1/6)`` (m/s^2)."""
    dose = float(dose_mps2)
    if not dose >= 0.0 or not math.isfinite(dose):
        raise ValueError(f"dose_mps2 must be a finite non-negative number, got {dose_mps2!r}")
    return dose * (positive_number(daily_s, "daily_s") / positive_number(measured_s, "measured_s")) ** (
        1.0 / 6.0
    )


@dataclass(frozen=True)
class _Population:
    stress_per_dose_mpa_per_mps2: float  # m_z
    strength_loss_mpa_per_year: float  # S_age
    weibull_scale: float  # alpha
    weibull_shape: float  # beta


_POPULATIONS = {
    "male": _Population(0.029, 0.052, 1.613, 2.799),  # 82 kg reference
    "female": _Population(0.025, 0.039, 0.959, 3.709),  # 64 kg reference
}
_STRENGTH_AT_BIRTH_MPA = 6.75
_G_MPS2 = 9.81


@dataclass(frozen=True)
class SpineRisk:
    """ISO 2631-5:2018 informative health assessment.

    Attributes: ``r_factor`` R (dimensionless); ``injury_probability`` P in [0, 1];
    ``daily_stress_mpa`` S_d; ``static_stress_mpa`` S_stat; and the inputs.
    """

    r_factor: float
    injury_probability: float
    daily_stress_mpa: float
    static_stress_mpa: float
    daily_dose_mps2: float
    age_start_years: float
    years: int
    days_per_year: float
    sex: str


def risk_factor(
    daily_dose_mps2: float, age_start_years: float, years: int, days_per_year: float, sex: str = "male"
) -> SpineRisk:
    """Risk factor R and injury probability after ``years`` of ``days_per_year`` exposed days.

    ``S_d = m_z D_zd``, ``S_stat = m_z 9.81``, ultimate strength in year i
    ``S_u,i = 6.75 - S_age (b + i)`` MPa with b = ``age_start_years``, and
    ``R = (sum_i (S_d N^(1/6) / (S_u,i - S_stat))^6)^(1/6)`` with N = ``days_per_year``;
    ``P = 1 - exp(-(R / alpha)^beta)``. The year counter runs i = 0 .. years-1: the first
    exposed year is evaluated at the starting age (the standard's printed examples suggest this).
    """
    dose = float(daily_dose_mps2)
    if not dose >= 0.0 or not math.isfinite(dose):
        raise ValueError(f"daily_dose_mps2 must be a finite non-negative number, got {daily_dose_mps2!r}")
    age = float(age_start_years)
    if not age >= 0.0 or not math.isfinite(age):
        raise ValueError(f"age_start_years must be a finite non-negative number, got {age_start_years!r}")
    if isinstance(years, bool) or not isinstance(years, (int, np.integer)) or years < 1:
        raise ValueError(f"years must be a whole number >= 1, got {years!r}")
    days = positive_number(days_per_year, "days_per_year")
    if days > 366.0:
        raise ValueError(f"days_per_year must be at most 366, got {days_per_year!r}")
    population = _POPULATIONS[choice(sex, "sex", tuple(_POPULATIONS))]

    daily_stress = population.stress_per_dose_mpa_per_mps2 * dose
    static_stress = population.stress_per_dose_mpa_per_mps2 * _G_MPS2
    ages = age + np.arange(int(years))
    margin = _STRENGTH_AT_BIRTH_MPA - population.strength_loss_mpa_per_year * ages - static_stress
    if np.any(margin <= 0.0):
        raise ValueError(
            f"age_start_years={age_start_years!r} with years={years!r} reaches an age at which the model's "
            "ultimate strength no longer exceeds the static stress"
        )
    r = float(np.sum((daily_stress * days ** (1.0 / 6.0) / margin) ** 6) ** (1.0 / 6.0))
    probability = -math.expm1(-((r / population.weibull_scale) ** population.weibull_shape))
    return SpineRisk(r, probability, daily_stress, static_stress, dose, age, int(years), days, sex)
