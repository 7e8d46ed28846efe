"""Synthetic seat records for checking the measures: what the accuracy bench
(bench/iso2631_accuracy.py) and the tests feed the ISO 2631 functions."""

from __future__ import annotations

import numpy as np


def shock_record(
    rng: np.random.Generator, fs_hz: float, duration_s: float = 30.0, n_shocks: int = 20
) -> np.ndarray:
    """Vertical seat acceleration (m/s^2) sampled at ``fs_hz`` for ``duration_s``: white
    noise of 0.3 m/s^2 r.m.s. plus ``n_shocks`` half-sine shocks of random sign, height
    (-10 to 15 m/s^2) and duration (20-150 ms), the kind of record ISO 2631-5 is for."""
    t_s = np.arange(int(duration_s * fs_hz)) / fs_hz
    az = 0.3 * rng.standard_normal(t_s.size)
    for _ in range(n_shocks):
        start_s, length_s, height = (
            rng.uniform(1, duration_s - 2),
            rng.uniform(0.02, 0.15),
            rng.uniform(-10, 15),
        )
        inside = (t_s >= start_s) & (t_s < start_s + length_s)
        az[inside] += height * np.sin(np.pi * (t_s[inside] - start_s) / length_s)
    return az
