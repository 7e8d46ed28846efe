"""ISO 2631-5:2018: transfer function, positive peaks, dose, daily dose and risk factor."""

import math

import numpy as np
import pytest

from hislo_env.iso2631 import (
    acceleration_dose,
    daily_dose,
    dose_from_peaks,
    dose_from_response,
    response_peaks,
    risk_factor,
    spine_frequency_response,
    spine_response,
)
from hislo_env.iso2631.signals import shock_record
from hislo_env.iso2631.spine import minimum_sos_fs_hz


def test_transfer_function_shape():
    assert spine_frequency_response(0.0) == 1.0
    f_hz = np.linspace(0.01, 100, 100001)
    gain = np.abs(spine_frequency_response(f_hz))
    assert 4.4 < f_hz[np.argmax(gain)] < 5.0  # resonance of the 31 rad/s pole pair, damping 0.21
    assert 1.5 < gain.max() < 1.7
    # Two zeros against twelve poles: the gain falls as f^-10 far above the poles.
    assert abs(spine_frequency_response(4000.0) / spine_frequency_response(2000.0)) == pytest.approx(
        2**-10, rel=1e-3
    )


def test_peaks_are_maxima_of_positive_excursions_only():
    response = np.array([0.0, 1.0, 2.0, 1.0, -0.5, -3.0, -1.0, 0.5, 0.2, -1.0, 4.0, 3.0, 0.0, -2.0])
    np.testing.assert_array_equal(response_peaks(response), [2.0, 0.5, 4.0])
    # A sample equal to zero ends an excursion; the record ends count as crossings.
    np.testing.assert_array_equal(response_peaks([1.0, 0.0, 1.0]), [1.0, 1.0])
    np.testing.assert_array_equal(response_peaks([3.0, -1.0, 2.0, 5.0]), [3.0, 5.0])
    assert response_peaks(-np.abs(np.arange(10.0))).size == 0


def test_dose_of_a_given_response():
    periods = 12
    response = np.sin(2 * np.pi * np.arange(periods * 100) / 100)
    # One unit peak per period; the negative half-waves do not count.
    assert dose_from_response(response) == pytest.approx(1.07 * periods ** (1 / 6), rel=1e-12)
    assert dose_from_response(-response) == pytest.approx(1.07 * periods ** (1 / 6), rel=1e-12)
    assert dose_from_response(np.minimum(response, 0.0)) == 0.0
    assert dose_from_peaks([2.0]) == pytest.approx(2.14)
    assert dose_from_peaks([1.0, 2.0]) == pytest.approx(1.07 * 65 ** (1 / 6))


def test_dose_of_a_slow_sine_through_the_full_chain():
    # Far below the 4.7 Hz resonance the response is the input times |H(f)|, one peak per period.
    fs_hz, f_hz, periods, amplitude = 500.0, 0.25, 40, 2.0
    az = amplitude * np.sin(2 * np.pi * f_hz * np.arange(int(periods / f_hz * fs_hz)) / fs_hz)
    expected = 1.07 * amplitude * abs(spine_frequency_response(f_hz)) * periods ** (1 / 6)
    for method in ("fft", "sos"):
        assert acceleration_dose(az, fs_hz, method) == pytest.approx(expected, rel=1e-4)


def test_fft_response_is_causal_and_unaffected_by_later_samples():
    # Without enough zero padding the FFT would wrap the end of the record onto its start.
    rng = np.random.default_rng(7)
    az = shock_record(rng, 1000.0, duration_s=10.0)
    full = spine_response(az, 1000.0)
    np.testing.assert_allclose(spine_response(az[:4000], 1000.0), full[:4000], atol=1e-9 * np.abs(full).max())


@pytest.mark.parametrize("fs_hz", (500.0, 1000.0, 2000.0))
def test_recursive_and_fft_doses_agree_on_shock_records(fs_hz):
    rng = np.random.default_rng(int(fs_hz))
    for _ in range(3):
        az = shock_record(rng, fs_hz)
        fft_dose = acceleration_dose(az, fs_hz, "fft")
        assert acceleration_dose(az, fs_hz, "sos") == pytest.approx(fft_dose, rel=2e-3)


def test_sample_rate_limits():
    with pytest.raises(ValueError, match="fs_hz"):
        spine_response(np.zeros(100), 150.0)
    spine_response(np.zeros(100), 160.0)
    with pytest.raises(ValueError, match="fs_hz"):
        spine_response(np.zeros(100), 0.95 * minimum_sos_fs_hz(), method="sos")
    spine_response(np.zeros(100), 1.01 * minimum_sos_fs_hz(), method="sos")
    with pytest.raises(ValueError, match="method must be one of"):
        spine_response(np.zeros(100), 1000.0, method="nn")
    with pytest.raises(ValueError, match="az contains nan"):
        acceleration_dose(np.array([0.0, np.nan]), 1000.0)


def test_daily_dose_scales_with_the_sixth_root_of_time():
    assert daily_dose(3.0, 60.0, 60.0 * 64) == pytest.approx(6.0)
    with pytest.raises(ValueError, match="measured_s"):
        daily_dose(3.0, 0.0, 10.0)


def test_risk_factor_first_year_by_hand():
    # i = 0 for the first year: strength at the starting age.
    risk = risk_factor(10.0, 25.0, 1, 240.0, "male")
    stress = 0.029 * 10.0
    expected = stress * 240 ** (1 / 6) / (6.75 - 0.052 * 25 - 0.029 * 9.81)
    assert risk.r_factor == pytest.approx(expected, rel=1e-12)
    assert risk.injury_probability == pytest.approx(1 - math.exp(-((expected / 1.613) ** 2.799)), rel=1e-12)


def test_risk_factor_is_proportional_to_dose_and_grows_with_years():
    doses = [2.0, 5.0, 10.0, 20.0]
    risks = [risk_factor(d, 20.0, 30, 225.0) for d in doses]
    for dose, risk in zip(doses, risks, strict=True):
        assert risk.r_factor == pytest.approx(risks[0].r_factor * dose / doses[0], rel=1e-12)
    assert np.all(np.diff([r.injury_probability for r in risks]) > 0)
    by_years = [risk_factor(8.0, 20.0, years, 225.0, "female") for years in (1, 5, 10, 20, 40)]
    assert np.all(np.diff([r.r_factor for r in by_years]) > 0)
    assert np.all(np.diff([r.injury_probability for r in by_years]) > 0)
    assert all(0.0 <= r.injury_probability <= 1.0 for r in by_years)
    assert risk_factor(8.0, 20.0, 10, 225.0, "male").r_factor != by_years[2].r_factor


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((8.0, 20.0, 0, 225.0), "years"),
        ((8.0, 20.0, 2.5, 225.0), "years"),
        ((8.0, 20.0, 10, 400.0), "days_per_year"),
        ((-1.0, 20.0, 10, 225.0), "daily_dose_mps2"),
        ((8.0, 110.0, 30, 225.0), "age_start_years"),
        ((8.0, 20.0, 10, 225.0, "other"), "sex must be one of"),
    ],
)
def test_risk_factor_refuses_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        risk_factor(*args)
