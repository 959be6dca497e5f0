"""Immutable robot description: the reduced Pinocchio model plus actuator and contact data.

A `RobotModel` is a value: stages read it and never write into it (Crocoddyl's model/data split);
anything an evaluation needs to scribble on lives in a `pinocchio.Data` made with `new_data()`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.yamlio import Section


@dataclass(frozen=True)
class Sole:
    """Contact rectangle in the contact frame (paper eq. 6), metres.

    The contact frame's z axis is the surface normal; `z_surf` is the distance along it from the
    surface to the frame origin (0 when the frame lies on the sole).
    """

    x_neg: float
    x_pos: float
    y_neg: float
    y_pos: float
    z_surf: float = 0.0

    CORNERS = ("front_left", "front_right", "back_left", "back_right")  # +x front, +y left

    def corners(self) -> np.ndarray:
        """(4, 3) corners in the contact frame, in `CORNERS` order, on the sole surface (z_surf
        below the frame origin): the one place they are built, so that the optimizer's rows, the
        reports, the simulation's metrics and the dashboard agree on where the sole is."""
        return np.array([[x, y, -self.z_surf] for x in (self.x_pos, -self.x_neg)
                         for y in (self.y_pos, -self.y_neg)])


@dataclass(frozen=True)
class Contact:
    """A body that can touch the ground: its frame, its sole and its friction coefficient."""

    name: str
    frame: str
    frame_id: int
    sole: Sole
    mu: float


@dataclass(frozen=True)
class Grasp:
    """A second hand holding a rigid object that the first hand carries (a closed chain).

    `frame` (id `frame_id`): the second hand's frame; `object_frame` (id `object_frame_id`): the
    frame on the first hand's body where the second hand holds the object (they coincide while
    the grasp holds). A grasp wrench w (the object on the second hand, in its frame) acts at
    `frame` and, reversed, at `object_frame`: internal, it cancels in the total wrench."""

    name: str
    frame: str
    frame_id: int
    object_frame: str
    object_frame_id: int


@dataclass(frozen=True)
class Actuators:
    """Per actuated joint parameters, arrays of shape (n_joints,) in `RobotModel.joint_names` order.

    u_v: viscous friction [N m s/rad]; u_d: dry friction [N m]; R: winding resistance [ohm];
    K_em: joint-side torque constant [N m/A]; u_max: stall torque [N m]; qd_max: no-load speed [rad/s].
    """

    u_v: np.ndarray
    u_d: np.ndarray
    R: np.ndarray
    K_em: np.ndarray
    u_max: np.ndarray
    qd_max: np.ndarray

    FIELDS = ("u_v", "u_d", "R", "K_em", "u_max", "qd_max")


@dataclass(frozen=True)
class RobotModel:
    """A loaded robot: Pinocchio model (locked joints removed) and the data motionopt adds to it.

    `joint_names` are the actuated 1-dof joints in Pinocchio's order; joint j has configuration
    index `q_index[j]` and velocity index `v_index[j]`. With a free-flyer base the first 7 entries of
    q are the base position and quaternion (x, y, z, w) and the first 6 of v its local twist.
    """

    name: str
    source: Path
    urdf: Path
    package_dirs: tuple[str, ...]
    model: object  # pinocchio.Model
    floating_base: bool
    joint_names: tuple[str, ...]
    q_index: np.ndarray
    v_index: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    actuators: Actuators
    contacts: dict[str, Contact]
    locked_joints: dict[str, float]
    postures: dict[str, np.ndarray] = field(default_factory=dict)
    grasps: dict[str, Grasp] = field(default_factory=dict)  # a carried object's closed chains
    # what robot.yaml says beyond the model, so that no stage re-reads the file:
    srdf: Path | None = None  # the SRDF it names, resolved and checked by the loader
    joint_types: tuple[str | None, ...] = ()  # actuator type of each joint (None: untyped)
    controller: Section = field(default_factory=Section)  # its `controller:`, for simulate

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def total_mass(self) -> float:
        return float(sum(inertia.mass for inertia in self.model.inertias))

    @property
    def joint_units(self) -> dict[str, str]:
        """Joint name -> unit of its position: "m" for a prismatic joint, "rad" for a revolute one."""
        from ..dynamics.tree import PRISMATIC, joint_kind

        return {name: "m" if joint_kind(self.model.joints[self.model.getJointId(name)].shortname()) == PRISMATIC
                else "rad" for name in self.joint_names}

    def new_data(self):
        """A fresh Pinocchio workspace for numeric evaluations."""
        return self.model.createData()

    def joint_index(self, name: str) -> int:
        """Index of an actuated joint in `joint_names`, or UserError naming the unknown joint."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            from ..core.errors import UserError, did_you_mean

            extra = did_you_mean(name, self.joint_names)
            raise UserError(f"unknown joint '{name}' for robot '{self.name}'{extra}") from None

    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of a frame name, or UserError naming the unknown frame."""
        if self.model.existFrame(name):
            return int(self.model.getFrameId(name))
        from ..core.errors import UserError, did_you_mean

        names = [f.name for f in self.model.frames]
        extra = did_you_mean(name, names)
        raise UserError(f"unknown frame '{name}' for robot '{self.name}'{extra}")

    def configuration(self, joint_values: np.ndarray, base=None) -> np.ndarray:
        """Full Pinocchio configuration from actuated joint values (and base pose x,y,z,qx,qy,qz,qw)."""
        import pinocchio as pin

        q = pin.neutral(self.model)
        q[self.q_index] = joint_values
        if self.floating_base and base is not None:
            q[:7] = base
        return q
