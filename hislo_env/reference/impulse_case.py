"""The dissertation's two-pass impulse case run on the 3D truck.

Each pass lands as the dissertation's Dirac impulse (eq. 3.1): at the pass time the
pass joins the body's payload (its mass, centre of mass and inertia: the material
stays) and the body receives the pass's momentum J = m v at the heap's centre, as an
exact velocity jump of the whole truck (`TruckSim.apply_impulse`). Adding the mass
first and then the impulse is a perfectly inelastic impact of the material on the
truck. The material's later weight acts through gravity on the added mass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hislo_env.model.truck import TruckModel, TruckSetup
from hislo_env.reference import dissertation as diss
from hislo_env.reference import ninedof as nd
from hislo_env.reference.truck_sim import Recording, TruckSim


@dataclass(frozen=True)
class PassWindow:
    """Where one pass's r.m.s. values are taken: from its landing for a fixed length."""

    start_s: float
    length_s: float

    @property
    def end_s(self) -> float:
        return self.start_s + self.length_s


def pass_windows(
    pass_times_s: tuple[float, ...], length_s: float = diss.KUMAR_FIRST_PASS_WINDOW_S
) -> list[PassWindow]:
    return [PassWindow(t, length_s) for t in pass_times_s]


def run_3d(setup: TruckSetup, case: nd.ImpulseCase) -> tuple[Recording, TruckModel]:
    """Simulate ``case`` on a fresh 3D truck starting empty at static equilibrium.
    Passes are landed in time order; a streamed pass (`ninedof.spread`) is many small
    passes, one per step, each growing the heap."""
    truck = TruckModel(setup)
    sim = TruckSim(truck)
    pending = sorted(case.passes, key=lambda ps: ps.time_s)
    landed_kg = [0.0]
    half_step = 0.5 * truck.model.opt.timestep

    def land_passes(s: TruckSim) -> None:
        while pending and s.time_s >= pending[0].time_s - half_step:
            ps = pending.pop(0)
            landed_kg[0] += ps.mass_kg
            heap = truck.layout.payload(landed_kg[0])
            truck.set_payload(heap)
            s.apply_impulse(np.array([0.0, 0.0, -ps.impulse_ns]), s.body_point(heap.com_m))

    return sim.run(case.end_time_s, land_passes), truck


def window_rms(rec: Recording, window: PassWindow) -> dict[str, np.ndarray]:
    """Unweighted r.m.s. per site and axis over one window (m/s^2), as the dissertation
    and Kumar report them."""
    return {
        site: np.sqrt(np.mean(acc**2, axis=0))
        for site, acc in rec.window(window.start_s, window.end_s).items()
    }
