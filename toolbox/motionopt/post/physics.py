"""Pinocchio pieces the post-processing needs beyond `motionopt.numeric`.

* `contact_setup`: which contact holds the robot and which others carry wrenches, from arguments or
  `reference.meta` ("support", "others", "friction", "c_r").
* `support_inverse_dynamics`: the inverse-dynamics callable inv_dyn(q, qd, qdd) -> joint torques
  (rigid body, no friction) that toppra's `JointTorqueConstraint` takes. For a free-flyer robot the
  base follows from the support contact held at rest (`numeric.support_base_state`) and the support
  wrench balances the base rows (`numeric.support_wrench`).
* `WrenchSplit`: extra contact wrenches (double support) when the timing changes. The reference's
  own distribution is kept and only the *change* of the base wrench the contacts must supply is
  shared among all contacts by weighted least squares (forces in N, moments divided by a length,
  default 0.1 m, the size of a sole). At the reference timing it reproduces the reference exactly;
  it is affine in the joint acceleration and quadratic in the joint velocity, so toppra's torque
  constraint keeps its form. Without a reference distribution (a transition) the whole base wrench
  is shared that way.
* `derived_accel_limits`: per-joint acceleration bound u_max / max_k M_jj(q_k).
"""

from __future__ import annotations

import numpy as np

from .. import numeric
from ..errors import UserError

DEFAULT_MOMENT_LENGTH = 0.1  # m, scale of moments against forces in the least-squares split


def contact_setup(reference, robot, support=None, others=None):
    """(support, others) of a reference: arguments first, then meta["support"] / meta["others"].

    Without meta, a reference with a single wrench is supported by it; a free-flyer robot with none
    or several needs meta["support"]. Others default to the reference's remaining wrench names.
    """
    meta = reference.meta or {}
    if support is None:
        support = meta.get("support")
    if support is None and robot.floating_base:
        names = list(reference.wrenches)
        if len(names) == 1:
            support = names[0]
        else:
            raise UserError("floating-base reference without meta['support']: cannot tell which "
                            f"contact holds the robot (wrenches: {', '.join(names) or 'none'})")
    if others is None:
        others = meta.get("others", meta.get("other_contacts"))
    if others is None:
        others = [c for c in reference.wrenches if c != support]
    others = tuple(others)
    for name in ((support,) if support else ()) + others:
        if name not in robot.contacts:
            raise UserError(f"unknown contact '{name}' for robot '{robot.name}'")
    missing = [c for c in others if c not in reference.wrenches]
    if missing:
        raise UserError(f"the reference has no wrench for contact(s) {', '.join(missing)} listed as others")
    if support in others:
        raise UserError(f"contact '{support}' is both the support and one of the others")
    return support, others


def friction_setup(reference, friction=None, c_r=None):
    """(friction on/off, c_r) from arguments, else reference.meta, else (True, 100)."""
    meta = reference.meta or {}
    friction = bool(meta.get("friction", True)) if friction is None else bool(friction)
    if c_r is None:  # meta records c_r = None when friction is off: any value is then unused
        c_r = meta.get("c_r")
    return friction, float(100.0 if c_r is None else c_r)


def support_placement(robot, reference, k: int, support: str):
    """World placement (pinocchio.SE3) of the support frame at sample k of the reference."""
    import pinocchio as pin

    data = robot.new_data()
    q = robot.configuration(reference.q[k], base=reference.base_pose[k] if robot.floating_base else None)
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.contacts[support].frame_id].copy()


def full_state(robot, support, placement, qj, vj, aj):
    """Full Pinocchio (q, v, a) of joint values: base from the held support, or a fixed base."""
    if robot.floating_base:
        fid = robot.contacts[support].frame_id
        return numeric.support_base_state(robot, fid, placement, qj, vj, aj)
    q = robot.configuration(qj)
    v = np.zeros(robot.nv)
    a = np.zeros(robot.nv)
    v[robot.v_index] = vj
    a[robot.v_index] = aj
    return q, v, a


def support_inverse_dynamics(robot, support=None, placement=None, others_at=None):
    """inv_dyn(q, qd, qdd) -> (n,) rigid-body joint torques [N m or N], no friction.

    Fixed base: RNEA. Free-flyer: base from `support` held at `placement` (pinocchio.SE3), support
    wrench from the base rows; `others_at(qf, vf, af)` may return the wrenches of further contacts
    (contact frame) for that state. The callable is what toppra's JointTorqueConstraint expects.
    """
    import pinocchio as pin

    if robot.floating_base and (support is None or placement is None):
        raise ValueError("a floating-base inverse dynamics needs the support contact and its placement")
    model = robot.model
    data = model.createData()

    def inv_dyn(q, qd, qdd):
        qf, vf, af = full_state(robot, support, placement, np.asarray(q, float),
                                np.asarray(qd, float), np.asarray(qdd, float))
        if robot.floating_base:
            others = others_at(qf, vf, af) if others_at is not None else {}
            _, tau = numeric.support_wrench(robot, qf, vf, af, support, others)
            return tau
        return np.array(pin.rnea(model, data, qf, vf, af))[robot.v_index]

    return inv_dyn


class WrenchSplit:
    """Least-squares sharing of a base-wrench change among contacts (see module docstring)."""

    def __init__(self, robot, support, others, moment_length=DEFAULT_MOMENT_LENGTH):
        self.robot = robot
        self.support = support
        self.others = tuple(others)
        self.contacts = (support,) + self.others
        self.weights = np.tile(np.r_[np.ones(3), np.full(3, moment_length)], len(self.contacts))
        self._data = robot.new_data()  # one workspace, reused: createData costs ms on a humanoid

    def base_rows(self, qf, vf, af) -> np.ndarray:
        """(6,) base rows of RNEA without contact forces: what the contacts must supply."""
        import pinocchio as pin

        return np.array(pin.rnea(self.robot.model, self._data, qf, vf, af))[:6]

    def share(self, qf, delta_base: np.ndarray) -> dict[str, np.ndarray]:
        """Per-contact wrench changes (contact frames) whose base rows sum to `delta_base`."""
        import pinocchio as pin

        model = self.robot.model
        data = self._data
        pin.computeJointJacobians(model, data, qf)
        pin.framesForwardKinematics(model, data, qf)
        blocks = [pin.getFrameJacobian(model, data, self.robot.contacts[c].frame_id, pin.LOCAL)[:, :6].T
                  for c in self.contacts]
        A = np.hstack(blocks) * self.weights[None, :]
        dw = self.weights * (np.linalg.pinv(A) @ delta_base)
        return {c: dw[6 * i:6 * i + 6] for i, c in enumerate(self.contacts)}

    def others_for(self, qf, vf, af, base_ref=None, others_ref=None) -> dict[str, np.ndarray]:
        """Other contacts' wrenches for a state: reference ones plus their share of the change."""
        W = self.base_rows(qf, vf, af)
        delta = W - (base_ref if base_ref is not None else 0.0)
        dw = self.share(qf, delta)
        out = {}
        for c in self.others:
            ref = others_ref[c] if others_ref is not None else 0.0
            out[c] = ref + dw[c]
        return out


def derived_accel_limits(robot, q_samples: np.ndarray) -> np.ndarray:
    """(n,) acceleration bound per joint: u_max_j / max_k M_jj(q_k) [rad/s^2 or m/s^2].

    M_jj is the joint's diagonal entry of the joint-space inertia (CRBA) at each sample of the
    path: the acceleration the stall torque gives that joint's subtree alone, at the heaviest
    posture of the path, ignoring gravity, coupling and friction. A kinematic bound in the spirit
    of an interpolator's acceleration limit; the torque limit itself is checked separately.
    """
    import pinocchio as pin

    data = robot.new_data()
    m_max = np.zeros(robot.n_joints)
    for qj in np.atleast_2d(q_samples):
        # The joints' diagonal entries do not depend on where the base is.
        M = pin.crba(robot.model, data, robot.configuration(qj))
        m_max = np.maximum(m_max, np.diag(M)[robot.v_index])
    with np.errstate(divide="ignore"):
        return np.where(m_max > 0, robot.actuators.u_max / np.maximum(m_max, 1e-300), np.inf)
