"""A rigid object carried in the hands (`motion.object`): the hands that can hold it, the robot that
carries it and its description, a given final posture that must hold it as the initial one does."""

from __future__ import annotations

import numpy as np

from ..core.errors import FieldError, did_you_mean
from ..model.robot import RobotModel


def check_object_hands(robot: RobotModel, hands) -> None:
    """FieldError for hands that cannot hold an object: an unknown frame, one fixed to the world
    (nothing would carry the weight), or a second hand whose arm cannot follow the first hand
    (`holding_arm`). `motionopt validate` runs it too (study/checks.py)."""
    path = ("motion", "object", "hands")
    for k, h in enumerate(hands):
        if not robot.model.existFrame(h):
            extra = did_you_mean(str(h), [f.name for f in robot.model.frames])
            raise FieldError(path + (k,), f"unknown frame '{h}' for robot '{robot.name}'{extra}")
        if robot.model.frames[robot.model.getFrameId(h)].parentJoint == 0:
            raise FieldError(path + (k,), f"frame '{h}' is fixed to the world (expected a frame on "
                             "a body the robot moves)")
    for h in hands[1:]:
        holding_arm(robot, robot.model.getFrameId(hands[0]), robot.model.getFrameId(h))


def holding_arm(robot: RobotModel, first_id: int, hand_id: int):
    """The ArmChain of the second hand `hand_id` on an object carried by frame `first_id` (its arm
    follows from the first hand), or FieldError at motion.object.hands saying why it cannot."""
    from ..dynamics.arm_ik import arm_chain
    from .point import tree_of

    path = ("motion", "object", "hands")
    tree = tree_of(robot)
    first, hand = robot.model.frames[first_id].name, robot.model.frames[hand_id].name
    try:
        chain = arm_chain(tree, hand_id)
    except ValueError as exc:
        raise FieldError(path, f"the arm of '{hand}' cannot close the grasp: {exc}") from None
    if set(chain.joints) & set(tree.support_path(first_id)):
        raise FieldError(path, f"'{first}' and '{hand}' are on the same arm (expected one hand per "
                         "arm: the second arm follows from the first hand)")
    return chain


OBJECT_REACH = 1.0  # m: an object's centre is at most this far beyond half its box's diagonal from a hand


def _carried_object(robot: RobotModel, spec: dict, q_init: np.ndarray):
    """The robot carrying the study's rigid object (numeric.with_object) and its description.
    The object's frame: centred at `position` (default: the midpoint of the hands) with the
    world's axes, at the initial posture."""
    import pinocchio as pin

    from ..physics.numeric import object_inertia, with_object

    path = ("motion", "object")
    hands = list(spec.get("hands") or [])
    check_object_hands(robot, hands)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_init)
    at = {h: data.oMf[robot.model.getFrameId(h)].translation for h in hands}
    centre = spec.get("position")
    if centre is None:
        centre = np.mean(list(at.values()), axis=0)
    size = spec.get("size")
    reach = OBJECT_REACH + (0.5 * float(np.linalg.norm(size)) if size is not None else 0.0)
    why = (f"{OBJECT_REACH:g} m beyond half the box's diagonal" if size is not None else
           "a larger object: give its size")
    for h, p in at.items():
        gap = float(np.linalg.norm(np.asarray(centre, float) - p))
        if gap > reach:
            raise FieldError(path + ("position",), f"the centre is {gap:.3g} m from hand '{h}' at the "
                             f"initial posture (expected world coordinates [m] within {reach:.3g} m of "
                             f"the hands; {why})")
    oMo = pin.SE3(np.eye(3), np.asarray(centre, float))
    mass = float(spec["mass"])
    inertia = object_inertia(mass, spec.get("size"), spec.get("inertia"))
    robot, meta = with_object(robot, hands, mass, inertia, oMo, q_init)
    meta["size"] = list(spec["size"]) if spec.get("size") is not None else None
    return robot, meta


def _check_final_grasp(robot: RobotModel, q_final, tol: float = 1e-4):
    """A given final posture must hold the object as the initial one does (each second hand at
    its grasp frame), else no motion can reach it."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_final)
    for grasp in robot.grasps.values():
        err = pin.log6(data.oMf[grasp.object_frame_id].actInv(data.oMf[grasp.frame_id])).vector
        if np.max(np.abs(err)) > tol:
            raise FieldError(("motion", "final_posture"), f"the final posture does not hold the object "
                             f"as the initial one: '{grasp.frame}' is {np.linalg.norm(err[:3]):.3g} m and "
                             f"{np.linalg.norm(err[3:]):.3g} rad from its grasp (expected the same hand "
                             "placements relative to each other)")
