"""Pinocchio pieces the post-processing needs beyond `motionopt.physics.numeric`.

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

from ..physics import numeric
from ..core.errors import UserError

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


def full_state(robot, support, placement, qj, vj, aj, data=None):
    """Full Pinocchio (q, v, a) of joint values: base from the held support, or a fixed base.
    `data`: a scratch workspace of the caller's (a new Data costs about 1 ms on Talos)."""
    if robot.floating_base:
        fid = robot.contacts[support].frame_id
        return numeric.support_base_state(robot, fid, placement, qj, vj, aj, data=data)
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
                                np.asarray(qd, float), np.asarray(qdd, float), data=data)
        if robot.floating_base:
            others = others_at(qf, vf, af) if others_at is not None else {}
            _, tau = numeric.support_wrench(robot, qf, vf, af, support, others, data=data)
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
        # contacts in the air at the state being shared (contact phases, post.phases.air_at): they
        # take no share (their Jacobian columns are left out), so their wrench stays the reference's
        # zero; the caller sets it per sample
        self.air: frozenset = frozenset()

    def _down(self) -> np.ndarray:
        """1 on the columns of the contacts on the ground, 0 on those of the contacts in the air."""
        return np.repeat([0.0 if c in self.air else 1.0 for c in self.contacts], 6)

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
        A = np.hstack(blocks) * (self.weights * self._down())[None, :]
        dw = self.weights * (np.linalg.pinv(A) @ delta_base)
        return {c: dw[6 * i:6 * i + 6] for i, c in enumerate(self.contacts)}

    def _blocks(self, qf):
        import pinocchio as pin

        model, data = self.robot.model, self._data
        pin.computeJointJacobians(model, data, qf)
        pin.framesForwardKinematics(model, data, qf)
        return np.hstack([pin.getFrameJacobian(model, data, self.robot.contacts[c].frame_id,
                                               pin.LOCAL)[:, :6].T for c in self.contacts]) * self._down()[None, :]

    def contact_rows(self) -> np.ndarray:
        """G with G w >= 0 the linear contact limits of all contacts (w stacked, contact frames):
        fz >= 0, friction pyramid inscribed in the cone (|fx|, |fy| <= mu fz / sqrt 2), CoP in the
        sole rectangle (px = -(my + z fx) / fz in [-x_neg, x_pos], py = (mx - z fy) / fz in
        [-y_neg, y_pos], the formula of `limits.local_cop`)."""
        rows = []
        for i, c in enumerate(self.contacts):
            ct = self.robot.contacts[c]
            sole, m = ct.sole, ct.mu / np.sqrt(2.0)
            z = sole.z_surf
            block = np.array([
                [0, 0, 1, 0, 0, 0],
                [-1, 0, m, 0, 0, 0], [1, 0, m, 0, 0, 0],
                [0, -1, m, 0, 0, 0], [0, 1, m, 0, 0, 0],
                [z, 0, sole.x_pos, 0, 1, 0],       # x_pos fz + my + z fx >= 0
                [-z, 0, sole.x_neg, 0, -1, 0],     # x_neg fz - my - z fx >= 0
                [0, z, sole.y_pos, -1, 0, 0],      # y_pos fz - mx + z fy >= 0
                [0, -z, sole.y_neg, 1, 0, 0],      # y_neg fz + mx - z fy >= 0
            ], dtype=float)
            full = np.zeros((9, 6 * len(self.contacts)))
            full[:, 6 * i:6 * i + 6] = block
            rows.append(full)
        return np.vstack(rows)

    def feasible_share(self, qf, base: np.ndarray, prefer: dict | None = None):
        """Wrenches (contact frames) of all contacts whose base rows sum to `base`, closest to a
        preferred share in the least-squares metric of `share`, subject to every contact's limits
        (`contact_rows`).

        The preferred share is the least-squares split of `base` (closest to zero), or, with
        `prefer` (contact -> (6,) wrench for some of the contacts, e.g. a retimed reference's
        distribution), those wrenches with the rest of `base` split by least squares among the
        contacts not in `prefer` (among all when every contact is in it). It is returned as it is
        when it is inside the limits; otherwise scipy's HiGHS LP decides feasibility (and gives a
        feasible share), SLSQP then refines it towards the preferred one (kept only when it stays
        feasible). Returns (wrenches, feasible): where no distribution satisfies the limits, the
        preferred share and False.
        """
        from scipy.optimize import linprog, minimize

        A = self._blocks(qf)
        w0 = np.zeros(A.shape[1])
        free = np.ones(A.shape[1], dtype=bool)
        for i, c in enumerate(self.contacts):
            if prefer is not None and c in prefer:
                w0[6 * i:6 * i + 6] = prefer[c]
                free[6 * i:6 * i + 6] = False
        if not free.any():
            free[:] = True
        wf = self.weights[free]
        w0[free] += wf * (np.linalg.pinv(A[:, free] * wf[None, :]) @ (base - A @ w0))
        G = self.contact_rows()
        tol = 1e-6 * max(1.0, float(np.abs(base).max()))

        def inside(w):
            return bool(np.all(np.abs(A @ w - base) <= tol) and np.all(G @ w >= -tol))

        if inside(w0):
            return self._split(w0), True
        m = len(w0)
        # LP in (w, u): min sum(u / weights) with -u <= w - w0 <= u (weighted L1 distance to w0).
        c = np.r_[np.zeros(m), 1.0 / self.weights]
        eye = np.eye(m)
        A_ub = np.block([[-G, np.zeros_like(G)], [eye, -eye], [-eye, -eye]])
        b_ub = np.r_[np.zeros(G.shape[0]), w0, -w0]
        lp = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=np.hstack([A, np.zeros_like(A)]), b_eq=base,
                     bounds=[(None, None)] * m + [(0, None)] * m, method="highs")
        if lp.status != 0:
            return self._split(w0), False
        x = lp.x[:m]
        scale = 1.0 / self.weights ** 2
        res = minimize(lambda w: float(np.sum(scale * (w - w0) ** 2)), x,
                       jac=lambda w: 2.0 * scale * (w - w0), method="SLSQP",
                       constraints=[{"type": "eq", "fun": lambda w: A @ w - base, "jac": lambda w: A},
                                    {"type": "ineq", "fun": lambda w: G @ w, "jac": lambda w: G}],
                       options={"maxiter": 200, "ftol": 1e-12})
        if res.success and inside(res.x):
            x = res.x
        return self._split(x), True

    def _split(self, w):
        return {c: w[6 * i:6 * i + 6] for i, c in enumerate(self.contacts)}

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


# ---------------------------------------------------------------------------------------------
# Stance of a transition: which feet are on the ground, and holding them there

STANCE_HEIGHT_TOL = 2e-3  # m: a sole this close to the support sole's plane is on the ground
STANCE_ANGLE_TOL = 0.02   # rad: and this close to parallel to it
STANCE_MATCH_TOL = 1e-3   # m (and rad): the rest posture puts the foot where the motion has it


def contact_placements(robot, support, placement, qj) -> dict:
    """World placements (pinocchio.SE3) of every contact frame of the robot for joint values qj."""
    import pinocchio as pin

    data = robot.new_data()
    qf, _, _ = full_state(robot, support, placement, np.asarray(qj, float), np.zeros(robot.n_joints),
                          np.zeros(robot.n_joints))
    pin.framesForwardKinematics(robot.model, data, qf)
    return {name: data.oMf[c.frame_id].copy() for name, c in robot.contacts.items()}


def on_ground(support_M, M, *, height_tol=STANCE_HEIGHT_TOL, angle_tol=STANCE_ANGLE_TOL):
    """(on the ground?, height [m] of M's origin above the support sole's plane, normal angle [rad])."""
    rel = support_M.actInv(M)
    n = rel.rotation[:, 2]
    angle = float(np.arccos(np.clip(n[2], -1.0, 1.0)))
    height = float(rel.translation[2])
    return bool(abs(height) <= height_tol and angle <= angle_tol), height, angle


def chain_dofs(robot, contact: str, support: str | None) -> list[int]:
    """Joint indices (into the joint vector) that move `contact`'s frame relative to the support's."""
    model = robot.model
    v_to_joint = {int(v): j for j, v in enumerate(robot.v_index)}

    def path(name):
        jid = model.frames[robot.contacts[name].frame_id].parentJoint
        return [int(i) for i in model.supports[jid]]

    own = path(contact)
    shared = set(path(support)) if support is not None else set()
    dofs = []
    for jid in own:
        if jid in shared or model.joints[jid].nv != 1:
            continue  # universe, free-flyer, or the support's own chain
        j = v_to_joint.get(int(model.joints[jid].idx_v))
        if j is not None:
            dofs.append(j)
    return dofs


def hold_contacts(robot, support, placement, targets: dict, q, qd, qdd, *, tol=1e-10, max_iter=30):
    """Joint motion with the joints of each held contact recomputed so it stays at its target.

    targets: contact -> world placement (pinocchio.SE3). For every sample, the contact's chain
    joints (`chain_dofs`) are solved by Newton iterations on log6 of the placement error (local
    frame); then J_c qd_c = -J_rest v and J_c qdd_c = -(frame acceleration with qdd_c = 0), so the
    held frame has zero twist and zero acceleration: the same closure as `numeric.close_legs`
    (`numeric.hold_frame`), without the optimizer's setup.
    Newton starts from the previous sample's solution (the first sample from the given values), not
    from the given values: in a transition those come from ruckig, which interpolates the held
    joints too, and a held leg that ends stretched (the knee at its limit 0: the Talos kick without
    friction) reaches the singular configuration there samples before the true closure does.
    Started on it, Newton stopped next to the singularity, where the velocity and acceleration
    solves blew up (knee 1.5e7 rad/s^2; a torque ratio of 18937.9 in the transition physics).
    Returns (q, qd, qdd, info) with
    info[contact] = {"joints", "max_change" (largest change of a joint value), "residual"
    (largest remaining placement error, log6 norm)}.
    """
    model = robot.model
    data = model.createData()
    q, qd, qdd = (np.array(x, dtype=float).copy() for x in (q, qd, qdd))
    q_in = q.copy()
    info = {}
    chains = {c: chain_dofs(robot, c, support) for c in targets}
    for c, dofs in chains.items():
        if not dofs:
            raise UserError(f"contact '{c}' has no joints of its own to hold it in place")
        info[c] = {"joints": [robot.joint_names[j] for j in dofs], "max_change": 0.0, "residual": 0.0}
    for k in range(len(q)):
        if k > 0:  # Newton from the previous sample's solution: see the docstring
            for dofs in chains.values():
                q[k, dofs] = q[k - 1, dofs]
        qf, vf, af = full_state(robot, support, placement, q[k], qd[k], qdd[k], data=data)
        for c, target in targets.items():
            dofs = chains[c]
            fid = robot.contacts[c].frame_id
            qcols, vcols = robot.q_index[dofs], robot.v_index[dofs]
            _, err = numeric.hold_frame(model, data, qf, vf, af, fid, target, qcols, vcols, tol=tol,
                                        max_iter=max_iter)
            residual = float(np.linalg.norm(err))
            if not residual < 1e-6:
                raise UserError(f"contact '{c}' cannot be held at its stance placement during the "
                                f"transition (placement error {residual:.2g} at sample {k})")
            q[k, dofs], qd[k, dofs], qdd[k, dofs] = qf[qcols], vf[vcols], af[vcols]
            info[c]["residual"] = max(info[c]["residual"], residual)
    for c, dofs in chains.items():
        info[c]["max_change"] = float(np.max(np.abs(q[:, dofs] - q_in[:, dofs]))) if len(q) else 0.0
    return q, qd, qdd, info
