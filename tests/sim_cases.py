"""Synthetic references for the simulation tests, computed by Pinocchio in well under a second.

`foot_lift`: mini_biped leans over its right foot (hip and ankle rolls found by bisection so that
the static CoP is at the sole's centre) and lifts its left foot flat and puts it back down. With
`through_floor` the left leg is pushed down instead: the swing foot goes through the floor, the
planted defect the plant must report.
"""

from __future__ import annotations

import numpy as np

from motionopt.physics.numeric import reference_from_joint_motion

CROUCH = {"hip_pitch": -0.4, "knee": 0.8, "ankle_pitch": -0.4}


def _posture(robot, roll: float) -> np.ndarray:
    q = np.zeros(robot.n_joints)
    for side in ("left", "right"):
        for joint, value in CROUCH.items():
            q[robot.joint_index(f"{side}_{joint}")] = value
        q[robot.joint_index(f"{side}_hip_roll")] = roll
        q[robot.joint_index(f"{side}_ankle_roll")] = -roll
    return q


def on_the_ground(robot, q, contact: str = "right_foot"):
    """World placement of `contact` with the base upright and that sole flat on z = 0."""
    import pinocchio as pin

    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(q))
    oMf = data.oMf[robot.contacts[contact].frame_id].copy()
    oMf.translation = oMf.translation - np.array([0.0, 0.0, oMf.translation[2]])
    return oMf


def _static_offset(robot, q) -> float:
    """Lateral offset [m] of the static CoP from the right sole's centre line."""
    t = np.array([0.0, 1.0])
    qs = np.repeat(q[None, :], 2, axis=0)
    z = np.zeros_like(qs)
    placement = on_the_ground(robot, q)
    ref = reference_from_joint_motion(robot, t, qs, z, z, support="right_foot",
                                      support_placement=placement)
    return float(ref.cop["right_foot"][0, 1] - placement.translation[1])


def balanced_stance(robot) -> np.ndarray:
    """Joint posture of mini_biped standing on its right foot with the static CoP on the sole's
    lateral centre line (bisection on the legs' roll)."""
    lo, hi = -0.45, 0.45
    f_lo, f_hi = _static_offset(robot, _posture(robot, lo)), _static_offset(robot, _posture(robot, hi))
    assert np.sign(f_lo) != np.sign(f_hi), (f_lo, f_hi)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        f_mid = _static_offset(robot, _posture(robot, mid))
        if np.sign(f_mid) == np.sign(f_lo):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return _posture(robot, 0.5 * (lo + hi))


def foot_lift(robot, *, duration: float = 1.0, rate: float = 200.0, lift: float = 0.15,
              through_floor: bool = False, friction: bool = True, stance=None):
    """The Reference of the lift (or, with through_floor, of the push through the floor)."""
    q0 = balanced_stance(robot) if stance is None else stance
    dq = np.zeros(robot.n_joints)
    sign = -1.0 if through_floor else 1.0
    dq[robot.joint_index("left_hip_pitch")] = -lift * sign
    dq[robot.joint_index("left_knee")] = 2 * lift * sign
    dq[robot.joint_index("left_ankle_pitch")] = -lift * sign
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    w = 2 * np.pi / duration
    b, db, ddb = 0.5 * (1 - np.cos(w * t)), 0.5 * w * np.sin(w * t), 0.5 * w * w * np.cos(w * t)
    q = q0[None, :] + b[:, None] * dq
    qd, qdd = db[:, None] * dq, ddb[:, None] * dq
    return reference_from_joint_motion(robot, t, q, qd, qdd, support="right_foot", friction=friction,
                                       support_placement=on_the_ground(robot, q0),
                                       meta={"example": "foot_lift", "support": "right_foot",
                                             "others": []})
