"""Closed-form closures: the legs of extra contacts and the arms of second hands whose joints follow
from the rest of the robot (dynamics/leg_ik.py, dynamics/arm_ik.py) instead of closure equalities."""

from __future__ import annotations

import numpy as np

from ..core.errors import FieldError
from ..model.robot import RobotModel
from .carried import holding_arm


def _closed_arms(robot: RobotModel, support, fixed: dict, closed_legs, q_init) -> tuple:
    """(grasp, ArmChain, guess dof) for each second hand on a carried object: its arm's joints
    (but the upper-arm roll) follow from the first hand (closed form, dynamics/arm_ik.py). The
    elbow's Newton guess is the first hand's arm's elbow when that arm has the same shape."""
    if not robot.grasps:
        return ()
    from ..dynamics.arm_ik import arm_chain
    from .point import tree_of

    tree = tree_of(robot)
    path = ("motion", "object", "hands")
    taken = set(d for _, chain in closed_legs for d in chain.dofs)
    if support is not None and robot.floating_base:
        taken |= set(tree.joints[j].dof for j in tree.support_path(robot.contacts[support].frame_id))
    out = []
    for name, grasp in robot.grasps.items():
        first = robot.model.frames[robot.model.getFrameId(grasp.object_frame)]
        chain = holding_arm(robot, int(first.parentFrame), grasp.frame_id)
        clash = [robot.joint_names[d] for d in chain.driven if d in fixed or d in taken]
        if clash:
            raise FieldError(path, f"joint '{clash[0]}' holds the object with '{grasp.frame}' (its "
                             "arm follows from the other hand): do not fix it or close a leg with it")
        try:
            other = arm_chain(tree, int(first.parentFrame))
            guess = other.dofs[3]
        except ValueError:
            guess = chain.dofs[3]
        chain = _with_branch(robot, chain, grasp, q_init)
        out.append((name, chain, guess))
    return tuple(out)


def _with_branch(robot, chain, grasp, q_init):
    """The chain with the elbow branch that reproduces the initial posture (closed form)."""
    import dataclasses

    import casadi as ca
    import pinocchio as pin

    from ..dynamics.arm_ik import arm_angles

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_init)
    oMp, goal = data.oMi[chain.parent], data.oMf[grasp.object_frame_id]
    q = q_init[robot.q_index[list(chain.dofs)]]
    side = -1.0 if q[3] < chain.straight else 1.0
    best = None
    for branch in (-1.0, 1.0):
        c = dataclasses.replace(chain, branch=branch, side=side)
        ang = np.array(arm_angles(c, ca.DM(oMp.rotation), ca.DM(oMp.translation), ca.DM(goal.rotation),
                                  ca.DM(goal.translation), float(q[2]), float(q[3]))).ravel()
        err = float(np.max(np.abs(ang - q))) if np.all(np.isfinite(ang)) else np.inf
        if best is None or err < best[0]:
            best = (err, c)
    return best[1]


def _closed_legs(robot: RobotModel, support: str, extra: tuple[str, ...], mode: str,
                 fixed: dict) -> tuple:
    """(contact, LegChain) for the extra contacts whose leg joints are computed in closed form.

    mode "ik" requires it for every extra contact (FieldError naming the reason otherwise),
    "auto" uses it where the leg geometry allows, "equality" never (closure equalities instead)."""
    if mode == "equality" or not robot.floating_base:
        if mode == "ik" and extra:
            raise FieldError(("motion", "closure"), "closed-form closure needs a floating base")
        return ()
    from ..dynamics.leg_ik import leg_chain
    from .point import tree_of

    tree = tree_of(robot)
    # the base follows from the support's joints: a closing leg must not be among them
    support_joints = set(tree.support_path(robot.contacts[support].frame_id))
    out, used = [], set()
    for c in extra:
        try:
            chain = leg_chain(tree, robot.contacts[c].frame_id)
            if used.intersection(chain.dofs):
                raise ValueError("its leg joints close another contact")
            if support_joints.intersection(chain.joints):
                raise ValueError(f"its leg joints carry the support '{support}'")
        except ValueError as exc:
            if mode == "ik":
                raise FieldError(("motion", "closure"), f"contact '{c}': {exc}") from None
            continue
        clash = [robot.joint_names[d] for d in chain.dofs if d in fixed]
        if clash:
            raise FieldError(("motion", "fixed_joints", clash[0]),
                             f"joint '{clash[0]}' closes contact '{c}' (its leg follows from the "
                             "base); do not fix it, or set motion.closure: equality")
        used.update(chain.dofs)
        out.append((c, chain))
    return tuple(out)
