"""What a term builder may ask of the problem being built (`_Context`): names -> ids with the field's
FieldError, named postures, placements of frames at the initial and final postures."""

from __future__ import annotations

import numpy as np

from ..core.errors import FieldError, did_you_mean


class _Context:
    """What term builders may ask: names -> ids with FieldErrors, reference placements."""

    def __init__(self, robot, setup, convex_hull, initial_q, final_q, config=None):
        self.config = config or {}
        self.robot = robot
        self.setup = setup
        self.convex_hull = convex_hull
        self.initial_q = initial_q
        self.final_q = final_q
        self.joint_bounds = (robot.lower.copy(), robot.upper.copy())
        self._data = robot.model.createData()
        self.linearization = None  # geometry.constraint.Linearization: the trajectory to linearize about
        self.forced_pairs = ()     # collision pairs the dense check found too close (always active)

    def frame(self, name, path) -> int:
        if not isinstance(name, str) or not self.robot.model.existFrame(name):
            names = [f.name for f in self.robot.model.frames]
            extra = did_you_mean(str(name), names)
            raise FieldError(path, f"unknown frame '{name}' for robot '{self.robot.name}'{extra}")
        return int(self.robot.model.getFrameId(name))

    def joint(self, name, path) -> int:
        if name not in self.robot.joint_names:
            extra = did_you_mean(str(name), self.robot.joint_names)
            raise FieldError(path, f"unknown joint '{name}' for robot '{self.robot.name}'{extra}")
        return self.robot.joint_names.index(name)

    def posture_joints(self, name, path) -> np.ndarray:
        """Joint values of a named robot posture (or the initial one when name is None)."""
        if name is None:
            return self.initial_q[self.robot.q_index]
        if name not in self.robot.postures:
            known = ", ".join(self.robot.postures) or "none"
            raise FieldError(path, f"robot '{self.robot.name}' has no posture '{name}' (known: {known})")
        return self.robot.postures[name][self.robot.q_index]

    def reference_frame_placement(self, fid: int, which: str):
        import pinocchio as pin

        q = self.initial_q if which == "initial" else self.final_q
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        return self._data.oMf[fid].copy()
