"""A balance stabilizer around the joint PD: the way a humanoid plays a reference on its floor.

A joint PD holds the posture relative to the feet; nothing holds the robot relative to the ground.
On a compliant floor the whole robot then tips about its soles, slowly, until the centre of
pressure reaches an edge (docs/simulate.md). A real humanoid (HRP-2, Talos) plays its motions
through a stabilizer that measures where its centre of mass and its ground forces are and moves
the legs to put them back. This one is a centre-of-mass feedback through the support legs:

    dc   = -(k_com (c - c_ref) + d_com (cd - cd_ref))       horizontal, world; |dc| <= max_shift
    dphi = z x dc / h                                        h: CoM height above the support point o
    dq_legs = -J_leg^+ J_base v(dphi about o)                each support leg, feet kept in place

c, cd: measured centre of mass and its velocity (`MujocoPlant.measure`); c_ref, cd_ref: the
reference's at the setpoint's time; o: the mean of the loaded support soles' origins (the
reference's supports at that time, in the reference posture; for a contact sequence, the contacts
its current phase has on the ground, read from the exported files: `simulate.phases`). The correction dq is the joint
motion of the support legs that turns the body above the feet by dphi about o (a first-order
inverse kinematics at the setpoint: the feet stay, the base turns), which shifts the centre of
mass by dc. The PD then tracks q_ref + dq; feed-forward torque and qd_ref are unchanged. With a
zero error the command is the plain PD's, exactly.

The measured CoP / ZMP is not fed back: it follows the centre of mass and its acceleration, and
the report measures it (docs/simulate.md: on the soft ground the ZMP returns to the reference's,
though the kick's support CoP still touches the sole edge for a moment). Gains: robot.yaml `controller: stabilizer:`
(DEFAULT_GAINS otherwise); on/off: the study's `simulate.stabilizer`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from ..core.errors import UserError
from .controller import JointCommand
from .sources import linear_row


@dataclass(frozen=True)
class StabilizerGains:
    """k_com [-]: CoM shift per metre of CoM error; d_com [s]: per m/s of CoM velocity error;
    max_shift [m]: the largest CoM shift asked for; support_force [-]: a reference contact is a
    support while it carries more than this fraction of the robot's weight."""

    k_com: float = 2.0
    d_com: float = 0.2
    max_shift: float = 0.05
    support_force: float = 0.05


DEFAULT_GAINS = StabilizerGains()
GAIN_NAMES = tuple(f.name for f in fields(StabilizerGains))


def gains_from(entry, error) -> StabilizerGains:
    """StabilizerGains from a mapping (robot.yaml `controller: stabilizer:`); error(sub, msg) makes
    the UserError naming the field."""
    if entry is None:
        return DEFAULT_GAINS
    if not isinstance(entry, Mapping):
        raise error((), f"expected a mapping of {', '.join(GAIN_NAMES)}")
    values = {}
    for key, value in entry.items():
        if key not in GAIN_NAMES:
            raise error((key,), f"unknown stabilizer gain '{key}' (allowed: {', '.join(GAIN_NAMES)})")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) \
                or value < 0:
            raise error((key,), f"expected a number >= 0, got {value!r}")
        values[key] = float(value)
    return StabilizerGains(**values)


def stabilizer_gains(robot) -> StabilizerGains:
    """The gains of robot.yaml `controller: stabilizer:` (DEFAULT_GAINS for those not given), from
    the section the loader kept on the RobotModel."""
    from .controller import STABILIZER_KEY

    section = robot.controller
    return gains_from(section.get(STABILIZER_KEY),
                      lambda sub, msg: section.error((STABILIZER_KEY,) + sub, msg))


def com_shift(gains: StabilizerGains, error: np.ndarray, rate_error: np.ndarray) -> np.ndarray:
    """The law's CoM shift (2,) [m] from the horizontal CoM error [m] and its rate [m/s]."""
    shift = -(gains.k_com * np.asarray(error, float) + gains.d_com * np.asarray(rate_error, float))
    norm = float(np.hypot(*shift))
    if norm > gains.max_shift:
        shift = shift * (gains.max_shift / norm)
    return shift


def body_rotation(shift: np.ndarray, height: float) -> np.ndarray:
    """The world rotation vector (3,) [rad] that moves a point `height` above the pivot by the
    horizontal `shift` (small angles: dphi x (0, 0, h) = (dx, dy, 0))."""
    return np.array([-shift[1] / height, shift[0] / height, 0.0])


class _Track:
    """The reference quantities the stabilizer compares with, interpolated linearly in time and
    held outside the motion: CoM, its velocity, the base pose (quaternion renormalised) and each
    contact's normal force."""

    def __init__(self, reference):
        self.grid = list(map(float, reference.t))
        com = np.asarray(reference.com, float)
        rate = np.gradient(com, reference.t, axis=0) if len(reference.t) > 1 else np.zeros_like(com)
        pose = np.array(reference.base_pose, float)
        for k in range(1, len(pose)):  # one hemisphere, so that neighbours interpolate
            if pose[k, 3:] @ pose[k - 1, 3:] < 0:
                pose[k, 3:] *= -1.0
        self.contacts = list(reference.wrenches)
        normal = [np.asarray(reference.wrenches[c], float)[:, 2:3] for c in self.contacts]
        self.table = np.hstack([com, rate, pose, *normal])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """(CoM, CoM velocity, base pose, contact -> normal force) at t."""
        row = linear_row(self.grid, self.table, t)
        pose = row[6:13].copy()
        pose[3:] /= np.linalg.norm(pose[3:])
        return row[0:3], row[3:6], pose, {c: float(row[13 + i]) for i, c in enumerate(self.contacts)}


class Stabilizer:
    """The joint PD `inner` with the CoM feedback above (module docstring). `reference` is the
    motion the source plays (its CoM, base pose and contact forces); `robot` the Pinocchio model.
    Stateless between calls."""

    measures = True

    def __init__(self, inner, robot, reference, gains: StabilizerGains = DEFAULT_GAINS, schedule=None):
        import pinocchio as pin

        if not robot.floating_base:
            raise UserError("the stabilizer needs a free-floating base (this robot is fixed)",
                            field="simulate.stabilizer")
        self.inner, self.robot, self.gains = inner, robot, gains
        self.schedule = schedule  # contact phases (simulate.phases.Schedule) or None
        self.kp, self.kd = inner.kp, inner.kd
        self._track = _Track(reference)
        self._data = robot.new_data()
        self._pin = pin
        self._weight = robot.total_mass * float(np.linalg.norm(robot.model.gravity.linear))
        joint_of_v = {int(v): j for j, v in enumerate(robot.v_index)}
        self._legs = {}
        for c in self._track.contacts:
            contact = robot.contacts[c]
            parent = robot.model.frames[contact.frame_id].parentJoint
            cols, joints = [], []
            for jid in robot.model.supports[parent]:
                jm = robot.model.joints[jid]
                for v in range(jm.idx_v, jm.idx_v + jm.nv):
                    if v in joint_of_v:
                        cols.append(v)
                        joints.append(joint_of_v[v])
            self._legs[c] = (contact.frame_id, np.array(cols, int), np.array(joints, int))

    def supports(self, t: float) -> list[str]:
        """The contacts the current phase has on the ground (contact phases), else the
        reference's loaded contacts at t. Why the phase and not the load: a phased foot's force
        ramps to zero towards its lift-off while it is still on the ground (its leg keeps it in
        place), and a foot in the air must never be held as a support."""
        if self.schedule is not None:
            return [c for c in self.schedule.down(t) if c in self._legs]
        _, _, _, normal = self._track.at(t)
        return [c for c, f in normal.items() if f > self.gains.support_force * self._weight]

    def offsets(self, setpoint, measurement) -> np.ndarray:
        """The joint correction dq (n,) of the law at this setpoint and measurement."""
        dq = np.zeros(self.robot.n_joints)
        supports = self.supports(setpoint.t)
        if not supports:
            return dq
        c_ref, cd_ref, base, _ = self._track.at(setpoint.t)
        shift = com_shift(self.gains, (measurement.com - c_ref)[:2],
                          (measurement.com_velocity - cd_ref)[:2])
        if not np.any(shift):
            return dq
        pin, model, data = self._pin, self.robot.model, self._data
        q = self.robot.configuration(setpoint.q, base)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pivot = np.mean([data.oMf[self._legs[c][0]].translation for c in supports], axis=0)
        com = pin.centerOfMass(model, data, q, False)
        dphi = body_rotation(shift, float(com[2] - pivot[2]))
        R = pin.Quaternion(base[6], base[3], base[4], base[5]).toRotationMatrix()
        arm = base[:3] - pivot
        turn = np.array([dphi[1] * arm[2] - dphi[2] * arm[1], dphi[2] * arm[0] - dphi[0] * arm[2],
                         dphi[0] * arm[1] - dphi[1] * arm[0]])
        v_base = np.concatenate([R.T @ turn, R.T @ dphi])
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for c in supports:
            fid, cols, joints = self._legs[c]
            J = pin.getFrameJacobian(model, data, fid, frame)
            dq[joints] = -_solve(J[:, cols], J[:, :6] @ v_base)
        return dq

    def command(self, setpoint, q: np.ndarray, qd: np.ndarray, measurement) -> JointCommand:
        """The inner PD's command with the support legs' setpoints moved by the law's dq."""
        base = self.inner.command(setpoint, q, qd)
        dq = self.offsets(setpoint, measurement)
        if not np.any(dq):
            return base
        return JointCommand(tau=base.tau, q=base.q + dq, qd=base.qd, kp=base.kp, kd=base.kd)


def _solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b: an LU solve for a 6-joint leg, least squares for other legs or a singular
    one (a straight knee)."""
    if A.shape[0] == A.shape[1]:
        try:
            return np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(A, b, rcond=None)[0]
