"""The compiled 3D truck: preloaded to its ride height, with payload and static sag.

`TruckModel` owns the MuJoCo model built by `truck_mjcf`, sets the strut and seat
preloads so that the empty truck (with operator) stands still at its design ride height,
and can put a payload into the body (the mass, centre of mass and inertia of a body welded
to the dump body, written with every derived constant by `hislo_env.model.runtime`). `static_pose` solves
the static equilibrium for the current payload; `sag` compares two poses.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from hislo_env.config import loader
from hislo_env.config.schema import HalfSpaceGround, OperatorConfig, SimulationConfig, TruckConfig
from hislo_env.model import equilibrium, truck_mjcf
from hislo_env.model.ground import patch_soil
from hislo_env.model.layout import RigidPart, TruckLayout
from hislo_env.model.runtime import RuntimeModel


@dataclass(frozen=True)
class TruckSetup:
    """The four configurations a truck model is built from."""

    truck: TruckConfig
    ground: HalfSpaceGround
    operator: OperatorConfig
    simulation: SimulationConfig

    @staticmethod
    def default(
        truck: str = "cat793d",
        ground: str = "frozen",
        operator: str = "two_mass",
        simulation: str = "default",
    ) -> TruckSetup:
        """Embedded configurations by name (or YAML paths)."""
        return TruckSetup(
            loader.load("truck", truck),
            loader.load("ground", ground),
            loader.load("operator", operator),
            loader.load("simulation", simulation),
        )


@dataclass(frozen=True)
class StaticSag:
    """How far a static pose lies below another (positive = lower / more compressed), m."""

    tire_deflection_m: dict[str, float]
    soil_settlement_m: dict[str, float]
    strut_compression_m: dict[str, float]  # axle up relative to the frame
    seat_compression_m: float
    site_drop_m: dict[str, float]

    def as_dict(self) -> dict[str, object]:
        return {
            "tire_deflection_m": self.tire_deflection_m,
            "soil_settlement_m": self.soil_settlement_m,
            "strut_compression_m": self.strut_compression_m,
            "seat_compression_m": self.seat_compression_m,
            "site_drop_m": self.site_drop_m,
        }


class TruckModel:
    """A truck model ready to simulate: preloaded, with named accessors."""

    def __init__(self, setup: TruckSetup | None = None):
        self.setup = setup or TruckSetup.default()
        s = self.setup
        self.layout = TruckLayout(s.truck, s.operator)
        self.spec, self.names = truck_mjcf.build_spec(s.truck, s.ground, s.operator, s.simulation)
        self.model = self.spec.compile()
        self.body_id = self.model.body("dump_body").id
        self.payload: RigidPart | None = None
        self.design_qpos = self.model.qpos0.copy()
        self.empty_qpos = equilibrium.preload(self.model, self.design_qpos, self.names.preloaded_joints)
        # Keep the spec in step with the compiled model, so an exported MJCF is the same model.
        for name in self.names.preloaded_joints:
            self.spec.joint(name).springref = float(
                self.model.qpos_spring[self.model.jnt_qposadr[self.model.joint(name).id]]
            )
        self.spec.add_key(name="empty_static", qpos=self.empty_qpos.tolist())
        self.runtime = RuntimeModel(self.model)

    # ----------------------------------------------------------------- payload
    def set_payload(self, payload: RigidPart | None) -> None:
        """Carry ``payload`` (truck-frame centre of mass, at the design pose) rigidly in
        the dump body, or nothing. Replaces any previous payload."""
        self.write_payload(self.runtime, payload)
        self.payload = payload

    def write_payload(self, runtime: RuntimeModel, payload: RigidPart | None) -> None:
        """Write ``payload`` as the inertial properties of the payload body (welded to the
        dump body, same frame) of ``runtime``'s model: this truck's or a scene built on it."""
        if payload is None:
            runtime.set_payload(0.0, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))
            return
        moments, axes = payload.principal()
        iquat = np.zeros(4)
        mujoco.mju_mat2Quat(iquat, axes.flatten())
        runtime.set_payload(payload.mass_kg, payload.com_m - self.layout.body_pivot_m, iquat, moments)

    @property
    def payload_kg(self) -> float:
        return 0.0 if self.payload is None else self.payload.mass_kg

    # ------------------------------------------------------------------ statics
    def static_pose(self, start_qpos: np.ndarray | None = None) -> np.ndarray:
        """Static equilibrium with the current payload (all DOFs free)."""
        return equilibrium.solve(self.model, self.empty_qpos if start_qpos is None else start_qpos)

    def sag(self, qpos: np.ndarray, reference_qpos: np.ndarray) -> StaticSag:
        """Deflections of ``qpos`` relative to ``reference_qpos``."""
        m = self.model
        data, ref = mujoco.MjData(m), mujoco.MjData(m)
        data.qpos[:], ref.qpos[:] = qpos, reference_qpos
        mujoco.mj_kinematics(m, data)
        mujoco.mj_kinematics(m, ref)

        def q(name: str, d: mujoco.MjData) -> float:
            return float(d.qpos[m.jnt_qposadr[m.joint(name).id]])

        def drop(site: str) -> float:
            return float(ref.site(site).xpos[2] - data.site(site).xpos[2])

        # Tire and soil share one series element; the load splits its compression in
        # inverse proportion to their stiffnesses.
        k_t = self.setup.truck.tire.vertical_stiffness_n_per_m
        k_s = patch_soil(self.setup.ground).vertical_stiffness_n_per_m
        compression = {t: drop(f"contact_{t}") for t in self.names.tire_tendons}
        return StaticSag(
            tire_deflection_m={t: c * k_s / (k_t + k_s) for t, c in compression.items()},
            soil_settlement_m={t: c * k_t / (k_t + k_s) for t, c in compression.items()},
            strut_compression_m={
                j: q(j, data) - q(j, ref) for j in self.names.strut_joints if j.endswith("strut")
            },
            seat_compression_m=q(self.names.seat_joint, ref) - q(self.names.seat_joint, data),
            site_drop_m={s: drop(s) for s in (*truck_mjcf.SENSOR_SITES, "body_floor_center")},
        )

    # ------------------------------------------------------------------- export
    def to_xml(self, path: str | Path | None = None) -> str:
        """MJCF of the empty truck, preloads included, with the static pose as the
        keyframe ``empty_static`` (loadable with `mujoco.MjModel.from_xml_string`)."""
        xml = self.spec.to_xml()
        if path is not None:
            Path(path).write_text(xml)
        return xml
