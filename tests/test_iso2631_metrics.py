"""r.m.s., VDV, running r.m.s., MTVV and crest factor against closed-form results."""

import numpy as np
import pytest

from hislo_env.iso2631 import (
    crest_factor,
    frequency_response,
    mtvv,
    rms,
    running_rms,
    total_value,
    vdv,
    weight,
)

FS_HZ = 1000.0


def sine(amplitude, f_hz, duration_s, fs_hz=FS_HZ):
    return amplitude * np.sin(2 * np.pi * f_hz * np.arange(round(duration_s * fs_hz)) / fs_hz)


def test_rms_and_vdv_of_a_sine_over_whole_periods():
    # mean(sin^2) = 1/2 and mean(sin^4) = 3/8 hold exactly for a sampled sine over whole periods.
    aw = sine(2.0, 5.0, 10.0)
    assert rms(aw) == pytest.approx(2.0 / np.sqrt(2), rel=1e-12)
    assert vdv(aw, FS_HZ) == pytest.approx(2.0 * (3 * 10.0 / 8) ** 0.25, rel=1e-12)


def test_vdv_of_a_weighted_steady_sine():
    # VDV = |H| A (3T/8)^(1/4) for the steady part; the first 10 s hold the 0.4 Hz high-pass
    # start-up (decaying as exp(-1.78 t), below 2e-8 after 10 s) and are discarded.
    amplitude, f_hz, settle_s, steady_s = 1.5, 4.0, 10.0, 60.0
    aw = weight(sine(amplitude, f_hz, settle_s + steady_s), FS_HZ, "Wk")[int(settle_s * FS_HZ) :]
    expected = abs(frequency_response("Wk", f_hz)) * amplitude * (3 * steady_s / 8) ** 0.25
    assert vdv(aw, FS_HZ) == pytest.approx(expected, rel=1e-3)
    assert rms(aw) == pytest.approx(abs(frequency_response("Wk", f_hz)) * amplitude / np.sqrt(2), rel=1e-3)


def test_vdv_of_periods_combines_as_fourth_root_of_sum():
    rng = np.random.default_rng(0)
    first, second = rng.standard_normal(3000), 2 * rng.standard_normal(5000)
    combined = (vdv(first, FS_HZ) ** 4 + vdv(second, FS_HZ) ** 4) ** 0.25
    assert vdv(np.concatenate([first, second]), FS_HZ) == pytest.approx(combined, rel=1e-12)


def test_linear_mtvv_of_a_steady_signal_equals_its_rms():
    # A 1 s window holds exactly 5 periods of 5 Hz, so every full window has the record's r.m.s.
    aw = sine(1.0, 5.0, 20.0)
    assert mtvv(aw, FS_HZ, 1.0, "linear") == pytest.approx(rms(aw), rel=1e-12)


def test_exponential_mtvv_of_a_steady_sine_carries_the_predicted_ripple():
    # aw^2 = a_w^2 (1 - cos 2wt); the averager passes the 2f ripple with gain 1/sqrt(1 + (4 pi f tau)^2).
    f_hz, tau_s = 5.0, 1.0
    aw = sine(1.0, f_hz, 30.0)
    ripple = 1 / np.sqrt(1 + (4 * np.pi * f_hz * tau_s) ** 2)
    ratio = mtvv(aw, FS_HZ, tau_s, "exponential") / rms(aw)
    assert ratio == pytest.approx(np.sqrt(1 + ripple), rel=2e-4)
    assert ratio > 1.005


def test_linear_running_rms_rises_over_the_first_window_and_drops_to_zero_tau_after_a_burst():
    fs_hz, tau_s = 500.0, 1.0
    window = int(tau_s * fs_hz)
    aw = np.zeros(5 * window)
    aw[: 2 * window] = 3.0  # burst from t = 0 to 2 s
    r = running_rms(aw, fs_hz, tau_s, "linear")
    # Zeros before the record: a constant c gives c sqrt((i + 1) / N) during the first window.
    np.testing.assert_allclose(r[:window], 3.0 * np.sqrt(np.arange(1, window + 1) / window), rtol=1e-12)
    np.testing.assert_allclose(r[window : 2 * window], 3.0, rtol=1e-12)
    assert r[3 * window - 2] > 0.0
    assert np.all(r[3 * window - 1 :] == 0.0)  # the window ending at 3 s - 1 sample holds no burst


def test_exponential_running_rms_decays_as_exp_minus_t_over_two_tau():
    fs_hz, tau_s = 500.0, 0.5
    aw = np.zeros(3000)
    aw[:1000] = 2.0
    r = running_rms(aw, fs_hz, tau_s, "exponential")
    t_after_s = np.arange(1, 2001) / fs_hz
    np.testing.assert_allclose(r[1000:] / r[999], np.exp(-t_after_s / (2 * tau_s)), rtol=1e-9)
    assert np.all(np.diff(r[:1000]) > 0)


def test_running_rms_works_along_an_axis():
    rng = np.random.default_rng(1)
    aw = rng.standard_normal((2, 1200))
    for method in ("linear", "exponential"):
        rows = running_rms(aw, 600.0, 0.5, method)
        np.testing.assert_allclose(rows[1], running_rms(aw[1], 600.0, 0.5, method), rtol=1e-12)
        np.testing.assert_allclose(running_rms(aw.T, 600.0, 0.5, method, axis=0), rows.T, rtol=1e-12)


def test_linear_running_rms_matches_a_direct_window_sum():
    rng = np.random.default_rng(2)
    aw = rng.standard_normal(2345)
    window = 100
    padded = np.concatenate([np.zeros(window - 1), aw**2])
    direct = np.sqrt(np.convolve(padded, np.ones(window), "valid") / window)
    np.testing.assert_allclose(running_rms(aw, 1000.0, 0.1, "linear"), direct, rtol=1e-10)


def test_crest_factor():
    assert crest_factor(sine(3.0, 5.0, 2.0)) == pytest.approx(np.sqrt(2), rel=1e-6)
    spike = np.zeros(100)
    spike[10] = 1.0
    assert crest_factor(spike) == pytest.approx(10.0)
    assert np.isnan(crest_factor(np.zeros(10)))


def test_total_value():
    assert total_value([1.0, 2.0, 2.0], [1.0, 1.0, 1.0]) == pytest.approx(3.0)
    assert total_value([1.0, 0.0, 0.0], [1.4, 1.4, 1.0]) == pytest.approx(1.4)
    assert total_value([1.0, 1.0, 0.0], [1.0, 1.0, 1.0], exponent=4.0) == pytest.approx(2**0.25)
    with pytest.raises(ValueError, match="k_factors"):
        total_value([1.0, 2.0], [1.0, 1.0, 1.0])


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: rms([1.0, np.nan]), "aw contains nan"),
        (lambda: vdv([1.0, 2.0], 0.0), "fs_hz"),
        (lambda: running_rms([1.0, 2.0], 100.0, tau_s=-1.0), "tau_s"),
        (lambda: running_rms([1.0, 2.0], 100.0, tau_s=0.001), "tau_s"),
        (lambda: mtvv([1.0, 2.0], 100.0, method="peak"), "method must be one of"),
        (lambda: crest_factor(np.zeros((2, 2, 2))), "1-D or 2-D"),
    ],
)
def test_bad_input_is_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call()
