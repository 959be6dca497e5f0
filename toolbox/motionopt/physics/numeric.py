"""Pinocchio numerics of a motion, independent of the CasADi graph.

The optimizer's symbolic dynamics are checked against these functions, and the dense verification,
the post-processing and the test fixtures use them to turn joint trajectories into full physical
references: floating base from a support contact held at rest, joint torques with friction,
contact wrenches, centres of pressure, centre of mass and ZMP.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.robot import Contact, RobotModel
from ..motion.reference import Reference


def friction_torque(qd: np.ndarray, u_v: np.ndarray, u_d: np.ndarray, c_r: float) -> np.ndarray:
    """Regularised dry plus viscous joint friction (paper eq. 4), shape of qd."""
    return 2.0 * u_d / np.pi * np.arctan(c_r * qd) + u_v * qd


def _spatial_jacobian_base_block(robot: RobotModel, data, frame_id: int) -> np.ndarray:
    import pinocchio as pin

    J = pin.getFrameJacobian(robot.model, data, frame_id, pin.LOCAL)
    return J


def support_base_state(robot: RobotModel, frame_id: int, oMf, qj, vj, aj, *, data=None):
    """Full (q, v, a) with the free-flyer base placed so that frame `frame_id` sits at `oMf` at rest.

    Base pose: oMb = oMf * bMf(q)^-1. Base twist and acceleration solve J_f v = 0 and
    J_f a + dJ_f v = 0 (local frame), whose base block is the invertible adjoint of bMf.
    `data`: a workspace of the caller's (scratch: overwritten), else a new one.
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData() if data is None else data
    q = pin.neutral(model)
    q[robot.q_index] = qj
    pin.framesForwardKinematics(model, data, q)
    bMf = data.oMf[frame_id]  # base at identity, so oMf here is bMf
    oMb = oMf * bMf.inverse()
    q[:7] = pin.SE3ToXYZQUAT(oMb)
    v = np.zeros(model.nv)
    v[robot.v_index] = vj
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    J = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL)
    Jb, Jj = J[:, :6], J[:, 6:]
    v[:6] = -np.linalg.solve(Jb, Jj @ v[6:])
    a = np.zeros(model.nv)
    a[robot.v_index] = aj
    pin.forwardKinematics(model, data, q, v, a)
    drift = pin.getFrameAcceleration(model, data, frame_id, pin.LOCAL).vector
    a[:6] = -np.linalg.solve(Jb, drift)
    return q, v, a


def close_legs(robot: RobotModel, setup, qj, vj, aj, *, tol: float = 1e-12, max_iter: int = 50,
               data=None):
    """Joint (q, qd, qdd) with each closing leg of `setup.closed_legs` solved by Pinocchio: Newton
    iterations on the foot placement (log6 error, local frame), started from the closed form on
    Pinocchio's hip placement (plain Newton from the placeholders may not converge, e.g. in a
    deep crouch), then J_c qd_c = -J_rest v and J_c qdd_c = -(spatial foot acceleration with
    qdd_c = 0) so the foot has zero twist and zero acceleration. The numeric twin of the
    closed-form IK the optimizer uses (`motionopt.dynamics.leg_ik`): the dense check compares the
    two. The base state follows from the support leg alone, so it is computed once. `data`: a
    scratch workspace of the caller's, else a new one."""
    import casadi as ca
    import pinocchio as pin

    from ..dynamics.leg_ik import leg_angles
    from ..core.errors import UserError

    if not setup.closed_legs:
        return qj, vj, aj
    model = robot.model
    data = model.createData() if data is None else data
    qj, vj, aj = (np.array(x, float).copy() for x in (qj, vj, aj))
    fid_s = robot.contacts[setup.support].frame_id
    q, v, a = support_base_state(robot, fid_s, setup.support_placement, qj, vj, aj, data=data)
    for contact, chain in setup.closed_legs:
        fid = robot.contacts[contact].frame_id
        target = setup.contact_placements[contact]
        dofs = list(chain.dofs)
        qcols, vcols = robot.q_index[dofs], robot.v_index[dofs]
        pin.forwardKinematics(model, data, q)
        oMp = data.oMi[chain.parent]
        start = np.array(leg_angles(chain, ca.DM(oMp.rotation), ca.DM(oMp.translation),
                                    ca.DM(target.rotation), ca.DM(target.translation))).ravel()
        if np.all(np.isfinite(start)):
            q[qcols] = start
        converged, err = hold_frame(model, data, q, v, a, fid, target, qcols, vcols, tol=tol,
                                    max_iter=max_iter)
        if not converged:
            raise UserError(f"the leg closing contact '{contact}' cannot reach it "
                            f"(placement error {np.max(np.abs(err)):.2g} after {max_iter} iterations)")
        qj[dofs], vj[dofs], aj[dofs] = q[qcols], v[vcols], a[vcols]
    return qj, vj, aj


def hold_frame(model, data, q, v, a, fid: int, target, qcols, vcols, *, tol: float, max_iter: int,
               target_frame: int | None = None):
    """Hold frame `fid` at the world placement `target` (pinocchio.SE3) by moving the joints at
    q[qcols] / v[vcols] (in place): Newton iterations on log6 of the placement error (local frame,
    least squares, so a redundant chain works too), then J_c qd_c = -J_rest v and
    J_c qdd_c = -(frame acceleration with qdd_c = 0), so the frame has zero twist and zero
    acceleration. With `target_frame` (a frame not moved by those joints), the frame is held on
    that moving frame instead: same placement, twist and spatial acceleration (a closed chain
    through a carried object). Returns (converged to max |log6| < tol, the last log6 error)."""
    import pinocchio as pin

    err = np.full(6, np.inf)
    converged = False
    for _ in range(max_iter):
        pin.framesForwardKinematics(model, data, q)
        goal = data.oMf[target_frame] if target_frame is not None else target
        err_M = goal.actInv(data.oMf[fid])
        err = pin.log6(err_M).vector
        if np.max(np.abs(err)) < tol:
            converged = True
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)[:, vcols]
        q[qcols] -= np.linalg.lstsq(pin.Jlog6(err_M) @ J, err, rcond=None)[0]
    v[vcols] = 0.0
    a[vcols] = 0.0
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
    Jc = J[:, vcols]
    rhs = J @ v
    if target_frame is not None:  # coincident frames: their local twists must be equal
        rhs = rhs - pin.computeFrameJacobian(model, data, q, target_frame, pin.LOCAL) @ v
    v[vcols] = -np.linalg.lstsq(Jc, rhs, rcond=None)[0]
    pin.forwardKinematics(model, data, q, v, a)
    acc = pin.getFrameAcceleration(model, data, fid, pin.LOCAL).vector
    if target_frame is not None:
        acc = acc - pin.getFrameAcceleration(model, data, target_frame, pin.LOCAL).vector
    a[vcols] = -np.linalg.lstsq(Jc, acc, rcond=None)[0]
    return converged, err


def close_chains(robot: RobotModel, setup, qj, vj, aj, *, tol: float = 1e-12, max_iter: int = 50,
                 data=None):
    """Joint (q, qd, qdd) with every closed chain of `setup` solved by Pinocchio: the closing
    legs (`close_legs`), then each closing arm of `setup.closed_arms` (the twin of
    `dynamics.arm_ik`): the arm's joints but its upper-arm roll hold its hand on the object's
    grasp frame (placement, twist, acceleration: `hold_frame` with a target frame), Newton
    started from the closed form. `data`: a scratch workspace of the caller's, else a new one."""
    import casadi as ca

    from ..dynamics.arm_ik import arm_angles
    from ..core.errors import UserError

    qj, vj, aj = close_legs(robot, setup, qj, vj, aj, tol=tol, max_iter=max_iter, data=data)
    if not setup.closed_arms:
        return qj, vj, aj
    import pinocchio as pin

    model = robot.model
    data = model.createData() if data is None else data
    qj, vj, aj = (np.array(x, float).copy() for x in (qj, vj, aj))
    if robot.floating_base:
        fid_s = robot.contacts[setup.support].frame_id
        q, v, a = support_base_state(robot, fid_s, setup.support_placement, qj, vj, aj, data=data)
    else:
        q = robot.configuration(qj)
        v = np.zeros(model.nv); v[robot.v_index] = vj
        a = np.zeros(model.nv); a[robot.v_index] = aj
    for name, chain, guess in setup.closed_arms:
        grasp = robot.grasps[name]
        dofs = list(chain.driven)
        qcols, vcols = robot.q_index[dofs], robot.v_index[dofs]
        pin.framesForwardKinematics(model, data, q)
        oMp, goal = data.oMi[chain.parent], data.oMf[grasp.object_frame_id]
        start = np.array(arm_angles(chain, ca.DM(oMp.rotation), ca.DM(oMp.translation),
                                    ca.DM(goal.rotation), ca.DM(goal.translation),
                                    float(qj[chain.free]), float(qj[guess]))).ravel()
        if np.all(np.isfinite(start)):
            q[robot.q_index[list(chain.dofs)]] = start
        converged, err = hold_frame(model, data, q, v, a, grasp.frame_id, None, qcols, vcols, tol=tol,
                                    max_iter=max_iter, target_frame=grasp.object_frame_id)
        if not converged:
            raise UserError(f"the arm holding the object with '{grasp.frame}' cannot reach its grasp "
                            f"(placement error {np.max(np.abs(err)):.2g} after {max_iter} iterations)")
        qj[dofs], vj[dofs], aj[dofs] = q[qcols], v[vcols], a[vcols]
    return qj, vj, aj


def contact_fext(robot: RobotModel, data, wrenches: dict[str, np.ndarray]):
    """Pinocchio per-joint external forces from contact wrenches given in their contact frames."""
    import pinocchio as pin

    fext = pin.StdVec_Force()
    for _ in range(robot.model.njoints):
        fext.append(pin.Force.Zero())
    for cname, w in wrenches.items():
        force = pin.Force(np.asarray(w, dtype=float))
        grasp = robot.grasps.get(cname)
        if grasp is not None:  # internal: on the second hand, and reversed on the carried object
            for fid, f in ((grasp.frame_id, force), (grasp.object_frame_id, -force)):
                frame = robot.model.frames[fid]
                fext[frame.parentJoint] += frame.placement.act(f)
            continue
        frame = robot.model.frames[robot.contacts[cname].frame_id]
        fext[frame.parentJoint] += frame.placement.act(force)
    return fext


def support_wrench(robot: RobotModel, q, v, a, support: str, others: dict[str, np.ndarray], *,
                   data=None):
    """Wrench of the support contact (its frame) that balances the base rows, and the joint torques.

    Returns (wrench (6,), tau_joints (n,)) with tau = RNEA(q, v, a, others) - J_support^T wrench.
    `data`: a scratch workspace of the caller's, else a new one.
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData() if data is None else data
    tau = pin.rnea(model, data, q, v, a, contact_fext(robot, data, others)) if others else \
        pin.rnea(model, data, q, v, a)
    tau = np.array(tau)
    fid = robot.contacts[support].frame_id
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL)
    if robot.floating_base:
        w = np.linalg.solve(J[:, :6].T, tau[:6])
        tau = tau - J.T @ w
    else:
        w = np.zeros(6)
    return w, tau[robot.v_index]


def center_of_pressure(contact: Contact, oMf, wrench: np.ndarray) -> np.ndarray:
    """World centre of pressure of a contact wrench (ground on robot, contact frame); NaN if fz<=0."""
    f, m = wrench[:3], wrench[3:]
    if f[2] <= 1e-9:
        return np.full(3, np.nan)
    z = contact.sole.z_surf
    local = np.array([-(m[1] + z * f[0]) / f[2], (m[0] - z * f[1]) / f[2], -z])
    return oMf.act(local)


def zero_moment_point(world_wrenches: list[tuple[np.ndarray, np.ndarray]], height: float) -> np.ndarray:
    """ZMP on the plane z = height from contact wrenches given as (force, moment about origin), world."""
    F = sum(w[0] for w in world_wrenches)
    M = sum(w[1] for w in world_wrenches)
    if F[2] <= 1e-9:
        return np.full(3, np.nan)
    return np.array([(height * F[0] - M[1]) / F[2], (M[0] + height * F[1]) / F[2], height])


def _support_frame(robot: RobotModel, data, support, support_placement, qj):
    """(frame id, placement) of the support contact a floating base follows: where it is at the
    first sample with the base at the origin unless given; (None, placement) for a fixed base."""
    if not robot.floating_base:
        return None, support_placement
    import pinocchio as pin

    if support is None:
        raise ValueError("a floating-base motion needs a support contact")
    fid = robot.contacts[support].frame_id
    if support_placement is None:
        q0 = robot.configuration(qj[0])
        pin.framesForwardKinematics(robot.model, data, q0)
        support_placement = data.oMf[fid].copy()
    return fid, support_placement


def _state_at(robot: RobotModel, data, fid, support_placement, qj, vj, aj):
    """Full (q, v, a) of one sample: the base from the support held at rest, or the fixed base."""
    if robot.floating_base:
        return support_base_state(robot, fid, support_placement, qj, vj, aj, data=data)
    model = robot.model
    q = robot.configuration(qj)
    v = np.zeros(model.nv); v[robot.v_index] = vj
    a = np.zeros(model.nv); a[robot.v_index] = aj
    return q, v, a


def _torque_and_wrenches(robot: RobotModel, data, q, v, a, support, others: dict):
    """(joint torques without friction, contact -> wrench) of one sample: the support's wrench
    solved from the floating base's equations, the others' (closed chains) as given."""
    import pinocchio as pin

    if support is not None and robot.floating_base:
        w_s, tau = support_wrench(robot, q, v, a, support, others, data=data)
        return tau, {support: w_s, **others}
    model = robot.model
    tau = np.array(pin.rnea(model, data, q, v, a, contact_fext(robot, data, others))
                   if others else pin.rnea(model, data, q, v, a))[robot.v_index]
    return tau, dict(others)


def reference_from_joint_motion(
    robot: RobotModel,
    t: np.ndarray,
    qj: np.ndarray,
    vj: np.ndarray,
    aj: np.ndarray,
    *,
    support: str | None = None,
    support_placement=None,
    other_wrenches: dict[str, np.ndarray] | None = None,
    friction: bool = True,
    c_r: float = 100.0,
    meta: dict | None = None,
) -> Reference:
    """Full physical reference of a joint motion, by Pinocchio numerics at every sample.

    qj, vj, aj: (N, n) joint trajectories. support: the contact held at `support_placement`
    (pinocchio.SE3, default: where it is at the first sample with the base at the origin) from
    which the free-flyer base follows; other_wrenches: contact -> (N, 6) wrenches of further
    contacts (closed chains), in their frames. Torques include friction when `friction`.
    meta["joint_units"] names the prismatic joints (exports label them m, m/s, N; the others rad).
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    n_t = len(t)
    other_wrenches = other_wrenches or {}
    act = robot.actuators
    fid, support_placement = _support_frame(robot, data, support, support_placement, qj)
    out = {k: np.zeros((n_t, w)) for k, w in (("base_pose", 7), ("base_twist", 6), ("base_acc", 6),
                                              ("tau", robot.n_joints), ("tau_friction", robot.n_joints),
                                              ("com", 3), ("zmp", 3))}
    wrench_out = {c: np.zeros((n_t, 6)) for c in ([support] if support else []) + list(other_wrenches)}
    cop_out = {c: np.zeros((n_t, 3)) for c in wrench_out}
    grasp_out = {g: np.zeros((n_t, 6)) for g in other_wrenches if g in robot.grasps}
    for g in grasp_out:
        wrench_out.pop(g)
        cop_out.pop(g)
    for k in range(n_t):
        q, v, a = _state_at(robot, data, fid, support_placement, qj[k], vj[k], aj[k])
        others = {c: w[k] for c, w in other_wrenches.items()}
        tau, wrenches = _torque_and_wrenches(robot, data, q, v, a, support, others)
        fric = friction_torque(vj[k], act.u_v, act.u_d, c_r) if friction else np.zeros(robot.n_joints)
        pin.framesForwardKinematics(model, data, q)
        world = []
        heights = []
        for cname in grasp_out:
            grasp_out[cname][k] = wrenches.pop(cname)
        for cname, w in wrenches.items():
            contact = robot.contacts[cname]
            oMf = data.oMf[contact.frame_id]
            wrench_out[cname][k] = w
            cop_out[cname][k] = center_of_pressure(contact, oMf, w)
            fw = oMf.act(pin.Force(w))
            world.append((fw.linear, fw.angular))
            heights.append(oMf.translation[2] - contact.sole.z_surf * oMf.rotation[2, 2])
        out["base_pose"][k] = q[:7] if robot.floating_base else np.array([0, 0, 0, 0, 0, 0, 1.0])
        out["base_twist"][k] = v[:6] if robot.floating_base else 0.0
        out["base_acc"][k] = a[:6] if robot.floating_base else 0.0
        out["tau"][k] = tau + fric
        out["tau_friction"][k] = fric
        out["com"][k] = pin.centerOfMass(model, data, q)
        out["zmp"][k] = zero_moment_point(world, min(heights)) if world else np.full(3, np.nan)
    return Reference(robot=robot.name, joint_names=robot.joint_names, t=np.asarray(t, float),
                     q=np.asarray(qj, float), qd=np.asarray(vj, float), qdd=np.asarray(aj, float),
                     wrenches=wrench_out, cop=cop_out, grasp=grasp_out,
                     meta={"friction": friction, "c_r": c_r if friction else None,
                           "joint_units": prismatic_units(robot), **(meta or {})},
                     **out)


def prismatic_units(robot: RobotModel) -> dict[str, str]:
    """{joint: "m"} for the robot's prismatic joints: a reference's meta["joint_units"] (exports
    read joints missing from it as revolute, "rad")."""
    return {name: unit for name, unit in robot.joint_units.items() if unit == "m"}


def with_extra_masses(robot: RobotModel, masses: list[tuple[str, float, np.ndarray]]) -> RobotModel:
    """A copy of `robot` with point masses (frame name, kg, offset in the frame) added to its bodies.

    Used for carried objects (the lift's 8 kg): the original model is left untouched.
    """
    import pinocchio as pin

    if not masses:
        return robot
    model = robot.model.copy()
    for frame_name, mass, offset in masses:
        fid = robot.frame_id(frame_name)
        frame = model.frames[fid]
        point = pin.Inertia(float(mass), frame.placement.act(np.asarray(offset, float)), np.zeros((3, 3)))
        model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + point
    return replace(robot, model=model)


def object_inertia(mass: float, size=None, inertia=None) -> np.ndarray:
    """(3, 3) rotational inertia about the object's centre in its axes: the given principal
    moments, else a solid box of `size`, else a point mass (zero)."""
    if inertia is not None:
        return np.diag(np.asarray(inertia, float))
    if size is not None:
        x, y, z = (float(v) for v in size)
        return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
    return np.zeros((3, 3))


def with_object(robot: RobotModel, hands: list[str], mass: float, inertia: np.ndarray, oMo, q_full):
    """A copy of `robot` carrying a rigid object (mass [kg], `inertia` (3, 3) about its centre in
    its axes, world placement `oMo` (pinocchio.SE3) at configuration `q_full`) held by `hands`
    (frame names; the first carries it, each further one holds it through a `Grasp`). Returns
    (robot, meta): meta is the JSON-able description `reference.meta["object"]` carries:
    mass, inertia, hands, placements (hand frame -> 4x4 hand-to-object transform)."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q_full, float))
    hMo = {h: data.oMf[robot.frame_id(h)].actInv(oMo) for h in hands}
    meta = {"mass": float(mass), "inertia": np.asarray(inertia, float).tolist(), "hands": list(hands),
            "placements": {h: M.homogeneous.tolist() for h, M in hMo.items()}}
    return _holding(robot, hands, mass, inertia, hMo), meta


def with_object_meta(robot: RobotModel, meta: dict) -> RobotModel:
    """The robot carrying the object `meta` describes (`reference.meta["object"]`, as
    `with_object` wrote it): the same model again from a point folder, with no posture to solve."""
    import pinocchio as pin

    hMo = {h: pin.SE3(np.asarray(M, float)) for h, M in meta["placements"].items()}
    return _holding(robot, list(meta["hands"]), meta["mass"], np.asarray(meta["inertia"], float), hMo)


def _holding(robot: RobotModel, hands: list[str], mass: float, inertia: np.ndarray, hMo: dict) -> RobotModel:
    """`with_object`'s copy of the robot, from each hand's hand-to-object placement `hMo`."""
    import pinocchio as pin

    from ..model.robot import Grasp

    model = robot.model.copy()
    fids = [robot.frame_id(h) for h in hands]
    first = model.frames[fids[0]]
    jMo = first.placement * hMo[hands[0]]         # the object in the first hand's joint frame
    model.inertias[first.parentJoint] = model.inertias[first.parentJoint] + \
        jMo.act(pin.Inertia(float(mass), np.zeros(3), np.asarray(inertia, float)))
    model.addFrame(pin.Frame("object", first.parentJoint, fids[0], jMo, pin.FrameType.OP_FRAME))
    grasps = dict(robot.grasps)
    for h, f in zip(hands[1:], fids[1:]):
        name = f"grasp:{h}"
        jMg = jMo * hMo[h].inverse()                # where hand h holds the object, on hand 1
        gid = model.addFrame(pin.Frame(f"object_grasp:{h}", first.parentJoint, fids[0], jMg,
                                       pin.FrameType.OP_FRAME))
        grasps[name] = Grasp(name=name, frame=h, frame_id=int(f), object_frame=f"object_grasp:{h}",
                             object_frame_id=int(gid))
    return replace(robot, model=model, grasps=grasps)
