"""Where a Pinocchio frame lives in a MuJoCo spec built from the same URDF: the one map from the
robot model to the spec's bodies that the spec, its collision geometry and its payload share
(its own module so that they import it without importing each other)."""

from __future__ import annotations

import numpy as np

from ..core.errors import UserError


class Attach:
    """Where a Pinocchio frame lives in the MuJoCo spec: the body carrying its parent joint, and
    the frame's placement (R, p) in that body (URDF child-link frame = Pinocchio joint frame)."""

    def __init__(self, robot, spec, root_body):
        self.robot, self.spec, self.root = robot, spec, root_body

    def body_of_joint(self, jid: int):
        model = self.robot.model
        if self.robot.floating_base and jid == 1:   # the free flyer: the URDF root link
            return self.root
        if jid == 0:                                 # the universe: world (root link if fixed)
            return self.spec.worldbody if self.robot.floating_base else self.root
        joint = self.spec.joint(model.names[jid])
        if joint is None:
            raise UserError(f"joint '{model.names[jid]}' of the Pinocchio model is not in the "
                            "MuJoCo model built from the same URDF")
        return joint.parent

    def frame(self, name: str):
        fid = self.robot.frame_id(name)
        frame = self.robot.model.frames[fid]
        return self.body_of_joint(frame.parentJoint), np.array(frame.placement.rotation), \
            np.array(frame.placement.translation)
