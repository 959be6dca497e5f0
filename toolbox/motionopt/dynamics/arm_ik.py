"""Inverse kinematics of a 7-joint arm holding an object with the other hand (closed chain).

When both hands hold one rigid object, the second hand must keep its placement relative to the
first for the whole motion. As for a second foot (`leg_ik`), the second arm's joints are computed
from the rest of the robot instead of being splines with closure equalities, so the grasp holds
between points too. The arm must have the geometry of Talos' (and HRP-2-like) arms: from the
shoulder, revolute joints about z, x, z (the last two meeting at the shoulder point, offset from
the first axis), an elbow about y, and a spherical wrist z, x, y; every joint frame unrotated.

The upper-arm roll (the third joint) stays a free spline: it resolves the arm's redundancy, and
with it the wrist position fixes the other three shoulder/elbow angles without the singularity
that fixing the first joint has at a hanging arm (two joints then move the wrist the same way).
The wrist position gives one scalar equation in the elbow angle, solved by a few Newton steps
from a guess (the mirror arm's elbow for symmetric grasps); then the shoulder angles and the
wrist (z-x-y angles) follow in closed form. The formulas work on casadi SX and DM alike;
`motionopt.physics.numeric.close_chains` is the Pinocchio twin the results are verified against.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .leg_ik import _TOL, _is_identity, _is_zero, revolute_chain
from .tree import KinematicTree

NEWTON_STEPS = 5
ELBOW_MARGIN = 0.05  # rad: the elbow stays this bent (the wrist-distance equation is flat straight)


@dataclass(frozen=True)
class ArmChain:
    """The seven arm joints (tree joint ids, shoulder first) closing the hand frame `frame_id`.

    parent: joint id the shoulder hangs from; shoulder: the first joint's placement in it (R, p);
    d2: second joint's offset from the first; a: elbow offset from the shoulder point; b: wrist
    offset from the elbow; hand: the hand frame's placement in the last joint (R, p);
    elbow_sign: which of the two elbow solutions (the one of the rest posture); dofs: indices in
    the joint vector; free: the dof index of the upper-arm roll (a spline, not computed)."""

    frame_id: int
    joints: tuple[int, ...]
    dofs: tuple[int, ...]
    parent: int
    shoulder: tuple
    d2: tuple
    a: tuple
    b: tuple
    hand: tuple
    branch: float = -1.0
    side: float = -1.0   # the elbow bends below (-1) or above (+1) its straight angle

    @property
    def straight(self) -> float:
        """The elbow angle [rad] at which the arm is straight (wrist farthest from the shoulder
        point): the wrist-distance equation is flat there, and past it the elbow bends the other
        way. Keep the elbow on one side, away from it (joint limits of closing arms)."""
        ax, _, az = self.a
        bx, _, bz = self.b
        return float(np.arctan2(ax * bz - az * bx, ax * bx + az * bz))

    @property
    def free(self) -> int:
        return self.dofs[2]

    @property
    def driven(self) -> tuple[int, ...]:
        return tuple(d for k, d in enumerate(self.dofs) if k != 2)


def arm_chain(tree: KinematicTree, frame_id: int) -> ArmChain:
    """The arm closing frame `frame_id`, or ValueError saying why its geometry does not fit."""
    name = tree.frames[frame_id].name
    ids, joints = revolute_chain(tree, frame_id, "zxzyzxy", "arm", "shoulder z, x, z; elbow y; wrist z, x, y")
    for j in joints:
        if not _is_identity(j.placement[0]):
            raise ValueError(f"joint '{j.name}' of the arm of '{name}' is rotated in its parent")
    for k in (2, 5, 6):
        if not _is_zero(joints[k].placement[1]):
            raise ValueError(f"joint '{joints[k].name}' of the arm of '{name}' is offset from the "
                             "previous one: the shoulder's last two and the wrist's axes must meet")
    for k in (3, 4):
        if abs(float(joints[k].placement[1][1])) > _TOL:
            raise ValueError(f"joint '{joints[k].name}' of the arm of '{name}' is offset sideways "
                             "(elbow and wrist offsets must lie in the elbow's x-z plane)")
    return ArmChain(frame_id=frame_id, joints=tuple(ids), dofs=tuple(j.dof for j in joints),
                    parent=joints[0].parent, shoulder=joints[0].placement,
                    d2=tuple(float(v) for v in joints[1].placement[1]),
                    a=tuple(float(v) for v in joints[3].placement[1]),
                    b=tuple(float(v) for v in joints[4].placement[1]),
                    hand=tree.frames[frame_id].placement)


def placement_below(tree: KinematicTree, ancestor: int, frame_id: int, qj):
    """(R, p) of frame `frame_id` in the frame of joint `ancestor` (one of its ancestors), from
    the joints between them only: the second hand's target in its arm's parent frame depends on
    the first arm's joints, not on the base or the legs (smaller derivatives)."""
    from . import spatial as sp
    from .joints import JointMotion, local_placement
    from .rnea import _dof, _kind, _pack_se3

    kind = _kind(qj)
    qj = _dof(tree, qj)
    path = tree.support_path(frame_id)
    if ancestor not in path:
        raise ValueError(f"joint {ancestor} is not an ancestor of frame {frame_id}")
    M = (np.eye(3).tolist(), [0.0, 0.0, 0.0])
    for jid in path[path.index(ancestor) + 1:]:
        joint = tree.joints[jid]
        M = sp.l_compose(M, local_placement(joint, JointMotion(joint, qj[joint.dof])))
    frame = tree.frames[frame_id]
    M = sp.l_compose(M, ([list(r) for r in frame.placement[0]], list(frame.placement[1])))
    return _pack_se3(kind, M)


def _wrist_vector(chain: ArmChain, q4):
    """v(q4) = a + Ry(q4) b: the wrist from the shoulder point in the upper-arm frame (x, z)."""
    ax, _, az = chain.a
    bx, _, bz = chain.b
    c, s = ca.cos(q4), ca.sin(q4)
    return ax + bx * c + bz * s, az - bx * s + bz * c


def arm_angles(chain: ArmChain, parent_R, parent_p, target_R, target_p, q3, q4_guess):
    """The seven arm angles that put the hand frame at the world placement (target_R, target_p),
    the shoulder's parent joint being at (parent_R, parent_p), with the upper-arm roll q3 given:
    casadi column (7,) (q3 passed through). q4_guess starts the elbow's Newton steps."""
    Rs, ts = ca.DM(chain.shoulder[0]), ca.DM(chain.shoulder[1])
    R0 = ca.mtimes(parent_R, Rs)                   # the first joint's frame at q1 = 0
    S = parent_p + ca.mtimes(parent_R, ts)         # shoulder point on the first axis
    HR, Hp = ca.DM(chain.hand[0]), ca.DM(chain.hand[1])
    R7 = ca.mtimes(target_R, HR.T)                 # wrist frame (after the last joint)
    p7 = target_p - ca.mtimes(R7, Hp)
    D = ca.mtimes(R0.T, p7 - S)                    # wrist from the shoulder, first joint's frame
    d2x, d2y, d2z = chain.d2
    c3, s3 = ca.cos(q3), ca.sin(q3)
    rho2 = D[0] ** 2 + D[1] ** 2

    def residual(q4):
        # the wrist distance equation with the first joint eliminated (see module docstring)
        vx, vz = _wrist_vector(chain, q4)
        e1 = d2x + vx * c3
        y = chain.branch * ca.sqrt(ca.fmax(rho2 - e1 ** 2, 1e-12))
        return (y - d2y) ** 2 + (D[2] - d2z) ** 2 - (vx * s3) ** 2 - vz ** 2

    def on_side(q4):  # the elbow never crosses straight: past it lies the other solution
        edge = chain.straight + chain.side * 1e-3
        return ca.fmin(q4, edge) if chain.side < 0 else ca.fmax(q4, edge)

    q4 = on_side(q4_guess)
    for _ in range(NEWTON_STEPS):
        r_k = residual(q4)
        q4 = on_side(q4 - r_k / _d_residual(chain, D, c3, s3, rho2, q4))
    vx, vz = _wrist_vector(chain, q4)
    e1 = d2x + vx * c3
    y = chain.branch * ca.sqrt(ca.fmax(rho2 - e1 ** 2, 1e-12))
    c1 = (e1 * D[0] + y * D[1]) / rho2
    s1 = (e1 * D[1] - y * D[0]) / rho2
    q1 = ca.atan2(s1, c1)
    # the second joint turns (vx s3, vz) onto the wrist's (y - d2y, Dz - d2z) in the y-z plane
    my, mz = vx * s3, vz
    ty, tz = y - d2y, D[2] - d2z
    q2 = ca.atan2(my * tz - mz * ty, my * ty + mz * tz)
    R4 = ca.mtimes(ca.mtimes(ca.mtimes(ca.mtimes(R0, _rz(q1)), _rx(q2)), _rz(q3)), _ry(q4))
    W = ca.mtimes(R4.T, R7)                        # = Rz(q5) Rx(q6) Ry(q7)
    q6 = ca.asin(ca.fmin(ca.fmax(W[2, 1], -1.0), 1.0))
    q5 = ca.atan2(-W[0, 1], W[1, 1])
    q7 = ca.atan2(-W[2, 0], W[2, 2])
    return ca.vertcat(q1, q2, q3, q4, q5, q6, q7)


def _d_residual(chain, D, c3, s3, rho2, q4):
    """d residual / d q4, in closed form (the chain rule written out, so no symbolic Jacobian
    is built inside the Newton steps)."""
    ax, _, az = chain.a
    bx, _, bz = chain.b
    d2x, d2y, d2z = chain.d2
    c, s = ca.cos(q4), ca.sin(q4)
    vx, vz = ax + bx * c + bz * s, az - bx * s + bz * c
    dvx, dvz = -bx * s + bz * c, -bx * c - bz * s
    e1 = d2x + vx * c3
    root = ca.sqrt(ca.fmax(rho2 - e1 ** 2, 1e-12))
    y = chain.branch * root
    dy = chain.branch * (-e1 * c3 * dvx) / root
    return 2 * (y - d2y) * dy - 2 * vx * s3 * s3 * dvx - 2 * vz * dvz


def _rz(t):
    c, s = ca.cos(t), ca.sin(t)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _rx(t):
    c, s = ca.cos(t), ca.sin(t)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def _ry(t):
    c, s = ca.cos(t), ca.sin(t)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
