"""A small friction-on / friction-off comparison, computed by Pinocchio numerics in about a second,
and a stand-in for a simulated motion (`perturbed_motion`) to try the dashboard's overlay.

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
    from ..physics.numeric import reference_from_joint_motion

    if support is None and robot.floating_base:
        support = next(iter(robot.contacts))
    t, q, qd, qdd = swing_motion(robot, duration=duration, samples=samples, amplitude=amplitude,
                                 posture=posture)
    on = reference_from_joint_motion(robot, t, q, qd, qdd, support=support, friction=True, c_r=c_r,
                                     meta={"example": "swing"})
    off = reference_from_joint_motion(robot, t, q, qd, qdd, support=support, friction=False,
                                      meta={"example": "swing"})
    return [Case("friction on", on), Case("friction off", off)]


def perturbed_motion(reference, *, lag: float = 0.05, tilt: float = 0.15, oversample: int = 2):
    """A stand-in for a simulated motion (meta source "simulation"), to try the dashboard's overlay
    without a plant: the reference's joints `lag` s late, torques 10 % lower, the base tipping
    about the world y axis (through the origin) by up to `tilt` rad at the end, on a grid
    `oversample` times finer. Its CoM is the reference's, turned with the base."""
    from ..motion.reference import Reference

    t = np.linspace(reference.t[0], reference.t[-1], oversample * (len(reference.t) - 1) + 1)
    late = np.clip(t - lag, reference.t[0], reference.t[-1])

    def at(times, arr):
        return np.column_stack([np.interp(times, reference.t, arr[:, j]) for j in range(arr.shape[1])])

    s = (t - t[0]) / max(reference.duration, 1e-9)
    angle = tilt * s**2
    pose = at(t, reference.base_pose)
    # turn the base about the world y axis: orientation r(angle) R, position r(angle) p
    half = 0.5 * angle
    ry = np.column_stack([np.zeros_like(t), np.sin(half), np.zeros_like(t), np.cos(half)])
    pose[:, 3:] = _quat_mul(ry, pose[:, 3:])
    c, si = np.cos(angle), np.sin(angle)
    x, z = pose[:, 0], pose[:, 2]
    pose[:, 0], pose[:, 2] = c * x + si * z, -si * x + c * z
    com = at(t, reference.com)
    com[:, 0], com[:, 2] = c * com[:, 0] + si * com[:, 2], -si * com[:, 0] + c * com[:, 2]
    n = len(reference.joint_names)
    return Reference(robot=reference.robot, joint_names=reference.joint_names, t=t,
                     q=at(late, reference.q), qd=at(late, reference.qd), qdd=at(late, reference.qdd),
                     base_pose=pose, base_twist=np.zeros((len(t), 6)), base_acc=np.zeros((len(t), 6)),
                     tau=0.9 * at(t, reference.tau), tau_friction=np.zeros((len(t), n)), com=com,
                     zmp=at(t, reference.zmp), meta={"source": "simulation", "stand_in": "perturbed reference",
                                                     "lag": lag, "tilt": tilt})


def _quat_mul(a, b):
    """Hamilton products of (N, 4) quaternions (x, y, z, w)."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.column_stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])
