"""Reference behaviour of the seated human body, for validating operator models on their own.

What this project could obtain, and how sure it is (data to compare against, never inputs):

- **ISO 5982:2001, Annex C, mean seat-to-head transmissibility** in z (the "target" curve the
  standard fits with a rational function, ``H(s) = K prod(s^2 + A_i s + B_i) /
  prod(s^2 + C_j s + D_j)`` with ``s = j f``, f in Hz). Conditions: adults 49-93 kg (56-90 kg
  for the transmissibility), erect, no backrest, feet supported and vibrated, 0.5-20 Hz,
  1-5 m/s^2 r.m.s. The coefficients are taken from a public transcription of the standard's
  Table C.1 that states it reproduces the standard's tabulated means (1.45 at 4 Hz, 1.47 at
  5 Hz); the standard itself could not be read here. Secondary source: treat as such.
- **ISO 5982:2019 ranges** (upper and lower idealised values of apparent mass in x, y, z and of
  the seat-to-head transmissibility): NOT available to this project (the standard is
  copyrighted; stored copies expose only its contents). The validation therefore cannot test
  "inside the standard's range"; it tests the properties below and says so.
- **Seated apparent mass in z**: principal resonance at 4-6 Hz with a peak of about 1.5 times
  the static mass (Fairley & Griffin 1989, as summarised in docs/hislo-facts.md
  section 6; ISO 5982 is built on such data).
"""

from __future__ import annotations

import numpy as np

ISO5982_2001_STHT_Z = {
    "K": 275.0,
    "A": (13.16, 4.24, 3.62),
    "B": (149.65, 38.0, 9.83),
    "C": (28.21, 10.69, 3.67, 3.78),
    "D": (324.0, 121.0, 30.25, 12.96),
}
ISO5982_BAND_Z_HZ = (0.5, 20.0)
APPARENT_MASS_RESONANCE_Z_HZ = (4.0, 6.0)
APPARENT_MASS_PEAK_RATIO_Z = 1.5  # peak / static, Fairley & Griffin (1989)


def iso5982_mean_stht_z(f_hz) -> np.ndarray:
    """ISO 5982:2001 Annex C mean seat-to-head transmissibility in z (complex), NaN outside
    0.5-20 Hz where the standard defines none."""
    f = np.asarray(f_hz, dtype=float)
    s = 1j * f
    c = ISO5982_2001_STHT_Z
    num = np.ones_like(s)
    for a, b in zip(c["A"], c["B"], strict=True):
        num = num * (s**2 + a * s + b)
    den = np.ones_like(s)
    for a, d in zip(c["C"], c["D"], strict=True):
        den = den * (s**2 + a * s + d)
    inside = (f >= ISO5982_BAND_Z_HZ[0]) & (f <= ISO5982_BAND_Z_HZ[1])
    return np.where(inside, c["K"] * num / den, np.nan)
