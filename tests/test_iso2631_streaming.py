"""Streaming evaluation equals the offline functions for any chunking."""

import numpy as np
import pytest

from hislo_env.iso2631 import (
    StreamingSpineDose,
    StreamingWeighting,
    acceleration_dose,
    response_peaks,
    rms,
    spine_response,
    total_value,
    vdv,
    weight,
)

RTOL = 1e-12


def random_chunks(rng, n, largest):
    """Chunk boundaries of random sizes 1..largest covering n samples."""
    sizes = rng.integers(1, largest + 1, size=n)
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    bounds = bounds[bounds < n]
    return list(zip(bounds, np.append(bounds[1:], n), strict=True))


def feed(stream, samples, chunks):
    return np.concatenate([stream.process(samples[start:stop]) for start, stop in chunks])


def offline(acc, fs_hz, weightings):
    weighted = np.column_stack([weight(acc[:, i], fs_hz, name) for i, name in enumerate(weightings)])
    return weighted, rms(weighted.T), vdv(weighted.T, fs_hz)


@pytest.mark.parametrize(
    ("weightings", "largest"),
    [
        (("Wd", "Wd", "Wk"), 1),
        (("Wd", "Wd", "Wk"), 7),
        (("Wd", "Wd", "Wk"), 60),
        (("Wk", "Wd", "Wk", "Wc"), 25),
    ],
)
def test_chunked_weighting_equals_offline(weightings, largest):
    rng = np.random.default_rng(largest)
    fs_hz = 1000.0
    acc = rng.standard_normal((3000, len(weightings))) * [1.0, 0.5, 2.0, 1.5][: len(weightings)]
    k_factors = tuple(rng.uniform(0.5, 1.5, len(weightings)))
    stream = StreamingWeighting(fs_hz, weightings, k_factors)
    weighted = feed(stream, acc, random_chunks(rng, acc.shape[0], largest))
    expected, a_w, dose = offline(acc, fs_hz, weightings)
    np.testing.assert_allclose(weighted, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())
    np.testing.assert_allclose(stream.aw, a_w, rtol=RTOL)
    np.testing.assert_allclose(stream.vdv, dose, rtol=RTOL)
    np.testing.assert_allclose(stream.energy, a_w**2 * acc.shape[0] / fs_hz, rtol=RTOL)
    np.testing.assert_allclose(stream.fourth_power_integral, dose**4, rtol=RTOL)
    assert stream.aw_total == pytest.approx(total_value(a_w, k_factors), rel=RTOL)
    assert stream.vdv_total == pytest.approx(total_value(dose, k_factors, exponent=4.0), rel=RTOL)
    assert stream.n_samples == acc.shape[0]
    assert stream.duration_s == pytest.approx(3.0)


def test_values_are_available_at_any_time_and_reset_restarts():
    rng = np.random.default_rng(11)
    fs_hz = 500.0
    acc = rng.standard_normal((1500, 3))
    stream = StreamingWeighting(fs_hz)
    assert np.all(stream.aw == 0.0)
    stream.process(acc[:700])
    expected, a_w, _ = offline(acc[:700], fs_hz, ("Wd", "Wd", "Wk"))
    np.testing.assert_allclose(stream.aw, a_w, rtol=RTOL)
    stream.reset()
    assert stream.n_samples == 0 and np.all(stream.energy == 0.0)
    again = feed(stream, acc[:700], random_chunks(rng, 700, 30))
    np.testing.assert_allclose(again, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())
    assert stream.process(np.empty((0, 3))).shape == (0, 3)


def test_long_single_sample_feed_keeps_sums_exact():
    # 20 000 one-sample chunks, the worst case for accumulated rounding in the running sums.
    rng = np.random.default_rng(12)
    fs_hz = 1000.0
    acc = rng.standard_normal((20000, 3))
    stream = StreamingWeighting(fs_hz)
    for row in acc:
        stream.process(row[None, :])
    _, a_w, dose = offline(acc, fs_hz, ("Wd", "Wd", "Wk"))
    np.testing.assert_allclose(stream.aw, a_w, rtol=RTOL)
    np.testing.assert_allclose(stream.vdv, dose, rtol=RTOL)


@pytest.mark.parametrize(
    ("chunk", "message"),
    [
        (np.zeros((5, 2)), r"shape \(n_samples, 3\)"),
        (np.zeros(3), r"shape \(n_samples, 3\)"),
        (np.full((2, 3), np.nan), "NaN"),
    ],
)
def test_bad_chunks_are_refused(chunk, message):
    with pytest.raises(ValueError, match=message):
        StreamingWeighting(1000.0).process(chunk)


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match="fs_hz"):
        StreamingWeighting(200.0)
    with pytest.raises(ValueError, match="k_factors"):
        StreamingWeighting(1000.0, ("Wd", "Wk"), (1.4, 1.4, 1.0))
    with pytest.raises(ValueError, match="weighting must be one of"):
        StreamingWeighting(1000.0, ("Wd", "Wq"), (1.0, 1.0))


def shock_record(rng, fs_hz, n):
    az = 0.5 * rng.standard_normal(n)
    for start in rng.integers(0, n - 200, size=15):
        length = int(rng.integers(20, 150))
        az[start : start + length] += rng.uniform(-8, 12) * np.sin(np.pi * np.arange(length) / length)
    return az


@pytest.mark.parametrize("largest", (1, 13, 80))
def test_streaming_spine_dose_equals_the_offline_recursive_dose(largest):
    rng = np.random.default_rng(100 + largest)
    fs_hz = 1000.0
    az = shock_record(rng, fs_hz, 6000)
    stream = StreamingSpineDose(fs_hz)
    response = feed(stream, az, random_chunks(rng, az.size, largest))
    expected = spine_response(az, fs_hz, method="sos")
    np.testing.assert_allclose(response, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())
    assert stream.dose_mps2 == pytest.approx(acceleration_dose(az, fs_hz, method="sos"), rel=RTOL)
    assert stream.n_peaks == response_peaks(expected).size
    # The recursive filter and the standard's FFT method differ by the filter's small gain error.
    assert stream.dose_mps2 == pytest.approx(acceleration_dose(az, fs_hz, method="fft"), rel=2e-3)


def test_streaming_spine_dose_at_any_time_and_reset():
    rng = np.random.default_rng(5)
    fs_hz = 500.0
    az = shock_record(rng, fs_hz, 3000)
    stream = StreamingSpineDose(fs_hz)
    for stop in (1, 999, 1000, 2000, 3000):
        stream.reset()
        feed(stream, az[:stop], random_chunks(rng, stop, 20))
        assert stream.dose_mps2 == pytest.approx(acceleration_dose(az[:stop], fs_hz, method="sos"), rel=RTOL)
    stream.reset()
    assert stream.dose_mps2 == 0.0 and stream.n_peaks == 0
    with pytest.raises(ValueError, match=r"shape \(n_samples,\)"):
        stream.process(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="fs_hz"):
        StreamingSpineDose(300.0)


def test_compiled_sosfilt_gives_scipys_floats():
    """`_kernels.sosfilt` against ``scipy.signal.sosfilt`` bit for bit: the weightings' and
    the spine model's sections, chunks of 1 to 300 samples, 1 to 3 signals, any state."""
    from scipy import signal

    from hislo_env.iso2631 import _kernels
    from hislo_env.iso2631.spine import spine_sos
    from hislo_env.iso2631.weighting import weighting_sos

    if _kernels.sosfilt is None:
        pytest.skip("numba is not installed: scipy's sosfilt is the one used")
    rng = np.random.default_rng(11)
    for sos in (weighting_sos("Wd", 500.0), weighting_sos("Wk", 500.0), spine_sos(500.0)):
        for _ in range(60):
            n, m = int(rng.integers(1, 300)), int(rng.integers(1, 4))
            x = rng.normal(size=(n, m)) * 10.0 ** rng.uniform(-3, 3)
            zi = rng.normal(size=(sos.shape[0], 2, m))
            y, zf = signal.sosfilt(sos, x, axis=0, zi=zi)
            x_out, z_out = x.copy(), zi.copy()
            _kernels.sosfilt(sos, x_out, z_out)
            assert np.array_equal(x_out, y) and np.array_equal(z_out, zf)


def test_streaming_with_the_compiled_filter_is_streaming_with_scipys(monkeypatch):
    """The streams' every output and sum bit for bit with and without `_kernels.sosfilt`,
    over random chunkings (the state carried in place between chunks)."""
    from hislo_env.iso2631 import _kernels

    if _kernels.sosfilt is None:
        pytest.skip("numba is not installed: scipy's sosfilt is the one used")
    rng = np.random.default_rng(12)
    fs = 500.0
    acc = rng.normal(size=(3000, 3)) * np.array([0.3, 0.2, 1.0])
    chunks = random_chunks(rng, len(acc), 80)

    def run():
        w, s = StreamingWeighting(fs), StreamingSpineDose(fs)
        out = [(w.process(acc[a:b]), s.process(acc[a:b, 2])) for a, b in chunks]
        return out, (w.aw, w.vdv, w.energy, s.dose_mps2, s.n_peaks)

    compiled = run()
    monkeypatch.setattr(_kernels, "sosfilt", None)
    reference = run()
    for (wc, sc), (wr, sr) in zip(compiled[0], reference[0], strict=True):
        assert np.array_equal(wc, wr) and np.array_equal(sc, sr)
    for c, r in zip(compiled[1], reference[1], strict=True):
        assert np.array_equal(c, r)
