"""Closed-form inverse kinematics of a 6-joint leg, to close a second ground contact exactly.

With both feet on the ground, the base follows from the support foot and the other foot must stay
where it is. Closure equalities at constraint points (6 per point) are nearly dependent: the foot
pose along the motion is a smooth function sampled more densely than the splines can vary, so their
Jacobian is rank deficient (Talos throw and lift at the default guess: 96 of 150 singular values
below 1e-8 of the largest, `benchmarks/kkt.py --closure`) and IPOPT crawls. Computing the closing leg's joints from the base pose instead removes the rows
and holds the foot still between points too.

The leg must have the usual humanoid geometry (Talos, HRP-2, ...): from the hip, revolute joints
about z, x, y whose axes meet at the hip point, a knee about y below it, an ankle about y then x
whose axes meet at the ankle point, straight thigh and shank along -z at the zero posture. `leg_chain`
checks that on the kinematic tree and says which condition fails.

The formulas work on casadi SX (and DM/floats) alike; `motionopt.physics.numeric.close_legs` is the
Pinocchio twin (Newton iterations on the foot placement) the results are verified against.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import spatial as sp
from .tree import REVOLUTE, KinematicTree

_TOL = 1e-9


@dataclass(frozen=True)
class LegChain:
    """The six leg joints (tree joint ids, hip first) closing the contact frame `frame_id`.

    parent: joint id the hip hangs from; hip: the hip joint's placement in it (R rows, p);
    thigh, shank: lengths [m]; foot: the contact frame's placement in the ankle roll joint (R, p).
    dofs: indices of the six joints in the joint vector qj."""

    frame_id: int
    joints: tuple[int, ...]
    dofs: tuple[int, ...]
    parent: int
    hip: tuple
    thigh: float
    shank: float
    foot: tuple


def _is_identity(R) -> bool:
    return bool(np.allclose(np.asarray(R, float), np.eye(3), atol=_TOL))


def _is_zero(p) -> bool:
    return bool(np.allclose(np.asarray(p, float), 0.0, atol=_TOL))


def revolute_chain(tree: KinematicTree, frame_id: int, axes: str, what: str, shape: str):
    """(joint ids, joints) of the last len(axes) joints above frame `frame_id`, each revolute
    about +axes[k] ('x', 'y' or 'z'), or ValueError naming the first that is not (`what`: "leg",
    "arm"; `shape`: the expected axes in words, for the message)."""
    path = tree.support_path(frame_id)
    name = tree.frames[frame_id].name
    below = [j for j in path if tree.joints[j].dof >= 0]
    if len(below) < len(axes):
        raise ValueError(f"frame '{name}' hangs below {len(below)} joints of the base; a closed-form "
                         f"{what} needs {len(axes)} ({shape})")
    ids = path[-len(axes):]
    joints = [tree.joints[j] for j in ids]
    for j, want in zip(joints, axes):
        axis = "xyz".index(want)
        if j.kind != REVOLUTE or j.axis_index != axis or j.axis[axis] != 1.0:
            raise ValueError(f"joint '{j.name}' of the {what} of '{name}' must turn about +{want} "
                             f"({shape})")
    return ids, joints


def leg_chain(tree: KinematicTree, frame_id: int) -> LegChain:
    """The leg closing frame `frame_id`, or ValueError saying why its geometry has no closed form."""
    name = tree.frames[frame_id].name
    ids, joints = revolute_chain(tree, frame_id, "zxyyyx", "leg", "hip z, x, y; knee y; ankle y, x")
    for j in joints[1:]:
        if not _is_identity(j.placement[0]):
            raise ValueError(f"joint '{j.name}' of the leg of '{name}' is rotated in its parent")
    for k in (1, 2, 5):
        if not _is_zero(joints[k].placement[1]):
            raise ValueError(f"joint '{joints[k].name}' of the leg of '{name}' is offset from the "
                             "previous one: hip and ankle axes must meet")
    lengths = []
    for k in (3, 4):
        p = np.asarray(joints[k].placement[1], float)
        if abs(p[0]) > _TOL or abs(p[1]) > _TOL or p[2] >= 0:
            raise ValueError(f"joint '{joints[k].name}' of the leg of '{name}' is not straight below "
                             "the previous one (offset along -z only)")
        lengths.append(-float(p[2]))
    return LegChain(frame_id=frame_id, joints=tuple(ids), dofs=tuple(j.dof for j in joints),
                    parent=joints[0].parent, hip=joints[0].placement, thigh=lengths[0],
                    shank=lengths[1], foot=tree.frames[frame_id].placement)


def leg_angles(chain: LegChain, parent_R, parent_p, target_R, target_p):
    """The six joint angles (hip yaw, roll, pitch, knee, ankle pitch, roll) that put the contact
    frame at the world placement (target_R, target_p), the hip's parent joint being at
    (parent_R, parent_p): casadi SX/DM or numpy arrays. casadi column (6,); knee bent forward
    (>= 0)."""
    Rp, pp = parent_R, parent_p
    R1, t1 = ca.DM(chain.hip[0]), ca.DM(chain.hip[1])
    Rh = ca.mtimes(Rp, R1)
    hip = pp + ca.mtimes(Rp, t1)
    FR, Fp = ca.DM(chain.foot[0]), ca.DM(chain.foot[1])
    Rt, pt = target_R, target_p
    R6 = ca.mtimes(Rt, FR.T)            # ankle frame (after both ankle joints)
    p6 = pt - ca.mtimes(R6, Fp)
    p = ca.mtimes(Rh.T, p6 - hip)       # ankle in the hip frame
    Rf = ca.mtimes(Rh.T, R6)
    r = -ca.mtimes(Rf.T, p)             # hip seen from the ankle, in the foot frame
    a, b = chain.thigh, chain.shank
    c4 = (ca.sumsqr(p) - a * a - b * b) / (2 * a * b)
    q4 = ca.acos(c4)
    q6 = ca.atan2(r[1], r[2])
    # pitch of the hip->ankle vector: thigh+shank bend (q4) and the total pitch (q3+q4+q5)
    phi = ca.atan2(b * ca.sin(q4), a + b * c4) - ca.atan2(r[0], ca.sqrt(r[1] ** 2 + r[2] ** 2))
    q5 = phi - q4
    # Rz(q1) Rx(q2) Ry(q3) = Rf Rx(q6)^T Ry(q4 + q5)^T
    c6, s6, cp, spp = ca.cos(q6), ca.sin(q6), ca.cos(phi), ca.sin(phi)
    Rx_t = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c6, s6), ca.horzcat(0, -s6, c6))
    Ry_t = ca.vertcat(ca.horzcat(cp, 0, -spp), ca.horzcat(0, 1, 0), ca.horzcat(spp, 0, cp))
    M = ca.mtimes(ca.mtimes(Rf, Rx_t), Ry_t)
    q1 = ca.atan2(-M[0, 1], M[1, 1])
    q2 = ca.atan2(M[2, 1], ca.sqrt(M[0, 1] ** 2 + M[1, 1] ** 2))
    q3 = ca.atan2(-M[2, 0], M[2, 2])
    return ca.vertcat(q1, q2, q3, q4, q5, q6)


def parent_placement(tree: KinematicTree, chain: LegChain, base_M, qj):
    """World placement (R, p) of the joint the hip hangs from, given the base and the joints."""
    from .rnea import _dof, _pack_se3, _kind
    from .joints import JointMotion, local_placement

    kind = _kind(base_M[0], base_M[1], qj)
    qj = _dof(tree, qj)
    M = (sp.matrix3(base_M[0]), sp.elements(base_M[1], 3))
    for jid in tree.joint_path(chain.parent):
        joint = tree.joints[jid]
        if joint.dof < 0:
            continue  # the free-flyer: base_M already places it
        M = sp.l_compose(M, local_placement(joint, JointMotion(joint, qj[joint.dof])))
    return _pack_se3(kind, M)
