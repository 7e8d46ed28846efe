"""The fast tier's spill model: the probability that a landing lump bounces or rolls out of
the body, a logistic function of what decides it in the full env (fitted per lump to the
full env's traces, `hislo_env.evaluation.spill_study`):

    p = 1 / (1 + exp(-(b0 + b_body body_t + b_fwd forward_m + b_r radius_m)))

with body_t the material in the body when the lump lands (t), forward_m its landing point's
x forward of the payload's design centre (m) and radius_m its radius (m). In the full env,
lumps spill over the tail, in the second pass, once the heap is high: big lumps that land
on the heap's tail side roll down its slope and off the back (docs/environment.md).
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit


def spill_probability(
    coef: tuple[float, float, float, float], body_kg: np.ndarray, forward_m: np.ndarray, radius_m: np.ndarray
) -> np.ndarray:
    """``coef`` = (intercept, per body t, per forward m, per radius m), elementwise over lumps."""
    b0, b_body, b_fwd, b_r = coef
    s = (
        b0
        + b_body * (np.asarray(body_kg) / 1000.0)
        + b_fwd * np.asarray(forward_m)
        + b_r * np.asarray(radius_m)
    )
    return expit(s)  # 1 / (1 + e^-s), without overflow in the tails
