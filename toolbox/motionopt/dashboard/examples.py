"""A small friction-on / friction-off comparison, computed by Pinocchio numerics in about a second.

Used by the tests and the docs to show the dashboards without solving a study: the same smooth
joint motion (a swing of every joint about a posture, zero speed at both ends) evaluated with and
without joint friction, standing on one contact.
"""

from __future__ import annotations

import numpy as np

from ..model.robot import RobotModel
from .series import Case


def swing_motion(robot: RobotModel, *, duration: float = 2.0, samples: int = 101,
                 amplitude: float = 0.08, posture: str | None = None):
    """(t, q, qd, qdd) of a swing q0 + A (1 - cos(2 pi t / T)) / 2 on every joint.

    Amplitudes are scaled per joint to stay inside its limits; shapes (N,), (N, n) x 3.
    """
    t = np.linspace(0.0, duration, samples)
    if posture and posture in robot.postures:
        q0 = np.asarray(robot.postures[posture])[robot.q_index]
    else:
        q0 = np.zeros(robot.n_joints)
    span = np.where(np.isfinite(robot.upper - robot.lower), robot.upper - robot.lower, 2.0)
    q0 = np.clip(q0, robot.lower + 0.1 * span, robot.upper - 0.1 * span)  # off the limits
    up, down = robot.upper - q0, q0 - robot.lower
    sign = np.where(up >= down, 1.0, -1.0)
    room = np.where(sign > 0, up, down)  # the swing goes from q0 to q0 + amp only
    amp = sign * np.minimum(amplitude * span, 0.8 * room)
    w = 2.0 * np.pi / duration
    s = 0.5 * (1.0 - np.cos(w * t))
    ds = 0.5 * w * np.sin(w * t)
    dds = 0.5 * w**2 * np.cos(w * t)
    q = q0[None, :] + s[:, None] * amp[None, :]
    qd = ds[:, None] * amp[None, :]
    qdd = dds[:, None] * amp[None, :]
    return t, q, qd, qdd


def friction_comparison(robot: RobotModel, *, support: str | None = None, c_r: float = 100.0,
                        duration: float = 2.0, samples: int = 101, amplitude: float = 0.08,
                        posture: str | None = None) -> list[Case]:
    """Two cases of the same motion: "friction on" (c_r) and "friction off"."""
    from ..numeric import reference_from_joint_motion

    if support is None and robot.floating_base:
        support = next(iter(robot.contacts))
    t, q, qd, qdd = swing_motion(robot, duration=duration, samples=samples, amplitude=amplitude,
                                 posture=posture)
    on = reference_from_joint_motion(robot, t, q, qd, qdd, support=support, friction=True, c_r=c_r,
                                     meta={"example": "swing"})
    off = reference_from_joint_motion(robot, t, q, qd, qdd, support=support, friction=False,
                                      meta={"example": "swing"})
    return [Case("friction on", on), Case("friction off", off)]
