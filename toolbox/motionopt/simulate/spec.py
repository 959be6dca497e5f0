"""The plant's `mujoco.MjSpec`, built from the URDF Pinocchio reads and edited in Python.

`MjSpec.from_file` of the same URDF (same inertias; the tests compare mass, CoM, mass matrix and
bias forces with Pinocchio), then: the compiler and physics options, a free base, the locked
joints baked into their bodies, the URDF's joint dynamics cleared (the plant applies friction
itself, `simulate.motors`), the mass scale, the collision geometry (`simulate.collision`) and the
payload (`simulate.payload`). Nothing is parsed or rewritten as XML text.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import UserError
from .attach import Attach
from .choices import GROUND_PRESETS
from .collision import add_collision_geometry
from .options import PlantOptions
from .payload import CarriedObject, add_extra_masses, add_object
from .rigid import axis_rotation, quat_wxyz, rotation_wxyz


def build_spec(robot, options: PlantOptions, extra_masses=(), carried: CarriedObject | None = None):
    """The MjSpec of the plant (not compiled). Returns (spec, sole_geoms, object_body_name)."""
    spec = _read_urdf(robot)
    _set_physics(spec, robot, options)
    root = spec.worldbody.first_body()
    if robot.floating_base:
        root.add_freejoint(name="motionopt_base")
    _lock_joints(spec, robot)
    _clear_joint_dynamics(spec)
    if options.mass_scale != 1.0:
        _scale_masses(spec, options.mass_scale)
    attach = Attach(robot, spec, root)
    ground = GROUND_PRESETS[options.ground]
    sole_geoms = add_collision_geometry(spec, robot, attach, options, ground)
    add_extra_masses(attach, extra_masses)
    object_body = None
    if carried is not None:
        object_body = add_object(spec, attach, carried, ground)
    return spec, sole_geoms, object_body


def _read_urdf(robot):
    """The URDF as MuJoCo reads it, its parse errors as a UserError on the URDF."""
    import mujoco

    try:
        return mujoco.MjSpec.from_file(str(robot.urdf))
    except Exception as exc:  # MuJoCo's parser raises ValueError with its own text
        raise UserError(f"MuJoCo cannot read the URDF ({exc})", source=str(robot.urdf)) from None


def _set_physics(spec, robot, options: PlantOptions) -> None:
    """Compiler flags (the URDF's inertias as given, no visuals, static bodies fused) and the
    physics options: step, implicit integrator (the servo's damping), elliptic cones, gravity."""
    import mujoco

    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.discardvisual = True
    spec.compiler.balanceinertia = False
    spec.compiler.fusestatic = True
    spec.option.timestep = float(options.timestep)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.gravity = np.array(robot.model.gravity.linear, dtype=float)
    if not options.joint_limits:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)


def _lock_joints(spec, robot) -> None:
    """Locked joints: the joint's motion at its locked value becomes part of the body placement
    (as Pinocchio's reduced model has it)."""
    import mujoco

    for jname, value in robot.locked_joints.items():
        joint = spec.joint(jname)
        body = joint.parent
        R_b, pos = rotation_wxyz(body.quat), np.array(body.pos, float)
        p, axis = np.array(joint.pos, float), np.array(joint.axis, float)
        value = float(value) - float(joint.ref)
        if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
            R_j = axis_rotation(axis, value)
            body.pos = pos + R_b @ (p - R_j @ p)
            body.quat = quat_wxyz(R_b @ R_j)
        elif joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
            body.pos = pos + R_b @ (axis / np.linalg.norm(axis)) * value
        else:
            raise UserError(f"locked joint '{jname}' is neither revolute nor prismatic in MuJoCo")
        spec.delete(joint)


def _clear_joint_dynamics(spec) -> None:
    """No URDF damping, friction, armature, stiffness or force limit: the plant's motors and
    friction model are the only joint torques (`simulate.motors`)."""
    import mujoco

    for joint in spec.joints:
        if joint.type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            joint.damping = np.zeros_like(np.asarray(joint.damping, float))
            joint.frictionloss = 0.0
            joint.armature = 0.0
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.stiffness = np.zeros_like(np.asarray(joint.stiffness, float))


def _scale_masses(spec, scale: float) -> None:
    """Every link's mass and inertia times `scale` (the mass variants; before the payload)."""
    for body in spec.bodies:
        if body.name == "world":
            continue
        body.mass = body.mass * scale
        if body.fullinertia is not None and not np.isnan(body.fullinertia[0]):
            body.fullinertia = np.asarray(body.fullinertia) * scale
        body.inertia = np.asarray(body.inertia) * scale
