"""Recursive Newton-Euler inverse dynamics and the kinematics around it, in Pinocchio's conventions.

Everything is computed in local joint frames, like Pinocchio: the base twist and acceleration are
in the base frame, gravity enters as the universe's acceleration -g, and external wrenches are what
the environment applies to the robot, each given in its frame at the frame origin:
    tau = M(q) a + h(q, v) - sum_f J_f(q)^T f       (J_f the LOCAL frame Jacobian).

Inputs may be numpy arrays (numeric results, numpy out), CasADi SX (SX out) or lists of scalars.
Shapes: q (nq,), v and a (nv,), qj/vj/aj (n_dof,) the 1-dof joint coordinates in Pinocchio order,
placements (R (3, 3), p (3,)) with x_parent = R x_child + p, motions and wrenches (6,) linear first.
Units: SI (m, rad, kg, N, N m).
"""

from __future__ import annotations

from typing import NamedTuple

from . import spatial as sp
from .joints import (JointMotion, local_placement, parent_act_force, parent_act_inv_motion,
                     parent_act_motion)
from .tree import FREE_FLYER, KinematicTree

_ZERO6 = (0.0,) * 6
_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


class Kinematics(NamedTuple):
    """Per joint (index = joint id, 0 the universe): world placement oMi, local twist v, local
    spatial acceleration a (gravity not included)."""

    oMi: list
    v: list
    a: list


# ---------------------------------------------------------------------------------------------
# List-level passes.

def _add6(x, y):
    return [x[i] + y[i] for i in range(6)]


def _sub6(x, y):
    return [x[i] - y[i] for i in range(6)]


def _identity():
    return [list(r) for r in _IDENTITY], [0.0, 0.0, 0.0]


def _split_q(tree: KinematicTree, q, v=None, a=None):
    """(base_M, base_v, base_a, qj, vj, aj) from Pinocchio's q, v, a (lists of scalars)."""
    if tree.floating:
        base_M = (sp.l_quat_rotation(*q[3:7]), list(q[:3]))
        return (base_M, None if v is None else v[:6], None if a is None else a[:6],
                q[7:], None if v is None else v[6:], None if a is None else a[6:])
    return None, None, None, q, v, a


def _forward(tree, base_M, base_v, base_a, qj, vj=None, aj=None, *, a0=None, joints=None,
             placements=True):
    """Forward pass over `joints` (default all, in topological order).

    Returns lists oMi, v, a, jm (JointMotion per joint). `a0` is the universe's acceleration in
    world axes ((-g, 0) for dynamics, None for kinematics). Velocities are skipped when vj is None,
    accelerations when aj is None.
    """
    n = tree.njoints
    oMi, vel, acc, jms = [None] * n, [None] * n, [None] * n, [None] * n
    oMi[0] = _identity()
    vel[0] = list(_ZERO6)
    acc[0] = list(a0) if a0 is not None else list(_ZERO6)
    for jid in (joints if joints is not None else range(1, n)):
        joint = tree.joints[jid]
        parent = joint.parent
        if joint.kind == FREE_FLYER:
            oMi[jid] = base_M
            if vj is not None:
                vel[jid] = list(base_v)
                if aj is not None:
                    acc[jid] = list(base_a) if a0 is None else \
                        _add6(base_a, sp.l_act_inv_motion(base_M, acc[0]))
            continue
        jm = JointMotion(joint, qj[joint.dof])
        jms[jid] = jm
        if placements:
            oMi[jid] = sp.l_compose(oMi[parent], local_placement(joint, jm))
        if vj is not None:
            s_qd = jm.motion(vj[joint.dof])
            vel[jid] = _add6(parent_act_inv_motion(joint, jm, vel[parent]), s_qd)
            if aj is not None:
                acc[jid] = _add6(_add6(parent_act_inv_motion(joint, jm, acc[parent]),
                                       jm.motion(aj[joint.dof])),
                                 sp.l_motion_cross(vel[jid], s_qd))
    return oMi, vel, acc, jms


def _inertia_times(joint, m):
    """Spatial inertia of a joint's body times a motion: (mass (v - c x w), I_c w + c x f)."""
    c = list(joint.com)
    lin = sp.scale3(joint.mass, sp.sub3(m[:3], sp.cross3(c, m[3:])))
    return lin + sp.add3(sp.rot(joint.inertia, m[3:]), sp.cross3(c, lin))


def _joint_wrenches(tree, fext):
    """External wrenches per joint (in the joint frame) from {frame_id: wrench in the frame}."""
    out = {}
    for fid, wrench in (fext or {}).items():
        frame = tree.frames[int(fid)]
        w = sp.l_act_force(frame.placement, sp.elements(wrench, 6))
        j = frame.parent_joint
        out[j] = _add6(out[j], w) if j in out else w
    return out


def _backward(tree, vel, acc, jms, fext_joint):
    """Backward pass: body wrenches, generalised forces (nv list)."""
    n = tree.njoints
    f = [None] * n
    for jid in range(1, n):
        joint = tree.joints[jid]
        h = _inertia_times(joint, vel[jid])
        f[jid] = _add6(_inertia_times(joint, acc[jid]), sp.l_force_cross(vel[jid], h))
        if jid in fext_joint:
            f[jid] = _sub6(f[jid], fext_joint[jid])
    tau = [0.0] * tree.nv
    for jid in range(n - 1, 0, -1):
        joint = tree.joints[jid]
        if joint.kind == FREE_FLYER:
            tau[0:6] = f[jid]
            continue
        jm = jms[jid]
        tau[joint.idx_v] = jm.project(f[jid])
        if joint.parent > 0:
            f[joint.parent] = _add6(f[joint.parent], parent_act_force(joint, jm, f[jid]))
    return tau


def _gravity_a0(tree, gravity):
    g = sp.elements(gravity, 3) if gravity is not None else list(tree.gravity)
    return [-g[0], -g[1], -g[2], 0.0, 0.0, 0.0]


def _base_in(tree, base_M, base_v, base_a):
    if not tree.floating:
        return None, None, None
    M = (sp.matrix3(base_M[0]), sp.elements(base_M[1], 3))
    v = sp.elements(base_v, 6) if base_v is not None else list(_ZERO6)
    a = sp.elements(base_a, 6) if base_a is not None else list(_ZERO6)
    return M, v, a


def _dof(tree, x):
    return None if x is None else sp.elements(x, tree.n_dof)


def _pack_se3(kind, M):
    return sp.pack3x3(kind, M[0]), sp.pack(kind, M[1])


def _kind(*xs):
    return sp.kind_of(*[x for x in xs if x is not None])


# ---------------------------------------------------------------------------------------------
# Inverse dynamics.

def forward_pass(tree: KinematicTree, base_M, base_v, base_a, qj, vj, aj) -> Kinematics:
    """World placements, local twists and local spatial accelerations (no gravity) of every joint.

    base_M (R, p), base_v (6,), base_a (6,): the free-flyer's pose, local twist and acceleration
    (ignored, may be None, for a fixed-base tree). qj, vj, aj: (n_dof,). Entry 0 is the universe.
    """
    kind = _kind(base_M, base_v, base_a, qj, vj, aj)
    M, bv, ba = _base_in(tree, base_M, base_v, base_a)
    oMi, vel, acc, _ = _forward(tree, M, bv, ba, _dof(tree, qj), _dof(tree, vj), _dof(tree, aj))
    return Kinematics([_pack_se3(kind, m) for m in oMi], [sp.pack(kind, x) for x in vel],
                      [sp.pack(kind, x) for x in acc])


def rnea_from_base(tree: KinematicTree, base_M, base_v, base_a, qj, vj, aj, fext=None,
                   gravity=None):
    """Generalised forces tau (nv,) with the base state given directly (see `forward_pass`).

    fext: {frame_id: wrench (6,) in that frame at its origin} applied by the environment.
    gravity: (3,) world gravity [m/s^2], default the model's.
    """
    kind = _kind(base_M, base_v, base_a, qj, vj, aj, *(fext or {}).values())
    M, bv, ba = _base_in(tree, base_M, base_v, base_a)
    _, vel, acc, jms = _forward(tree, M, bv, ba, _dof(tree, qj), _dof(tree, vj), _dof(tree, aj),
                                a0=_gravity_a0(tree, gravity), placements=False)
    return sp.pack(kind, _backward(tree, vel, acc, jms, _joint_wrenches(tree, fext)))


def rnea(tree: KinematicTree, q, v, a, fext=None, gravity=None):
    """Pinocchio's rnea: tau (nv,) from q (nq,), v (nv,), a (nv,); fext as in `rnea_from_base`.

    The quaternion is used as given, not normalised (Eigen's rotation formula).
    """
    kind = _kind(q, v, a, *(fext or {}).values())
    base_M, bv, ba, qj, vj, aj = _split_q(tree, sp.elements(q, tree.nq), sp.elements(v, tree.nv),
                                          sp.elements(a, tree.nv))
    _, vel, acc, jms = _forward(tree, base_M, bv, ba, qj, vj, aj, a0=_gravity_a0(tree, gravity),
                                placements=False)
    return sp.pack(kind, _backward(tree, vel, acc, jms, _joint_wrenches(tree, fext)))


# ---------------------------------------------------------------------------------------------
# Frames and centre of mass (only the frame's support chain is evaluated).

def _frame_state(tree, frame_id, base_M, base_v, base_a, qj, vj, aj):
    path = tree.support_path(frame_id)
    oMi, vel, acc, _ = _forward(tree, base_M, base_v, base_a, qj, vj, aj, joints=path)
    return tree.frames[frame_id], oMi, vel, acc


def _express(frame, oMi, m, reference):
    """A joint-frame motion at the frame: LOCAL or LOCAL_WORLD_ALIGNED."""
    j = frame.parent_joint
    if reference == "local":
        return sp.l_act_inv_motion(frame.placement, m)
    if reference == "world_aligned":
        R = oMi[j][0]
        lin = sp.sub3(m[:3], sp.cross3(list(frame.placement[1]), m[3:]))
        return sp.rot(R, lin) + sp.rot(R, m[3:])
    raise ValueError(f"reference must be 'local' or 'world_aligned', got {reference!r}")


def frame_placement_from_base(tree, base_M, qj, frame_id):
    """World placement (R (3, 3), p (3,)) of a frame, from the base pose and joint coordinates."""
    kind = _kind(base_M, qj)
    M, _, _ = _base_in(tree, base_M, None, None)
    frame, oMi, _, _ = _frame_state(tree, frame_id, M, None, None, _dof(tree, qj), None, None)
    return _pack_se3(kind, sp.l_compose(oMi[frame.parent_joint], frame.placement))


def frame_placement(tree, q, frame_id):
    """World placement (R (3, 3), p (3,)) of frame `frame_id` at configuration q (nq,)."""
    base_M, _, _, qj, _, _ = _split_q(tree, sp.elements(q, tree.nq))
    frame, oMi, _, _ = _frame_state(tree, frame_id, base_M, None, None, qj, None, None)
    return _pack_se3(_kind(q), sp.l_compose(oMi[frame.parent_joint], frame.placement))


def frame_velocity_from_base(tree, base_M, base_v, qj, vj, frame_id, reference="local"):
    """Twist (6,) of a frame from the base state; reference 'local' or 'world_aligned'."""
    kind = _kind(base_M, base_v, qj, vj)
    M, bv, _ = _base_in(tree, base_M, base_v, None)
    frame, oMi, vel, _ = _frame_state(tree, frame_id, M, bv, None, _dof(tree, qj), _dof(tree, vj),
                                      None)
    return sp.pack(kind, _express(frame, oMi, vel[frame.parent_joint], reference))


def frame_velocity(tree, q, v, frame_id, reference="local"):
    """Twist (6,) of frame `frame_id`, as pin.getFrameVelocity with LOCAL or LOCAL_WORLD_ALIGNED."""
    base_M, bv, _, qj, vj, _ = _split_q(tree, sp.elements(q, tree.nq), sp.elements(v, tree.nv))
    frame, oMi, vel, _ = _frame_state(tree, frame_id, base_M, bv, None, qj, vj, None)
    return sp.pack(_kind(q, v), _express(frame, oMi, vel[frame.parent_joint], reference))


def frame_acceleration(tree, q, v, a, frame_id, reference="local"):
    """Spatial acceleration (6,) of a frame (no gravity), as pin.getFrameAcceleration."""
    base_M, bv, ba, qj, vj, aj = _split_q(tree, sp.elements(q, tree.nq), sp.elements(v, tree.nv),
                                          sp.elements(a, tree.nv))
    frame, oMi, _, acc = _frame_state(tree, frame_id, base_M, bv, ba, qj, vj, aj)
    return sp.pack(_kind(q, v, a), _express(frame, oMi, acc[frame.parent_joint], reference))


def _com(tree, oMi):
    total = tree.total_mass
    acc = [0.0, 0.0, 0.0]
    for joint in tree.joints:
        if joint.mass == 0.0 or oMi[joint.id] is None:
            continue
        R, p = oMi[joint.id]
        acc = sp.add3(acc, sp.scale3(joint.mass, sp.add3(sp.rot(R, list(joint.com)), p)))
    return sp.scale3(1.0 / total, acc)


def center_of_mass_from_base(tree, base_M, qj):
    """Centre of mass (3,) [m] in the world from the base pose and joint coordinates."""
    M, _, _ = _base_in(tree, base_M, None, None)
    oMi, _, _, _ = _forward(tree, M, None, None, _dof(tree, qj))
    return sp.pack(_kind(base_M, qj), _com(tree, oMi))


def center_of_mass(tree, q):
    """Centre of mass (3,) [m] in the world at configuration q (nq,), as pin.centerOfMass."""
    base_M, _, _, qj, _, _ = _split_q(tree, sp.elements(q, tree.nq))
    oMi, _, _, _ = _forward(tree, base_M, None, None, qj)
    return sp.pack(_kind(q), _com(tree, oMi))


def frame_jacobian_transpose_times(tree, q, frame_id, wrench):
    """J_f(q)^T w (nv,) for a wrench w (6,) in frame `frame_id` (LOCAL Jacobian convention).

    Only the joint coordinates matter (the local Jacobian does not depend on the base pose).
    """
    kind = _kind(q, wrench)
    qs = sp.elements(q, tree.nq)
    qj = qs[7:] if tree.floating else qs
    return sp.pack(kind, _jacobian_transpose_times(tree, qj, frame_id, sp.elements(wrench, 6)))


def _jacobian_transpose_times(tree, qj, frame_id, wrench):
    frame = tree.frames[frame_id]
    f = sp.l_act_force(frame.placement, wrench)
    tau = [0.0] * tree.nv
    for jid in reversed(tree.support_path(frame_id)):
        joint = tree.joints[jid]
        if joint.kind == FREE_FLYER:
            tau[0:6] = f
            break
        jm = JointMotion(joint, qj[joint.dof])
        tau[joint.idx_v] = jm.project(f)
        f = parent_act_force(joint, jm, f)
    return tau


# ---------------------------------------------------------------------------------------------
# Floating base from a support frame.

def _frame_in_base(tree, frame_id, qj):
    """bMf and the JointMotion of each chain joint (root excluded), as lists."""
    frame = tree.frames[frame_id]
    M = ([list(r) for r in frame.placement[0]], list(frame.placement[1]))
    chain = []
    for jid in reversed(tree.support_path(frame_id)):
        joint = tree.joints[jid]
        if joint.kind == FREE_FLYER:
            break
        jm = JointMotion(joint, qj[joint.dof])
        chain.append((joint, jm))
        M = sp.l_compose(local_placement(joint, jm), M)
    return M, chain


def frame_in_base(tree, frame_id, qj):
    """Placement bMf (R, p) of frame `frame_id` in the root joint frame (base) for joints qj."""
    _require_floating(tree)
    M, _ = _frame_in_base(tree, frame_id, _dof(tree, qj))
    return _pack_se3(_kind(qj), M)


def support_base_state(tree, frame_id, oMf, qj, vj, aj, with_frame_in_base=False):
    """Free-flyer state that holds frame `frame_id` still at world placement oMf.

    Returns (base_M (R, p), base_v (6,), base_a (6,)): the base pose oMf * bMf(qj)^-1, and the local
    base twist and spatial acceleration for which the frame has zero twist and zero spatial
    acceleration, given the joint trajectory (qj, vj, aj). The chain is walked from the frame up to
    the base: v_parent = X (v_child - S qd), a_parent = X (a_child - S qdd - v_child x S qd).
    With `with_frame_in_base`, bMf is appended to the tuple (for `support_wrench`).
    """
    _require_floating(tree)
    kind = _kind(oMf, qj, vj, aj)
    qj, vj, aj = _dof(tree, qj), _dof(tree, vj), _dof(tree, aj)
    bMf, chain = _frame_in_base(tree, frame_id, qj)
    v = list(_ZERO6)  # the frame's twist and acceleration: zero in any frame
    a = list(_ZERO6)
    for joint, jm in chain:  # from the frame's joint up to the first joint below the base
        s_qd = jm.motion(vj[joint.dof])
        a = parent_act_motion(joint, jm, _sub6(_sub6(a, jm.motion(aj[joint.dof])),
                                               sp.l_motion_cross(v, s_qd)))
        v = parent_act_motion(joint, jm, _sub6(v, s_qd))
    oMf_l = (sp.matrix3(oMf[0]), sp.elements(oMf[1], 3))
    base_M = sp.l_compose(oMf_l, sp.l_inverse(bMf))
    out = (_pack_se3(kind, base_M), sp.pack(kind, v), sp.pack(kind, a))
    return out + (_pack_se3(kind, bMf),) if with_frame_in_base else out


def support_wrench(tree, frame_id, base_M_f, tau_base_rows, qj=None):
    """Wrench (6,) at frame `frame_id`, in that frame, whose J_f^T balances the 6 base rows.

    The base rows of J_f^T f are bMf.act(f), so f = bMf^-1 . tau_base_rows (force action). Pass
    base_M_f = bMf (R, p) (e.g. from `support_base_state(..., with_frame_in_base=True)`), or None
    and the joint coordinates qj to compute it. With fext = {frame_id: f}, rnea's base rows vanish.
    """
    _require_floating(tree)
    if base_M_f is None:
        if qj is None:
            raise ValueError("support_wrench needs base_M_f or qj")
        base_M_f = frame_in_base(tree, frame_id, qj)
    kind = _kind(base_M_f, tau_base_rows)
    M = (sp.matrix3(base_M_f[0]), sp.elements(base_M_f[1], 3))
    return sp.pack(kind, sp.l_act_inv_force(M, sp.elements(tau_base_rows, 6)))


def _require_floating(tree):
    if not tree.floating:
        raise ValueError("this function needs a free-flyer base")
