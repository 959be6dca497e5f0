"""Joint models: the motion of one 1-dof joint for a given coordinate, as list-level kernels.

A joint's placement in its parent is `Pl * J(q)`: the constant placement `Pl` of the tree, then
the joint motion J(q), a rotation about (or a translation along) a fixed unit axis. Applying J
directly, instead of forming the 3x3 products, is what keeps the SX graphs small: a rotation
about x applied to a vector costs 4 multiplications, its motion subspace S = (0, e_x) none.
"""

from __future__ import annotations

import math

from . import spatial as sp
from .tree import PRISMATIC, REVOLUTE


def _cos(x):
    return math.cos(x) if isinstance(x, (int, float)) else _casadi().cos(x)


def _sin(x):
    return math.sin(x) if isinstance(x, (int, float)) else _casadi().sin(x)


def _casadi():
    import casadi

    return casadi


class JointMotion:
    """J(q) of one revolute or prismatic joint at coordinate q (float or SX scalar)."""

    __slots__ = ("joint", "c", "s", "R", "t")

    def __init__(self, joint, q):
        self.joint = joint
        self.c = self.s = self.R = self.t = None
        if joint.kind == REVOLUTE:
            self.c = _cos(q)
            if joint.axis_index is not None:
                self.s = joint.axis[joint.axis_index] * _sin(q)  # +-1: angle about +e_k
            else:
                s = _sin(q)
                a = joint.axis
                k = 1.0 - self.c
                # Rodrigues: c I + s [a]x + (1 - c) a a^T
                self.R = [[(self.c if i == j else 0.0) + k * a[i] * a[j] + s * _levi(i, j, a)
                           for j in range(3)] for i in range(3)]
        elif joint.kind == PRISMATIC:
            self.t = sp.scale3(q, list(joint.axis))
        else:
            raise ValueError(f"joint '{joint.name}' ({joint.kind}) has no 1-dof motion")

    # Rotation of 3-vectors by the joint rotation (identity for a prismatic joint).
    def rotate(self, x):
        """R_J x."""
        if self.t is not None:
            return list(x)
        if self.R is not None:
            return sp.rot(self.R, x)
        k = self.joint.axis_index
        i, j = (k + 1) % 3, (k + 2) % 3
        out = [None, None, None]
        out[k] = x[k]
        out[i] = self.c * x[i] - self.s * x[j]
        out[j] = self.s * x[i] + self.c * x[j]
        return out

    def rotate_t(self, x):
        """R_J^T x."""
        if self.t is not None:
            return list(x)
        if self.R is not None:
            return sp.rot_t(self.R, x)
        k = self.joint.axis_index
        i, j = (k + 1) % 3, (k + 2) % 3
        out = [None, None, None]
        out[k] = x[k]
        out[i] = self.c * x[i] + self.s * x[j]
        out[j] = -self.s * x[i] + self.c * x[j]
        return out

    def rotation(self):
        """R_J as 3 rows."""
        columns = [self.rotate([1.0 if r == c else 0.0 for r in range(3)]) for c in range(3)]
        return sp.transpose3(columns)

    def translation(self):
        return list(self.t) if self.t is not None else [0.0, 0.0, 0.0]

    # Spatial actions of J alone.
    def act_inv_motion(self, m):
        """Motion in the joint's parent side -> joint frame (J.actInv)."""
        if self.t is not None:
            return sp.sub3(m[:3], sp.cross3(self.t, m[3:])) + list(m[3:])
        return self.rotate_t(m[:3]) + self.rotate_t(m[3:])

    def act_motion(self, m):
        """Motion in the joint frame -> parent side (J.act)."""
        if self.t is not None:
            return sp.add3(m[:3], sp.cross3(self.t, m[3:])) + list(m[3:])
        return self.rotate(m[:3]) + self.rotate(m[3:])

    def act_force(self, f):
        """Force in the joint frame -> parent side (J.act)."""
        if self.t is not None:
            return list(f[:3]) + sp.add3(f[3:], sp.cross3(self.t, f[:3]))
        return self.rotate(f[:3]) + self.rotate(f[3:])

    # Motion subspace S (6x1, constant in the joint frame).
    def motion(self, qd):
        """S qd as a 6-vector."""
        a = sp.scale3(qd, list(self.joint.axis))
        zero = [0.0, 0.0, 0.0]
        return (zero + a) if self.joint.kind == REVOLUTE else (a + zero)

    def project(self, f):
        """S^T f: the generalised force of a wrench f (6-vector in the joint frame)."""
        part = f[3:] if self.joint.kind == REVOLUTE else f[:3]
        return sp.dot3(list(self.joint.axis), part)


def _levi(i, j, a):
    """Entry (i, j) of [a]x."""
    if i == j:
        return 0.0
    k = 3 - i - j
    sign = 1.0 if (i, j) in ((2, 1), (0, 2), (1, 0)) else -1.0
    return sign * a[k]


def parent_act_inv_motion(joint, jm: JointMotion, m):
    """Motion of the parent joint frame -> this joint frame through Pl * J(q)."""
    return jm.act_inv_motion(sp.l_act_inv_motion(joint.placement, m))


def parent_act_motion(joint, jm: JointMotion, m):
    """Motion in this joint frame -> its parent joint frame."""
    return sp.l_act_motion(joint.placement, jm.act_motion(m))


def parent_act_force(joint, jm: JointMotion, f):
    """Force in this joint frame -> its parent joint frame."""
    return sp.l_act_force(joint.placement, jm.act_force(f))


def local_placement(joint, jm: JointMotion):
    """liMi = Pl * J(q) as (R rows, p)."""
    R_pl, p_pl = joint.placement
    R_pl = [list(r) for r in R_pl]
    return sp.l_compose((R_pl, list(p_pl)), (jm.rotation(), jm.translation()))
