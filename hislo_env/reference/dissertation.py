"""Numbers printed in the founding dissertation, kept in one place for comparisons.

Source: "Mechanics of dump truck vibrations in high-impact shovel loading operations",
PhD dissertation, Missouri S&T, 2008 (tables and equations as numbered there). These
are data to compare against, never inputs of the project's models.
"""

from __future__ import annotations

import numpy as np

# Appendix A, eq. A.5: characteristic polynomial of A.3 as printed (highest power first).
A5_COEFFICIENTS = (
    1.7049713,
    2928.7522,
    -2.37234865e6,
    1.6169668e8,
    -3.7467623e9,
    3.9889147e10,
    -2.1268393e11,
    5.61871701e11,
    -6.7073249e11,
    2.7104164e11,
)

# Appendix A, eq. A.6: the nine natural frequencies reported (rad/s and Hz).
A6_OMEGA_RAD_S = (0.89608, 1.37140, 1.78896, 2.50771, 2.90139, 3.52073, 6.29975, 23.27224, 48.29122)
A6_FREQUENCIES_HZ = (0.14, 0.22, 0.28, 0.40, 0.46, 0.56, 1.00, 3.70, 7.69)

# Table A.1: the same 9-DOF model built in ADAMS; Table A.2: the 38-DOF ADAMS model.
TABLE_A1_ADAMS_9DOF_HZ = (0.14, 0.25, 0.31, 0.38, 0.47, 0.63, 1.09, 3.87, 7.92)
TABLE_A2_ADAMS_38DOF_HZ = (0.04, 0.11, 0.19, 0.26, 0.32, 0.41, 0.65, 2.90, 6.71)

# Appendix A, eq. A.3 (the dynamic matrix [A] with numbers), read row by row. The text
# extraction carries two extra zeros in the first row (11 entries); the pitch entry
# -0.541 is its ninth element, as the symbolic matrix A.1 shows.
A3_ROWS = (
    (18.4, -18.4, 0, 0, 0, 0, 0, 0, -0.541),
    (-39.5, 638, -354, -244, -0.505, 0, 0, 0, -150),
    (0, -556.81, 559.4, 0, 0, 0, -2.58, 0, 1480),
    (0, -766.88, 0, 772.05, 0, 0, 0, -5.169, -2489.32),
    (0, -9.918, 0, 0, 10.32, -0.409, 0, 0, -32.19),
    (0, 0, 0, 0, -9.86, 9.86, 0, 0, 0),
    (0, 0, -0.11181, 0, 0, 0, 3.11, 0, 0),
    (0, 0, 0, -0.22, 0, 0, 0, 6.22, 0),
    (0.234, -30.23, 190, -159.6, -0.322, 0, 0, 0, 1024),
)

# Table 6.6 (Kumar 1999, field): r.m.s. acceleration, m/s^2, (x, y, z) per pass.
KUMAR_RMS_MPS2 = {
    "cervical": ((0.35, 0.52, 0.84), (0.41, 0.50, 0.34), (0.23, 0.64, 0.62)),
    "lumbar": ((0.38, 0.41, 1.09), (0.48, 0.40, 0.79), (0.32, 0.82, 0.70)),
    "seat": ((1.47, 1.19, 3.49), (1.24, 1.29, 1.43), (1.47, 0.81, 1.55)),
}
# Section 6.2: Kumar analysed 5.6 s of signal for the first pass (up to 9.7 s for the third).
KUMAR_FIRST_PASS_WINDOW_S = 5.6
# Table 6.7: dominant seat frequencies, Hz, (x, y, z) per pass.
KUMAR_SEAT_FREQUENCY_HZ = ((2.6, 8.1, 8.1), (2.8, 2.8, 2.6), (2.6, 2.7, 2.6))

# Table 6.8 (ADAMS 38-DOF): r.m.s. acceleration, m/s^2, (x, y, z), first and second pass.
ADAMS_RMS_MPS2 = {
    "cervical": ((0.36, 0.53, 0.90), (0.23, 0.36, 0.39)),
    "lumbar": ((0.40, 0.42, 1.12), (0.23, 0.38, 0.56)),
    "seat": ((1.49, 1.08, 3.56), (0.71, 0.82, 1.32)),
}
# Section 7.1, Figures 7.19-7.24: first-pass vertical r.m.s., m/s^2.
ADAMS_FIRST_PASS_Z_RMS_MPS2 = {"cab_floor": 4.19, "chassis": 1.65, "body": 2.45}

# Section 3.1 / 7.1: the two-pass case.
PASS_TIMES_S = (0.1, 38.0)
SIMULATION_END_S = 100.0


def a3_matrix() -> np.ndarray:
    return np.array(A3_ROWS, dtype=float)


def a5_roots() -> np.ndarray:
    """Roots lambda of A.5 as printed, sorted (one of them is negative)."""
    return np.sort(np.roots(A5_COEFFICIENTS).real)


def a3_characteristic_coefficients() -> np.ndarray:
    """det(A.3 - lambda I) as a polynomial in lambda (highest power first)."""
    return -np.poly(a3_matrix())


def frequency_from_lambda_hz(lam: np.ndarray) -> np.ndarray:
    """sqrt(|lambda|) / 2 pi: how A.6 turns each root into a frequency, negative or not."""
    return np.sqrt(np.abs(lam)) / (2 * np.pi)
