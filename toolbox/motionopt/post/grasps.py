"""A carried object held by two hands, when post-processing recomputes a motion's physics.

The object is part of the first hand's body; a second hand holds it through a grasp wrench
(`model.robot.Grasp`), internal to the robot: it changes no base row, hence no contact wrench,
only the joint torques along the chain between the hands. The optimizer chose that wrench for its
own timing. A retimed or transition motion needs one of its own, and a controller may pick any
(the squeeze through the box is its choice), so the check must ask whether *some* wrench keeps
the joints inside their limits, not whether one arbitrary wrench does: with none (the transitions
until now) the first hand carried the whole 8 kg box and the lift's left wrist was loaded 3.70
times its 3 N m at the motion's own end state, where the optimizer's wrench was within limits.

`choose_grasp_wrench` picks it per sample: torque and voltage are affine in the wrench, and each
joint's admissible torque is the interval [-u_max, u_max] cut by the voltage limit
|u + u_max / qd_max qd| <= u_max. In order: the preferred wrench (the reference's, on a retimed
path) where every joint is inside; else the least-squares wrench putting each joint's torque at
the middle of its interval in units of its half-width (smooth in time, and the wrists' few N m
weigh as much as the shoulders' tens); else the minimax one (an LP: the smallest worst ratio any
wrench achieves). Where even that exceeds 1, no wrench exists: a real verdict, counted.
`hold_grasps` keeps the second hand on the object while a transition moves the robot (its arm
follows, as the held feet of `physics.hold_contacts`).
"""

from __future__ import annotations

import numpy as np

from ..physics import numeric


def _intervals(robot, qd):
    """(middle, half-width) [N m] of each joint's admissible torque: torque and voltage limits."""
    act = robot.actuators
    k_qd = act.u_max / act.qd_max * np.asarray(qd, float)
    lo = np.maximum(-act.u_max, -act.u_max - k_qd)
    hi = np.minimum(act.u_max, act.u_max - k_qd)
    return 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 1e-6 * act.u_max)


def worst_ratio(robot, tau, qd) -> float:
    """max over joints of |u| / u_max and |u + u_max / qd_max qd| / u_max (`limits.check_limits`)."""
    act = robot.actuators
    volt = tau + act.u_max / act.qd_max * qd
    return float(max(np.max(np.abs(tau) / act.u_max), np.max(np.abs(volt) / act.u_max)))


def grasp_torque_map(robot, qf, vf, af, support, wrenches, grasps, friction_torque, data=None):
    """(tau0 (n,), B (n, 6 m)): joint torques = tau0 + B w for the stacked grasp wrenches w of
    `grasps` (each in its hand frame, the object on the hand), the other contacts' `wrenches` held;
    friction_torque (n,) included. Affine by construction; evaluated with `numeric.support_wrench`."""
    data = robot.new_data() if data is None else data

    def tau(w):
        ws = {**wrenches, **{g: w[6 * i:6 * i + 6] for i, g in enumerate(grasps)}}
        return numeric.support_wrench(robot, qf, vf, af, support, ws, data=data)[1]

    m = 6 * len(grasps)
    tau0 = tau(np.zeros(m))
    B = np.stack([tau(e) - tau0 for e in np.eye(m)], axis=1)
    return tau0 + friction_torque, B


def choose_grasp_wrench(robot, tau0, B, qd, prefer=None):
    """(w, worst ratio, how) with tau = tau0 + B w; how in "preferred", "least_squares",
    "minimax" (see the module docstring). `prefer`: a stacked wrench to keep where inside."""
    from scipy.optimize import linprog

    qd = np.asarray(qd, float)
    mid, half = _intervals(robot, qd)
    cands = []
    if prefer is not None:
        w = np.asarray(prefer, float)
        r = worst_ratio(robot, tau0 + B @ w, qd)
        if r <= 1.0:
            return w, r, "preferred"
        cands.append((r, w, "preferred"))
    w = np.linalg.lstsq(B / half[:, None], (mid - tau0) / half, rcond=None)[0]
    r = worst_ratio(robot, tau0 + B @ w, qd)
    if r <= 1.0:
        return w, r, "least_squares"
    cands.append((r, w, "least_squares"))
    # LP in (w, t): min t with -t u_max <= tau0 + B w (+ k qd) <= t u_max
    act = robot.actuators
    k_qd = act.u_max / act.qd_max * qd
    m = B.shape[1]
    rows, rhs = [], []
    for shift in (0.0, k_qd):
        for sgn in (1.0, -1.0):
            rows.append(np.hstack([sgn * B, -act.u_max[:, None]]))
            rhs.append(-sgn * (tau0 + shift))
    lp = linprog(np.r_[np.zeros(m), 1.0], A_ub=np.vstack(rows), b_ub=np.concatenate(rhs),
                 bounds=[(None, None)] * m + [(0, None)], method="highs")
    if lp.status == 0:
        w = lp.x[:m]
        cands.append((worst_ratio(robot, tau0 + B @ w, qd), w, "minimax"))
    return _best(cands)


TIE = 1e-9  # relative: worst ratios closer than this are the same optimum (round-off of two solvers)


def _best(cands):
    """(w, r, how) of the smallest worst ratio; a tie to round-off goes to the earliest candidate
    (preferred, then least squares, then minimax): where the worst joint is one no grasp wrench
    moves, every wrench is optimal, and the earlier ones are the smoother in time."""
    r_min = min(c[0] for c in cands)
    r, w, how = next(c for c in cands if c[0] <= r_min * (1.0 + TIE) + TIE)
    return w, r, how


def grasp_dofs(robot, grasp, support) -> list[int]:
    """Joint indices that move the grasp's hand but neither the object (the first hand) nor the
    support foot: the second hand's arm."""
    model = robot.model

    def chain(fid):
        return {int(j) for j in model.supports[model.frames[fid].parentJoint]}

    shared = chain(grasp.object_frame_id)
    if support is not None:
        shared |= chain(robot.contacts[support].frame_id)
    v_to_joint = {int(v): j for j, v in enumerate(robot.v_index)}
    out = []
    for jid in sorted(chain(grasp.frame_id) - shared):
        if model.joints[jid].nv == 1 and int(model.joints[jid].idx_v) in v_to_joint:
            out.append(v_to_joint[int(model.joints[jid].idx_v)])
    return out


def hold_grasps(robot, support, placement, q, qd, qdd, *, tol=1e-10, max_iter=30):
    """Joint motion with each second hand's arm (`grasp_dofs`) recomputed so the hand stays on its
    grasp frame of the object (placement, twist, acceleration: `numeric.hold_frame` with a target
    frame), Newton from the previous sample. Returns (q, qd, qdd, info): info {"joints",
    "held_samples" (samples from the start where every grasp holds), "lost_at" (time index or
    None), "residual"}; samples from the first lost one keep the given values."""
    from .physics import full_state

    model = robot.model
    data = model.createData()
    q, qd, qdd = (np.array(x, dtype=float).copy() for x in (q, qd, qdd))
    chains = {g: grasp_dofs(robot, robot.grasps[g], support) for g in robot.grasps}
    info = {"joints": {g: [robot.joint_names[j] for j in d] for g, d in chains.items()},
            "held_samples": len(q), "lost_at": None, "residual": 0.0}
    for k in range(len(q)):
        if k > 0:
            for dofs in chains.values():
                q[k, dofs] = q[k - 1, dofs]
        qf, vf, af = full_state(robot, support, placement, q[k], qd[k], qdd[k], data=data)
        for g, dofs in chains.items():
            grasp = robot.grasps[g]
            qcols, vcols = robot.q_index[dofs], robot.v_index[dofs]
            ok, err = numeric.hold_frame(model, data, qf, vf, af, grasp.frame_id, None, qcols, vcols,
                                         tol=tol, max_iter=max_iter, target_frame=grasp.object_frame_id)
            if not ok:
                info["held_samples"], info["lost_at"] = k, k
                info["lost_error"] = float(np.max(np.abs(err)))
                return q, qd, qdd, info
            info["residual"] = max(info["residual"], float(np.max(np.abs(err))))
        for dofs in chains.values():
            qcols, vcols = robot.q_index[dofs], robot.v_index[dofs]
            q[k, dofs], qd[k, dofs], qdd[k, dofs] = qf[qcols], vf[vcols], af[vcols]
    return q, qd, qdd, info
