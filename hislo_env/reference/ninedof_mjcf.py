"""A MuJoCo build of the 9-DOF model: the same masses and springs, MuJoCo's dynamics.

Each of the nine masses is a body with its own joint to the world (the chassis has a
vertical slide and a pitch hinge), so MuJoCo's joint coordinates are exactly the
coordinates of eq. 3.35. Each spring-damper of eq. 3.13/3.14 is a fixed tendon whose
length is the spring's elongation (a linear combination of joint coordinates, lever
arms included), with the spring's stiffness and damping; the ground springs are joint
stiffness. Gravity is off because the coordinates are measured from static equilibrium.

Cross-validating this model against `hislo_env.reference.ninedof` checks the parameter
mapping and the assembly of M, C, K against MuJoCo's own assembly and integrator.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hislo_env.model.spec_tools import integrator as integrator_enum
from hislo_env.model.spec_tools import linear, set_inertial
from hislo_env.reference import ninedof as nd

# x positions along the truck (relative to the chassis centre of mass) used only for
# drawing; the dynamics do not depend on them.
_DRAW_X = {
    nd.BODY: "body",
    nd.REAR: "rear",
    nd.FRONT: "front",
    nd.CAB: "cab",
    nd.SEAT: "cab",
    nd.GROUND_R: "rear",
    nd.GROUND_F: "front",
}


def build_spec(
    p: nd.NineDofParams, timestep_s: float = 1e-3, integrator: str = "implicitfast"
) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "ninedof"
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.timestep = timestep_s
    spec.option.integrator = integrator_enum(integrator)
    x_of = {"body": -p.a_m, "rear": -p.d_m, "front": p.e_m, "cab": p.f_m}
    heights = {
        nd.GROUND_R: 0.0,
        nd.GROUND_F: 0.0,
        nd.REAR: 1.0,
        nd.FRONT: 1.0,
        nd.CAB: 3.0,
        nd.SEAT: 3.6,
        nd.BODY: 4.0,
    }
    masses = {
        nd.BODY: p.m1_kg,
        nd.REAR: p.m3_kg,
        nd.FRONT: p.m4_kg,
        nd.CAB: p.m5_kg,
        nd.SEAT: p.m6_kg,
        nd.GROUND_R: p.m0r_kg,
        nd.GROUND_F: p.m0f_kg,
    }
    for idx, mass in masses.items():
        body = spec.worldbody.add_body(name=nd.COORDINATES[idx], pos=[x_of[_DRAW_X[idx]], 0.0, heights[idx]])
        set_inertial(body, mass, [0, 0, 0], [1.0, 1.0, 1.0])  # no rotational freedom: moments immaterial
        joint = body.add_joint(name=nd.COORDINATES[idx], type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
        if idx == nd.GROUND_R:
            joint.stiffness, joint.damping = linear(p.k0r_n_per_m), linear(p.c0r_ns_per_m)
        elif idx == nd.GROUND_F:
            joint.stiffness, joint.damping = linear(p.k0f_n_per_m), linear(p.c0f_ns_per_m)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.2, 0, 0], contype=0, conaffinity=0)
    chassis = spec.worldbody.add_body(name="chassis", pos=[0.0, 0.0, 2.0])
    # Only the pitch moment matters; the other two just keep the tensor physical.
    set_inertial(chassis, p.m2_kg, [0, 0, 0], [p.i2_kg_m2] * 3)
    chassis.add_joint(name=nd.COORDINATES[nd.CHASSIS], type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    # Hinge about -y: a positive angle lifts points ahead of the centre of mass, which
    # is the sign of theta2 in eq. 3.13.
    chassis.add_joint(name=nd.COORDINATES[nd.PITCH], type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, -1, 0])
    chassis.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[p.e_m, 0.5, 0.3], contype=0, conaffinity=0)
    for name, coeffs, k, c in nd.spring_elements(p):
        if name.startswith("k0"):
            continue  # joint stiffness above
        tendon = spec.add_tendon(name=name, stiffness=linear(k), damping=linear(c), springlength=[0.0, 0.0])
        for idx, coef in coeffs.items():
            tendon.wrap_joint(nd.COORDINATES[idx], coef)
    return spec


def build(p: nd.NineDofParams, timestep_s: float = 1e-3, integrator: str = "implicitfast") -> mujoco.MjModel:
    return build_spec(p, timestep_s, integrator).compile()


def joint_dofs(model: mujoco.MjModel) -> np.ndarray:
    """DOF index of each 9-DOF coordinate, in the order of `ninedof.COORDINATES`."""
    return np.array([model.jnt_dofadr[model.joint(name).id] for name in nd.COORDINATES])
