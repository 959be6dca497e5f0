"""A sole's centre of pressure, its distance to the sole's edges and its lowest corner's height
along a reference: the quantities both the whole-motion metrics (metrics.py) and the per-phase
ones (phase_metrics.py) read, in a module of their own so neither imports the other."""

from __future__ import annotations

import numpy as np


def sole_cop(contact, wrench: np.ndarray) -> np.ndarray | None:
    """Centre of pressure in the contact frame (x, y) of a ground-on-robot wrench, or None."""
    f, m = wrench[:3], wrench[3:]
    if f[2] <= 1e-9:
        return None
    z = contact.sole.z_surf
    return np.array([-(m[1] + z * f[0]) / f[2], (m[0] - z * f[1]) / f[2]])


def edge_margin(contact, cop_xy: np.ndarray) -> float:
    s = contact.sole
    x, y = cop_xy
    return float(min(s.x_pos - x, x + s.x_neg, s.y_pos - y, y + s.y_neg))


def sole_clearance(reference, robot, contact) -> np.ndarray:
    """Height above the ground of the lowest corner of a contact's sole along the reference, (N,)
    (negative: the reference puts the sole through the floor)."""
    import pinocchio as pin

    model, data = robot.model, robot.new_data()
    corners = contact.sole.corners()
    out = np.zeros(len(reference.t))
    fid = robot.frame_id(contact.frame)
    for k in range(len(reference.t)):
        q = robot.configuration(reference.q[k], reference.base_pose[k])
        pin.framesForwardKinematics(model, data, q)
        oMf = data.oMf[fid]
        out[k] = float(np.min(corners @ oMf.rotation[2] + oMf.translation[2]))
    return out
