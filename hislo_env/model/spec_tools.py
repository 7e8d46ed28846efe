"""Small helpers for building MuJoCo models with `mujoco.MjSpec`."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco


def set_inertial(
    body: mujoco.MjsBody, mass_kg: float, com_m: Sequence[float], inertia_kg_m2: Sequence[float]
) -> None:
    """Give a body an explicit inertial frame (centre of mass in body coordinates,
    principal moments along the body axes), independent of its geoms."""
    body.explicitinertial = True
    body.mass = float(mass_kg)
    body.ipos = [float(v) for v in com_m]
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = [float(v) for v in inertia_kg_m2]


def linear(value: float) -> list[float]:
    """A linear stiffness or damping in MuJoCo's polynomial form [c1, c2, c3]."""
    return [float(value), 0.0, 0.0]


def integrator(name: str) -> mujoco.mjtIntegrator:
    return getattr(mujoco.mjtIntegrator, f"mjINT_{name.upper()}")
