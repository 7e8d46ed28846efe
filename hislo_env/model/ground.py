"""Ground compliance under one tire contact patch, from the soil's elastic constants.

The patch is treated as a rigid circular footing of radius a on an elastic half-space,
the classical lumped analogs of foundation dynamics (Richart, Hall & Woods, "Vibrations
of Soils and Foundations", 1970):

- vertical (Lysmer's analog):  k_z = 4 G a / (1 - nu),
                               c_z = 3.4 a^2 sqrt(rho G) / (1 - nu)
- horizontal (Hall's analog):  k_x = 32 (1 - nu) G a / (7 - 8 nu),
                               c_x = 18.4 (1 - nu) a^2 sqrt(rho G) / (7 - 8 nu)

with shear modulus G = E / (2 (1 + nu)). The dashpots are the radiation damping of waves
leaving the footing, so even a perfectly elastic soil dissipates. No soil mass is
added: for nu <= 1/3 the cone models of Wolf (1994) trap none, and the analogs above
were fitted without one.

The soil acts in series with the tire. `in_series` folds the two Kelvin-Voigt elements
into one, exact in statics and to first order in omega c / k in dynamics:
k = k_t k_s / (k_t + k_s), c = (c_t k_s^2 + c_s k_t^2) / (k_t + k_s)^2. The first-order
term omega c_s / k_s is what limits it: it reaches 0.1 at 15 Hz on frozen ground, at
4.8 Hz on medium and at 2.2 Hz on soft ground (the default parameter files).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hislo_env.config.schema import HalfSpaceGround


@dataclass(frozen=True)
class PatchSoil:
    """Soil spring-dashpots under one contact patch."""

    vertical_stiffness_n_per_m: float
    vertical_damping_ns_per_m: float
    horizontal_stiffness_n_per_m: float
    horizontal_damping_ns_per_m: float


def patch_soil(ground: HalfSpaceGround) -> PatchSoil:
    nu = ground.poisson_ratio
    a = ground.contact_radius_m
    shear_modulus_pa = ground.youngs_modulus_pa / (2.0 * (1.0 + nu))
    impedance = math.sqrt(ground.density_kg_per_m3 * shear_modulus_pa)
    return PatchSoil(
        vertical_stiffness_n_per_m=4.0 * shear_modulus_pa * a / (1.0 - nu),
        vertical_damping_ns_per_m=3.4 * a**2 * impedance / (1.0 - nu),
        horizontal_stiffness_n_per_m=32.0 * (1.0 - nu) * shear_modulus_pa * a / (7.0 - 8.0 * nu),
        horizontal_damping_ns_per_m=18.4 * (1.0 - nu) * a**2 * impedance / (7.0 - 8.0 * nu),
    )


def in_series(
    k1_n_per_m: float, c1_ns_per_m: float, k2_n_per_m: float, c2_ns_per_m: float
) -> tuple[float, float]:
    """Low-frequency equivalent of two spring-dashpot pairs in series (see module doc)."""
    k = k1_n_per_m * k2_n_per_m / (k1_n_per_m + k2_n_per_m)
    c = (c1_ns_per_m * k2_n_per_m**2 + c2_ns_per_m * k1_n_per_m**2) / (k1_n_per_m + k2_n_per_m) ** 2
    return k, c
