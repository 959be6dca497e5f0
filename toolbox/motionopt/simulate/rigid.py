"""Small rigid-body helpers of the plant (numpy; quaternions w-first, as MuJoCo stores them).

Not `dynamics.spatial`: that module imports CasADi, and the plant stays numpy + MuJoCo only.
"""

from __future__ import annotations

import numpy as np


def quat_wxyz(R: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix, by MuJoCo's own conversion."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def rotation_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix of a (w, x, y, z) quaternion, by MuJoCo's own conversion."""
    import mujoco

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat_wxyz, dtype=float))
    return R.reshape(3, 3)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for (3,) or (k, 3) arrays (numpy.cross is slow on small arrays)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def skew(a) -> np.ndarray:
    """3x3 matrix [a]x with [a]x b = a x b."""
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation of `angle` [rad] about `axis` (Rodrigues)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = skew(a)
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
