"""The loading scene: the 3D truck plus falling material, the settled pile and the dipper.

Added to the truck of `truck_mjcf`:

- a pool of lump bodies (free joints, one sphere each). They are compiled with their
  collision bits, so that each has a bounding-volume tree (of one node) and MuJoCo tests
  a lump against the dump body's 185 geoms by descending the body's tree (midphase)
  rather than one by one; the material model parks every lump at reset. Parked lumps do
  not collide, are held by gravity compensation and fall asleep (MuJoCo sleeping), so
  they cost nothing; the material model (`hislo_env.simulation.material`) wakes one by giving it
  a size, a mass (with every constant MuJoCo derives from them: `hislo_env.model.runtime`),
  a pose and a velocity;
- the pile: a grid of box columns on the body floor whose heights follow the volume of
  the material that has settled (`hislo_env.simulation.pile`). Their bounds, and the
  dump body's bounding-volume tree, follow their sizes (`hislo_env.model.runtime`);
- the dipper: a mocap body (drawn, never colliding) with a site at its door;
- sensors read at every physics step: the net contact force of material on the dump
  body and the orientation of each accelerometer site (to take gravity out).

Contact parameters come from the material config. Truck surfaces have a higher
priority than lumps, so a lump-on-steel contact uses the steel parameters and a
lump-on-pile contact the pile parameters; lump-on-lump uses the lumps' own.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hislo_env.config.schema import ContactModel, MaterialConfig, ShovelConfig
from hislo_env.model import truck_mjcf
from hislo_env.model.runtime import RuntimeModel, sphere_inertia_kg_m2
from hislo_env.model.spec_tools import set_inertial
from hislo_env.model.truck import TruckModel

PARK_DEPTH_M = -30.0
PILE_CELL_TARGET_M = 0.6


@dataclass(frozen=True)
class PileGrid:
    """Column layout over the body floor, in the truck frame at the design pose."""

    x_edges_m: np.ndarray
    y_edges_m: np.ndarray
    floor_z_m: float
    max_height_m: float

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.x_edges_m) - 1, len(self.y_edges_m) - 1

    @property
    def cell_area_m2(self) -> float:
        return float((self.x_edges_m[1] - self.x_edges_m[0]) * (self.y_edges_m[1] - self.y_edges_m[0]))

    def centers(self) -> tuple[np.ndarray, np.ndarray]:
        return 0.5 * (self.x_edges_m[1:] + self.x_edges_m[:-1]), 0.5 * (
            self.y_edges_m[1:] + self.y_edges_m[:-1]
        )


def _look_at(eye: np.ndarray, target: np.ndarray) -> list[float]:
    """Camera x and y axes (MuJoCo ``xyaxes``) for a camera at ``eye`` looking at ``target``."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return [*right.tolist(), *up.tolist()]


def _apply_contact(geom: mujoco.MjsGeom, contact: ContactModel, priority: int) -> None:
    geom.solref = [contact.timeconst_s, contact.damping_ratio]
    geom.friction = [contact.sliding_friction, contact.torsional_friction_m, contact.rolling_friction_m]
    geom.condim = 6
    geom.priority = priority


class LoadingScene:
    """The compiled scene with the indices the simulation code needs."""

    def __init__(self, truck: TruckModel, material: MaterialConfig, shovel: ShovelConfig, n_lumps: int):
        if n_lumps < 1:
            raise ValueError(f"n_lumps must be >= 1, got {n_lumps}")
        self.truck = truck
        self.material = material
        self.shovel = shovel
        self.n_lumps = n_lumps
        spec = truck.spec.copy()
        g = truck.setup.truck.geometry
        lay = truck.layout
        pivot = lay.body_pivot_m
        spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
        spec.body("chassis").sleep = mujoco.mjtSleepPolicy.mjSLEEP_NEVER

        # ------------------------------------------------------------- surfaces
        for name in truck.names.body_geoms:
            _apply_contact(spec.geom(name), material.on_steel, priority=1)
        _apply_contact(spec.geom("ground"), material.on_steel, priority=1)

        # ----------------------------------------------------------------- pile
        length = g.body_headboard_x_m - g.body_tail_x_m
        nx = max(1, int(round(length / PILE_CELL_TARGET_M)))
        ny = max(1, int(round(g.body_inside_width_m / PILE_CELL_TARGET_M)))
        self.pile_grid = PileGrid(
            np.linspace(g.body_tail_x_m, g.body_headboard_x_m, nx + 1),
            np.linspace(-g.body_inside_width_m / 2, g.body_inside_width_m / 2, ny + 1),
            g.body_floor_z_m,
            g.body_side_top_z_m - g.body_floor_z_m + material.max_diameter_m,
        )
        body = spec.body("dump_body")
        xc, yc = self.pile_grid.centers()
        dx = float(xc[1] - xc[0]) if nx > 1 else length
        dy = float(yc[1] - yc[0]) if ny > 1 else g.body_inside_width_m
        hmax = self.pile_grid.max_height_m
        self.pile_geom_names = []
        for i, x in enumerate(xc):
            for j, y in enumerate(yc):
                geom = body.add_geom(
                    name=f"pile_{i}_{j}",
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=[dx / 2, dy / 2, hmax / 2],
                    pos=[x - pivot[0], y, g.body_floor_z_m + hmax / 2 - pivot[2]],
                    rgba=[0.25, 0.2, 0.15, 1.0],
                    contype=truck_mjcf.SURFACE_CONTYPE,
                    conaffinity=0,
                    mass=0.0,
                    density=0.0,
                )
                _apply_contact(geom, material.on_pile, priority=1)
                self.pile_geom_names.append(geom.name)

        # ---------------------------------------------------------------- lumps
        r_max = material.max_diameter_m / 2
        m_max = material.particle_density_kg_per_m3 * np.pi / 6 * material.max_diameter_m**3
        self.lump_names = []
        for k in range(n_lumps):
            lump = spec.worldbody.add_body(name=f"lump_{k}", pos=self.park_position(k).tolist(), gravcomp=1.0)
            lump.sleep = mujoco.mjtSleepPolicy.mjSLEEP_INIT
            lump.add_freejoint(name=f"lump_{k}")
            set_inertial(lump, m_max, [0.0, 0.0, 0.0], [sphere_inertia_kg_m2(m_max, r_max)] * 3)
            geom = lump.add_geom(
                name=f"lump_{k}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[r_max, 0, 0],
                rgba=[0.55, 0.45, 0.3, 1.0],
                contype=truck_mjcf.MATERIAL_CONTYPE,
                conaffinity=truck_mjcf.MATERIAL_CONTYPE | truck_mjcf.SURFACE_CONTYPE,
                mass=0.0,
                density=0.0,
            )
            _apply_contact(geom, material.on_material, priority=0)
            self.lump_names.append(lump.name)

        # --------------------------------------------------------------- dipper
        dipper = spec.worldbody.add_body(name="dipper", mocap=True, pos=[lay.payload_cg_x_m, 0.0, 30.0])
        door_l, door_w = shovel.door_length_m, shovel.door_width_m
        dipper.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[door_l / 2 + 0.3, door_w / 2 + 0.2, 1.6],
            pos=[0, 0, 1.6],
            rgba=[0.55, 0.55, 0.6, 1.0],
            contype=0,
            conaffinity=0,
        )
        dipper.add_site(name="dipper_door", pos=[0, 0, 0], size=[0.1, 0, 0])

        # -------------------------------------------------------------- sensors
        for site in truck_mjcf.SENSOR_SITES:
            spec.add_sensor(
                name=f"{site}_quat",
                type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                objname=site,
            )
        bed = spec.add_sensor(
            name="bed_force",
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            objname="dump_body",
        )
        # contact sensor: report the net force (data bit for "force", reduce = net force, one slot)
        bed.intprm = [1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE), 3, 1]
        target = np.array([lay.payload_cg_x_m + 1.0, 0.0, 5.0])
        eye = target + np.array([-9.0, -24.0, 8.0])
        spec.worldbody.add_camera(name="loading", pos=eye.tolist(), xyaxes=_look_at(eye, target))
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]

        self.spec = spec
        self.model = spec.compile()
        if truck.payload is not None:
            raise ValueError(
                "build the loading scene on an empty truck: material settles into it at run time"
            )
        # Every run-time change of the scene's parameters goes through here (and reset restores them).
        self.runtime = RuntimeModel(self.model, truck.model)
        self._index()

    def park_position(self, k: int) -> np.ndarray:
        """Where parked lump ``k`` waits: under the ground, out of every view."""
        return np.array([-20.0 - 2.0 * (k % 20), -20.0 - 2.0 * (k // 20), PARK_DEPTH_M])

    def _index(self) -> None:
        m = self.model
        self.lump_body = np.array([m.body(n).id for n in self.lump_names])
        self.lump_geom = np.array([m.geom(n).id for n in self.lump_names])
        self.lump_qpos = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.lump_names])
        self.lump_dof = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.lump_names])
        self.pile_geom = np.array([m.geom(n).id for n in self.pile_geom_names])
        self.dipper_mocap = int(m.body_mocapid[m.body("dipper").id])
        self.body_id = m.body("dump_body").id
        self.acc_adr = np.array([m.sensor_adr[m.sensor(f"{s}_acc").id] for s in truck_mjcf.SENSOR_SITES])
        self.quat_adr = np.array([m.sensor_adr[m.sensor(f"{s}_quat").id] for s in truck_mjcf.SENSOR_SITES])
        self.bed_adr = int(m.sensor_adr[m.sensor("bed_force").id])
