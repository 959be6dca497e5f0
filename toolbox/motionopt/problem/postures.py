"""The motion's contacts and end postures from the study: posture names or joint mappings, the world
frame (the support sole flat on the ground z = 0 where the initial posture puts it), the end
postures within the joint bounds."""

from __future__ import annotations

import numpy as np

from ..core.errors import FieldError, did_you_mean
from ..model.robot import RobotModel
from .setup import world_placements


def _posture(robot: RobotModel, spec, path, ctx_joint) -> np.ndarray:
    """Full configuration from a posture name or {joints: {...}, base: [...]}, on the neutral base."""
    import pinocchio as pin

    if isinstance(spec, str):
        if spec not in robot.postures:
            known = ", ".join(robot.postures) or "none"
            raise FieldError(path, f"robot '{robot.name}' has no posture '{spec}' (known: {known})")
        return robot.postures[spec].copy()
    if not isinstance(spec, dict):
        raise FieldError(path, "expected a posture name or {joints: {name: value}}")
    base = spec.get("from")
    q = robot.postures[base].copy() if base in robot.postures else pin.neutral(robot.model)
    for name, value in (spec.get("joints") or {}).items():
        q[robot.q_index[ctx_joint(name, path + ("joints", name))]] = float(value)
    pose = spec.get("base") or {}
    if robot.floating_base and pose:
        if pose.get("position") is not None:
            q[:3] = np.asarray(pose["position"], float)
        if pose.get("orientation") is not None:
            R = pin.rpy.rpyToMatrix(*[float(a) for a in pose["orientation"]])
            q[3:7] = pin.Quaternion(R).coeffs()
    return q


def base_from_support(robot: RobotModel, q: np.ndarray, fid: int, oMf) -> np.ndarray:
    """q with the free-flyer placed so that frame `fid` is at oMf: oMb = oMf * bMf(q)^-1."""
    import pinocchio as pin

    q = q.copy()
    q[:7] = pin.SE3ToXYZQUAT(pin.SE3.Identity())
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    q[:7] = pin.SE3ToXYZQUAT(oMf * data.oMf[fid].inverse())
    return q


def _level(placement, z_surf: float):
    """The placement flat on the ground z = 0 (sole surface), keeping its x, y and heading."""
    import pinocchio as pin

    yaw = float(np.arctan2(placement.rotation[1, 0], placement.rotation[0, 0]))
    p = placement.translation.copy()
    p[2] = z_surf
    return pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), p)


def _motion_contacts(robot: RobotModel, motion: dict) -> list:
    """motion.contacts (or the support then the phased contacts of motion.phases), each a contact
    of the robot, listed once; at least one for a floating base."""
    from .phases import motion_contact_list

    contacts = motion_contact_list(motion)
    for k, c in enumerate(contacts):
        if c not in robot.contacts:
            extra = did_you_mean(str(c), list(robot.contacts))
            field = ("motion", "contacts", k) if not motion.get("phases") else ("motion", "phases")
            raise FieldError(field, f"robot '{robot.name}' has no contact '{c}'{extra}")
    if robot.floating_base and not contacts:
        raise FieldError(("motion", "contacts"), "a floating-base robot needs at least one contact")
    if len(set(contacts)) != len(contacts):
        raise FieldError(("motion", "contacts"), "a contact is listed twice")
    return contacts


def _joint_lookup(robot: RobotModel):
    """joint_of(name, path) -> the joint's index, or a FieldError at `path` naming the closest."""

    def joint_of(name, path):
        if name not in robot.joint_names:
            extra = did_you_mean(str(name), robot.joint_names)
            raise FieldError(path, f"unknown joint '{name}' for robot '{robot.name}'{extra}")
        return robot.joint_names.index(name)

    return joint_of


def _initial_posture(robot: RobotModel, motion: dict, contacts: list, joint_of):
    """(q_init, contact placements): the initial posture, a floating base placed so the support
    sole lies flat on the ground z = 0 where the posture puts it (that defines the world)."""
    import pinocchio as pin

    init_spec = motion.get("initial_posture") or (next(iter(robot.postures)) if robot.postures else
                                                  {"joints": {}})
    q_init = _posture(robot, init_spec, ("motion", "initial_posture"), joint_of)
    if robot.floating_base:
        # the world: the support sole flat on the ground z = 0 where the initial posture puts it
        support = robot.contacts[contacts[0]]
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q_init)
        oMs = _level(data.oMf[support.frame_id], support.sole.z_surf)
        q_init = base_from_support(robot, q_init, support.frame_id, oMs)
    return q_init, world_placements(robot, q_init, tuple(contacts))


def _final_posture(robot: RobotModel, final_spec, contacts: list, placements: dict, q_init, joint_of):
    """q_final: the initial posture for 'initial' and 'free' (a guess), else the named or given
    posture with a floating base on the support where it stands."""
    if final_spec == "initial":
        return q_init.copy()
    if final_spec == "free":
        return q_init.copy()
    q_final = _posture(robot, final_spec, ("motion", "final_posture"), joint_of)
    if robot.floating_base:
        q_final = base_from_support(robot, q_final, robot.contacts[contacts[0]].frame_id,
                                     placements[contacts[0]])
    return q_final


def _check_end_postures(robot: RobotModel, q_init, q_final, final_spec, lo, hi) -> None:
    """The initial posture, and a given final one, within the joint bounds (to 1e-6)."""
    for j in range(robot.n_joints):
        for which, q in (("initial", q_init), ("final", q_final)):
            v = q[robot.q_index[j]]
            if not lo[j] - 1e-6 <= v <= hi[j] + 1e-6 and not (which == "final" and final_spec == "free"):
                field = "initial_posture" if which == "initial" else "final_posture"
                raise FieldError(("motion", field), f"joint '{robot.joint_names[j]}' = {v:g} is outside "
                                 f"its limits [{lo[j]:g}, {hi[j]:g}]")
