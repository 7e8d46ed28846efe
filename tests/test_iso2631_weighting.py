"""ISO 2631-1 weightings: analog formulas, digital gains of steady sines, sample-rate refusal."""

import numpy as np
import pytest

from hislo_env.iso2631 import WEIGHTINGS, frequency_response, minimum_fs_hz, weight, weighting_sos
from hislo_env.iso2631.digital import gain_error
from hislo_env.iso2631.weighting import weighting_sections

ISO_BAND_WEIGHTINGS = ("Wk", "Wd", "Wc", "We", "Wj")


def textbook_weighting(name, f_hz):
    """The four stages written the way ISO 2631-1 Annex A writes them (not the code's polynomials)."""
    p = WEIGHTINGS[name]
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    w = {k: 2 * np.pi * getattr(p, f"f{k}_hz") for k in range(1, 7)}
    q = 1 / np.sqrt(2)
    h = 1 / (1 + w[1] / (q * s) + (w[1] / s) ** 2)
    h *= 1 / (1 + s / (q * w[2]) + (s / w[2]) ** 2)
    if np.isfinite(w[4]):
        h *= (1 + s / w[3]) / (1 + s / (p.q4 * w[4]) + (s / w[4]) ** 2)
    if np.isfinite(w[6]):
        h *= (
            (1 + s / (p.q5 * w[5]) + (s / w[5]) ** 2)
            / (1 + s / (p.q6 * w[6]) + (s / w[6]) ** 2)
            * (w[5] / w[6]) ** 2
        )
    return h


@pytest.mark.parametrize("name", tuple(WEIGHTINGS))
def test_frequency_response_matches_the_annex_a_form(name):
    f_hz = np.geomspace(0.01, 1000, 300)
    np.testing.assert_allclose(frequency_response(name, f_hz), textbook_weighting(name, f_hz), rtol=1e-12)


def test_wd_shape_follows_from_its_stages():
    # Near 1 Hz every stage of Wd is close to 1; above f4 = 2 Hz the transition stage falls as
    # w4/w (6 dB per octave) until the 100 Hz low-pass adds its own slope.
    assert abs(frequency_response("Wd", 1.0)) == pytest.approx(1.0, abs=0.06)
    for f_hz in (8.0, 16.0):
        ratio = abs(frequency_response("Wd", 2 * f_hz)) / abs(frequency_response("Wd", f_hz))
        assert ratio == pytest.approx(0.5, rel=0.03)
    # At 10 Hz only the transition stage matters: |1 + 5j| / |1 - 25 + 5j/0.63|.
    assert abs(frequency_response("Wd", 10.0)) == pytest.approx(abs(1 + 5j) / abs(-24 + 5j / 0.63), rel=2e-3)


def test_wk_shape_follows_from_its_stages():
    plateau = np.abs(frequency_response("Wk", np.linspace(0.8, 1.6, 50)))
    # The upward step sits at (f5/f6)^2 below its corners: a plateau near -6 dB.
    assert np.all(np.abs(plateau / (2.37 / 3.35) ** 2 - 1) < 0.08)
    f_hz = np.linspace(0.5, 80, 20000)
    gain = np.abs(frequency_response("Wk", f_hz))
    assert 4.0 < f_hz[np.argmax(gain)] < 9.0
    assert 1.0 < gain.max() < 1.1
    # Asymptotes: f^2 below the 0.4 Hz high-pass, f^-3 (low-pass and transition) far above 100 Hz.
    assert abs(frequency_response("Wk", 0.002) / frequency_response("Wk", 0.001)) == pytest.approx(
        4.0, rel=1e-3
    )
    assert abs(frequency_response("Wk", 20000.0) / frequency_response("Wk", 10000.0)) == pytest.approx(
        1 / 8, rel=1e-2
    )


def steady_sine_gain(name, fs_hz, f_hz, settle_s, periods=4):
    """Amplitude gain of the digital weighting for unit sines, fitted after a settling time."""
    f_hz = np.asarray(f_hz)[:, None]
    n_fit = np.round(periods * fs_hz / f_hz.min()).astype(int)
    t_s = np.arange(int(settle_s * fs_hz) + n_fit) / fs_hz
    out = weight(np.sin(2 * np.pi * f_hz * t_s), fs_hz, name, axis=-1)[:, -n_fit:]
    t_fit = t_s[-n_fit:]
    gains = []
    for row, f in zip(out, f_hz[:, 0], strict=True):
        basis = np.column_stack([np.sin(2 * np.pi * f * t_fit), np.cos(2 * np.pi * f * t_fit)])
        coefficients = np.linalg.lstsq(basis, row, rcond=None)[0]
        gains.append(np.hypot(*coefficients))
    return np.array(gains)


@pytest.mark.parametrize("fs_hz", (500.0, 1000.0, 2000.0))
@pytest.mark.parametrize("name", tuple(WEIGHTINGS))
def test_steady_sine_gain_within_one_percent(name, fs_hz):
    low, high = WEIGHTINGS[name].band_hz
    f_hz = np.geomspace(low, high, 13)
    # Transients of the slowest stage (0.4 Hz, or 0.08 Hz for Wf) die out well within 12 periods.
    settle_s = 12 / WEIGHTINGS[name].f1_hz
    gains = steady_sine_gain(name, fs_hz, f_hz, settle_s)
    np.testing.assert_allclose(gains, np.abs(frequency_response(name, f_hz)), rtol=0.01)


@pytest.mark.parametrize("name", ("Wk", "Wd"))
def test_steady_sine_gain_at_a_high_sample_rate(name):
    # Poles crowd towards z = 1 as fs grows; the design must stay accurate there too.
    f_hz = np.geomspace(0.5, 80, 7)
    gains = steady_sine_gain(name, 20000.0, f_hz, settle_s=30.0)
    np.testing.assert_allclose(gains, np.abs(frequency_response(name, f_hz)), rtol=0.01)


@pytest.mark.parametrize("name", tuple(WEIGHTINGS))
def test_design_stays_accurate_up_to_a_megahertz(name):
    for fs_hz in (5e3, 5e4, 2e5, 1e6):
        assert gain_error(weighting_sections(name), fs_hz, WEIGHTINGS[name].band_hz) < 1e-3


@pytest.mark.parametrize("name", tuple(WEIGHTINGS))
def test_gain_error_falls_with_sample_rate(name):
    # The bisection in minimum_fs_hz relies on this.
    lowest = minimum_fs_hz(name)
    rates = np.linspace(lowest * 0.9, lowest * 10, 25)
    errors = [gain_error(weighting_sections(name), fs, WEIGHTINGS[name].band_hz) for fs in rates]
    assert np.all(np.diff(errors) < 0)


@pytest.mark.parametrize("name", tuple(WEIGHTINGS))
def test_refusal_threshold_is_where_the_gain_goes_wrong(name):
    lowest = minimum_fs_hz(name)
    band = WEIGHTINGS[name].band_hz
    assert gain_error(weighting_sections(name), lowest, band) <= 0.01
    assert gain_error(weighting_sections(name), 0.98 * lowest, band) > 0.01
    weight(np.ones(16), lowest * 1.001, name)
    with pytest.raises(ValueError, match="fs_hz"):
        weight(np.ones(16), 0.99 * lowest, name)


def test_thresholds_lie_below_the_required_500_hz():
    assert max(minimum_fs_hz(name) for name in ISO_BAND_WEIGHTINGS) < 500.0
    assert minimum_fs_hz("Wf") < 5.0


@pytest.mark.parametrize("name", tuple(WEIGHTINGS))
def test_one_section_per_stage_and_dc_blocked(name):
    sos = weighting_sos(name, 1000.0)
    assert sos.shape == (len(weighting_sections(name)), 6)
    assert sos[0, :3].sum() == 0.0  # the high-pass keeps its double zero at z = 1
    poles = np.concatenate([np.roots(section[3:]) for section in sos])
    assert np.all(np.abs(poles) < 1.0)
    fs_hz = 100.0 if name == "Wf" else 1000.0
    settled = weight(np.ones(int(30 / WEIGHTINGS[name].f1_hz * fs_hz)), fs_hz, name)
    assert abs(settled[-1]) < 1e-9


def test_two_dimensional_input_is_filtered_along_axis():
    rng = np.random.default_rng(3)
    acc = rng.standard_normal((3, 2000))
    rows = weight(acc, 1000.0, "Wk")
    np.testing.assert_array_equal(rows[1], weight(acc[1], 1000.0, "Wk"))
    np.testing.assert_array_equal(weight(acc.T, 1000.0, "Wk", axis=0), rows.T)


@pytest.mark.parametrize(
    ("acc", "fs_hz", "name", "message"),
    [
        (np.array([0.0, np.nan, 1.0]), 1000.0, "Wk", "acc contains nan at index 1"),
        (np.array([0.0, 1.0, np.inf]), 1000.0, "Wk", "acc contains inf at index 2"),
        (np.zeros((2, 2, 2)), 1000.0, "Wk", "1-D or 2-D"),
        (np.zeros(0), 1000.0, "Wk", "empty"),
        (["a", "b"], 1000.0, "Wk", "real numbers"),
        ([[1.0, 2.0], [3.0]], 1000.0, "Wk", "not a numeric array"),
        (np.zeros(8), -5.0, "Wk", "fs_hz"),
        (np.zeros(8), float("nan"), "Wk", "fs_hz"),
        (np.zeros(8), 1000.0, "Wx", "weighting must be one of"),
    ],
)
def test_bad_input_is_refused_with_a_clear_message(acc, fs_hz, name, message):
    with pytest.raises(ValueError, match=message):
        weight(acc, fs_hz, name)
