"""The physical setup of one motion: robot (with carried masses), contacts, friction, world frame.

Resolved once from the study and the robot; everything symbolic or numeric downstream reads it.
The world frame is where the initial posture puts the robot with its support contact on the
ground: the support frame's placement is the fixed `support_placement`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.robot import RobotModel


@dataclass(frozen=True)
class MotionSetup:
    """robot: the (mass-augmented) RobotModel. support: the contact the base follows from (None for
    a fixed base). extra_contacts: further contacts fixed to the ground, with B-spline wrenches,
    held by closure equalities or, when in `closed_legs`, by computing their leg's joints (closed-form
    IK from the base: exact between points too). support_placement / contact_placements: their fixed world placements
    (pinocchio.SE3). friction / c_r: joint friction of eq. 4. wrench_scale: the decision variables of
    extra-contact wrenches are wrench / wrench_scale, so they are O(1) like the joint angles."""

    robot: RobotModel
    support: str | None
    extra_contacts: tuple[str, ...]
    support_placement: object
    contact_placements: dict
    friction: bool
    c_r: float
    wrench_scale: float = 1.0  # N: extra-contact wrench variables are in units of the robot's weight
    closed_legs: tuple = ()    # (contact, dynamics.leg_ik.LegChain): extra contacts closed by leg IK
    closed_arms: tuple = ()    # (grasp name, dynamics.arm_ik.ArmChain, guess dof): second hands
    #                            on a carried object, their arm computed from the first hand
    phases: object = None      # problem.phases.ContactPhases of a contact sequence, else None

    @property
    def driven_dofs(self) -> tuple[int, ...]:
        """Joint indices computed from the others (closing legs and arms), not free splines."""
        return (tuple(d for _, chain in self.closed_legs for d in chain.dofs)
                + tuple(d for _, chain, _ in self.closed_arms for d in chain.driven))

    @property
    def grasps(self) -> tuple[str, ...]:
        return tuple(name for name, _, _ in self.closed_arms)

    @property
    def wrench_names(self) -> tuple[str, ...]:
        """Every wrench with spline variables: extra contacts, then grasps of a carried object."""
        return self.extra_contacts + self.grasps

    @property
    def closed_contacts(self) -> tuple[str, ...]:
        return tuple(c for c, _ in self.closed_legs)

    @property
    def contacts(self) -> tuple[str, ...]:
        return ((self.support,) if self.support else ()) + self.extra_contacts

    @property
    def phased_contacts(self) -> tuple[str, ...]:
        """Extra contacts active in some phases only (held by closure equalities there)."""
        return self.phases.phased if self.phases is not None else ()

    @property
    def always_contacts(self) -> tuple[str, ...]:
        """The contacts on the ground for the whole motion."""
        return tuple(c for c in self.contacts if c not in self.phased_contacts)


def world_placements(robot: RobotModel, posture_q: np.ndarray, contacts: tuple[str, ...]):
    """World placements of the contact frames at a full configuration, shifted so the first contact
    sits on z = 0 (its sole surface) with the posture's heading."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, posture_q)
    out = {c: data.oMf[robot.contacts[c].frame_id].copy() for c in contacts}
    if contacts:
        first = robot.contacts[contacts[0]]
        ground = out[contacts[0]].translation[2] - first.sole.z_surf
        for c in out:
            out[c].translation = out[c].translation - np.array([0.0, 0.0, ground])
    return out
