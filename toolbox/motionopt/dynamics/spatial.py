"""Spatial algebra in Pinocchio's conventions, written once for floats and CasADi SX scalars.

Motions are 6-vectors (v, w), linear first; forces are (f, tau). A placement M = (R, p) maps child
coordinates to parent ones: x_parent = R x_child + p. `act(M, m)` expresses in the parent a motion
given in the child; `act_inv` goes the other way.

Every function takes array-likes and returns the same kind: plain lists of scalars (what the
recursive algorithms pass around, so the SX graph only holds the products that are not zero),
numpy arrays (vectors (n,), matrices (3, 3)), or CasADi SX columns / 3x3 matrices when any input is
symbolic. Constant entries stay Python floats, and CasADi folds 0*x and 1*x, so a unit joint axis
costs no multiplications.
"""

from __future__ import annotations

import numpy as np

try:  # casadi is a dependency, but keep numpy-only use light
    import casadi as _ca
    _SYMBOLIC = (_ca.SX, _ca.MX, _ca.DM)
except ImportError:  # pragma: no cover
    _ca = None
    _SYMBOLIC = ()

# ---------------------------------------------------------------------------------------------
# Packing: array-likes in, the caller's kind out.

LIST, NUMPY, CASADI = 0, 1, 2  # kinds of values, in increasing precedence


def kind_of(*xs) -> int:
    """The kind results take for these inputs: CASADI if any is SX/MX, NUMPY for arrays/DM."""
    kind = LIST
    for x in xs:
        if isinstance(x, tuple) and len(x) == 2 and not np.isscalar(x[0]):  # an SE3 (R, p)
            kind = max(kind, kind_of(*x))
        elif _SYMBOLIC and isinstance(x, _SYMBOLIC):
            if isinstance(x, _ca.DM):
                kind = max(kind, NUMPY)
            else:
                return CASADI
        elif isinstance(x, np.ndarray):
            kind = max(kind, NUMPY)
    return kind


def elements(x, n: int) -> list:
    """The n entries of a vector as a list of scalars (Python floats or 1x1 SX)."""
    if isinstance(x, (list, tuple)):
        out = list(x)
    elif _SYMBOLIC and isinstance(x, _SYMBOLIC):
        if isinstance(x, _ca.DM):
            out = [float(e) for e in np.asarray(x).ravel()]
        else:
            if x.numel() != n:
                raise ValueError(f"expected {n} entries, got shape {x.shape}")
            out = [x[i] for i in range(n)]
    else:
        out = np.asarray(x, dtype=float).ravel().tolist()
    if len(out) != n:
        raise ValueError(f"expected {n} entries, got {len(out)}")
    return out


def matrix3(R) -> list:
    """A 3x3 matrix as a list of 3 row lists."""
    if isinstance(R, (list, tuple)) and len(R) == 3 and isinstance(R[0], (list, tuple)):
        return [list(r) for r in R]
    if _SYMBOLIC and isinstance(R, _SYMBOLIC) and not isinstance(R, _ca.DM):
        if R.shape != (3, 3):
            raise ValueError(f"expected a 3x3 matrix, got shape {R.shape}")
        return [[R[i, j] for j in range(3)] for i in range(3)]
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"expected a 3x3 matrix, got shape {R.shape}")
    return R.tolist()


def pack(kind: int, values: list):
    """A list of scalars back to the caller's kind (list, numpy (n,), SX column)."""
    if kind == CASADI:
        return _ca.vertcat(*values)
    if kind == NUMPY:
        try:
            return np.array([float(v) for v in values])
        except (TypeError, RuntimeError):  # numpy data mixed with SX scalars in a list
            return _ca.vertcat(*values)
    return values


def pack3x3(kind: int, rows: list):
    if kind == CASADI:
        return _ca.vertcat(*[_ca.horzcat(*r) for r in rows])
    if kind == NUMPY:
        try:
            return np.array([[float(v) for v in r] for r in rows])
        except (TypeError, RuntimeError):
            return pack3x3(CASADI, rows)
    return rows


def _se3_in(M):
    R, p = M
    return matrix3(R), elements(p, 3)


def _se3_out(kind, R, p):
    return pack3x3(kind, R), pack(kind, p)


# ---------------------------------------------------------------------------------------------
# 3-vector kernels on lists (no packing): the building blocks of the recursive algorithms.

def cross3(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def add3(a, b):
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def sub3(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def scale3(s, a):
    return [s * a[0], s * a[1], s * a[2]]


def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def rot(R, x):
    """R x."""
    return [R[0][0] * x[0] + R[0][1] * x[1] + R[0][2] * x[2],
            R[1][0] * x[0] + R[1][1] * x[1] + R[1][2] * x[2],
            R[2][0] * x[0] + R[2][1] * x[1] + R[2][2] * x[2]]


def rot_t(R, x):
    """R^T x."""
    return [R[0][0] * x[0] + R[1][0] * x[1] + R[2][0] * x[2],
            R[0][1] * x[0] + R[1][1] * x[1] + R[2][1] * x[2],
            R[0][2] * x[0] + R[1][2] * x[1] + R[2][2] * x[2]]


def matmul3(A, B):
    return [[A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j] for j in range(3)]
            for i in range(3)]


def transpose3(A):
    return [[A[j][i] for j in range(3)] for i in range(3)]


# ---------------------------------------------------------------------------------------------
# List-level spatial kernels (M = (R rows, p list), 6-vectors as lists).

def l_compose(M1, M2):
    """M1 * M2."""
    R1, p1 = M1
    R2, p2 = M2
    return matmul3(R1, R2), add3(rot(R1, p2), p1)


def l_inverse(M):
    R, p = M
    Rt = transpose3(R)
    return Rt, scale3(-1.0, rot(Rt, p))


def l_act_motion(M, m):
    """Motion in the child -> in the parent: (R v + p x R w, R w)."""
    R, p = M
    w = rot(R, m[3:])
    return add3(rot(R, m[:3]), cross3(p, w)) + w


def l_act_inv_motion(M, m):
    """Motion in the parent -> in the child: (R^T (v - p x w), R^T w)."""
    R, p = M
    w = m[3:]
    return rot_t(R, sub3(m[:3], cross3(p, w))) + rot_t(R, w)


def l_act_force(M, f):
    """Force in the child -> in the parent: (R f, R tau + p x R f)."""
    R, p = M
    lin = rot(R, f[:3])
    return lin + add3(rot(R, f[3:]), cross3(p, lin))


def l_act_inv_force(M, f):
    """Force in the parent -> in the child: (R^T f, R^T (tau - p x f))."""
    R, p = M
    lin = f[:3]
    return rot_t(R, lin) + rot_t(R, sub3(f[3:], cross3(p, lin)))


def l_motion_cross(v, m):
    """v x m = (w x mv + vv x mw, w x mw)."""
    vv, w = v[:3], v[3:]
    return add3(cross3(w, m[:3]), cross3(vv, m[3:])) + cross3(w, m[3:])


def l_force_cross(v, f):
    """v x* f = (w x fl + 0, w x tau + vv x fl)."""
    vv, w = v[:3], v[3:]
    return cross3(w, f[:3]) + add3(cross3(w, f[3:]), cross3(vv, f[:3]))


def l_quat_rotation(x, y, z, w):
    """Rotation of a quaternion (x, y, z, w) with Eigen's formula (not normalised first)."""
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    return [[1.0 - (tyy + tzz), txy - twz, txz + twy],
            [txy + twz, 1.0 - (txx + tzz), tyz - twx],
            [txz - twy, tyz + twx, 1.0 - (txx + tyy)]]


# ---------------------------------------------------------------------------------------------
# Public, kind-preserving helpers.

def se3_compose(M1, M2):
    """M1 * M2 for placements (R 3x3, p 3)."""
    kind = kind_of(M1, M2)
    return _se3_out(kind, *l_compose(_se3_in(M1), _se3_in(M2)))


def se3_inverse(M):
    """M^-1 = (R^T, -R^T p)."""
    kind = kind_of(M)
    return _se3_out(kind, *l_inverse(_se3_in(M)))


def act_motion(M, m):
    """A motion 6-vector given in the child frame, expressed in the parent (Pinocchio `M.act`)."""
    return pack(kind_of(M, m), l_act_motion(_se3_in(M), elements(m, 6)))


def act_inv_motion(M, m):
    """A motion 6-vector given in the parent frame, expressed in the child (`M.actInv`)."""
    return pack(kind_of(M, m), l_act_inv_motion(_se3_in(M), elements(m, 6)))


def act_force(M, f):
    """A force 6-vector given in the child frame, expressed in the parent."""
    return pack(kind_of(M, f), l_act_force(_se3_in(M), elements(f, 6)))


def act_inv_force(M, f):
    """A force 6-vector given in the parent frame, expressed in the child."""
    return pack(kind_of(M, f), l_act_inv_force(_se3_in(M), elements(f, 6)))


def motion_cross(v, m):
    """Spatial cross product of motions v x m (6-vectors)."""
    return pack(kind_of(v, m), l_motion_cross(elements(v, 6), elements(m, 6)))


def force_cross(v, f):
    """Dual cross product v x* f of a motion and a force (6-vectors)."""
    return pack(kind_of(v, f), l_force_cross(elements(v, 6), elements(f, 6)))


def skew(a):
    """3x3 matrix [a]x with [a]x b = a x b."""
    x, y, z = elements(a, 3)
    return pack3x3(kind_of(a), [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def quat_rotation(quat):
    """Rotation matrix of a quaternion (x, y, z, w), unnormalised input allowed (as Eigen does)."""
    return pack3x3(kind_of(quat), l_quat_rotation(*elements(quat, 4)))
