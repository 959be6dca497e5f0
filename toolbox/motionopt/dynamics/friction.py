"""Joint friction and actuator energy of the seed paper (Miossec et al. 2009, eqs. 4 and 5).

All functions work elementwise on numpy arrays or CasADi SX/MX columns; per-joint parameters are
arrays of shape (n_joints,) in `RobotModel.joint_names` order (see `Actuators` for units).
"""

from __future__ import annotations

import math

import numpy as np


def _is_casadi(*xs) -> bool:
    try:
        import casadi
    except ImportError:  # pragma: no cover
        return False
    return any(isinstance(x, (casadi.SX, casadi.MX)) for x in xs)


def _param(p, symbolic: bool):
    """Per-joint parameters as a casadi DM column when mixing with symbols, else numpy."""
    if symbolic and not _is_casadi(p):
        import casadi

        return casadi.DM(np.atleast_1d(np.asarray(p, dtype=float)))
    return p


def joint_friction(qd, u_v, u_d, c_r):
    """Friction torque (n,) [N m]: 2 u_d / pi * atan(c_r qd) + u_v qd (eq. 4).

    qd: joint speeds (n,) [rad/s]; u_v viscous [N m s/rad]; u_d dry [N m]; c_r regularisation
    [s/rad] (larger is closer to Coulomb's sign law, and stiffer).
    """
    sym = _is_casadi(qd, u_v, u_d, c_r)
    u_v, u_d, c_r = (_param(p, sym) for p in (u_v, u_d, c_r))
    if sym:
        import casadi

        return (2.0 / math.pi) * u_d * casadi.atan(c_r * qd) + u_v * qd
    qd = np.asarray(qd, dtype=float)
    return (2.0 / math.pi) * np.asarray(u_d) * np.arctan(np.asarray(c_r) * qd) + np.asarray(u_v) * qd


def joule_power(u, R, K_em):
    """Joule losses (n,) [W] of the windings: R u^2 / K_em^2 for joint torques u [N m]."""
    sym = _is_casadi(u, R, K_em)
    R, K_em = _param(R, sym), _param(K_em, sym)
    if sym:
        return R * u ** 2 / K_em ** 2
    u = np.asarray(u, dtype=float)
    return np.asarray(R) * u ** 2 / np.asarray(K_em) ** 2


def energy_integrand(u, qd, R, K_em):
    """Integrand of the energy criterion (scalar) [W]: sum_j R u_j^2 / K_j^2 + u_j qd_j (eq. 5)."""
    per_joint = joule_power(u, R, K_em) + u * qd
    if _is_casadi(per_joint):
        import casadi

        return casadi.sum1(per_joint)
    return float(np.sum(per_joint))
