"""Self-collision and ground clearance of a sampled reference, checked at 1 kHz.

The reference's joints are interpolated by their quintic Hermite path (post/resample.py), the base
follows from the support contact held where it is at the first sample, and every configuration
goes through the geometry truth (motionopt.geometry.report): coal's signed distance between the
collision hulls of every candidate pair, and the height of the sole corners of the contacts that
swing (robot contacts that neither support the motion nor carry a wrench of it), strictly between
the first and last samples where they stand on the ground.
"""

from __future__ import annotations

import numpy as np

RATE = 1000.0           # Hz
GROUND_TOL = 1e-6       # m: a sole corner this close to z = 0 touches the ground (solver tolerance)
STANDING = 1e-3         # m: a sole whose corners are all this close to the ground stands on it


def _configurations(reference, robot, support, t):
    from ..physics.numeric import support_base_state
    from .physics import support_placement
    from .resample import HermitePath

    path = HermitePath(reference.t - reference.t[0], reference.q, reference.qd, reference.qdd)
    q = path(t - reference.t[0], 0)
    if not robot.floating_base:
        return np.array([robot.configuration(qk) for qk in q])
    placement = support_placement(robot, reference, 0, support)
    fid = robot.contacts[support].frame_id
    zero = np.zeros(robot.n_joints)
    return np.array([support_base_state(robot, fid, placement, qk, zero, zero)[0] for qk in q])


def _standing(robot, contact, q_full) -> bool:
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_full)
    M = data.oMf[contact.frame_id]
    return bool(np.all(np.abs((contact.sole.corners() @ M.rotation.T + M.translation)[:, 2]) < STANDING))


def geometry_check(reference, robot, support, others, rate: float = RATE) -> dict:
    """{"self_distance": {...} or None, "ground_clearance": {...} or None, "ok"}: minimum signed
    self distance [m] with its pair and time, minimum sole-corner height of the swinging contacts
    [m] with its contact, corner and time, on t_k = k / rate and the last sample."""
    from ..geometry.report import ground_clearance_report, self_distance_report, time_grid

    t = reference.t[0] + time_grid(reference.duration, rate)
    Q = _configurations(reference, robot, support, t)
    self_d = self_distance_report(robot, Q, t)
    spans = {}
    for cname, contact in robot.contacts.items():
        if cname == support or cname in others:
            continue
        on = (_standing(robot, contact, Q[0]), _standing(robot, contact, Q[-1]))
        spans[cname] = (t[0] if on[0] else -np.inf, t[-1] if on[1] else np.inf)
    clear = ground_clearance_report(robot, Q, t, spans) if spans else None
    ok = (self_d is None or self_d["min_self_distance"] >= 0.0) and \
        (clear is None or clear["min_ground_clearance"] >= -GROUND_TOL)
    if clear is not None:
        clear = {**clear, "tolerance": GROUND_TOL}
    return {"rate": rate, "self_distance": self_d, "ground_clearance": clear, "ok": bool(ok)}
