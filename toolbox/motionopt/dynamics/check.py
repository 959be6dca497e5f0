"""Compare the symbolic dynamics of a robot with Pinocchio at seeded random states.

Used by `motionopt check-model` (and the tests): the casadi Functions are built once, mapped over
the samples and evaluated numerically, so a 36-dof robot is checked in seconds. Each error is
relative: max |ours - pinocchio| / max(1, max |pinocchio|), the worst over all samples.
"""

from __future__ import annotations

import numpy as np

TOLERANCE = 1e-8  # check-model fails above this; agreement is ~1e-13 in practice


def relative_error(ours, ref) -> float:
    ref = np.asarray(ref, dtype=float)
    ours = np.asarray(ours, dtype=float).reshape(ref.shape)
    return float(np.max(np.abs(ours - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def random_states(robot, samples: int, seed: int):
    """Q (nq, N), V (nv, N), A (nv, N): joints uniform within limits (+-pi where unbounded), unit
    base quaternion, base position in [-1, 1]^3, speeds and accelerations standard normal."""
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    model = robot.model
    lower = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    upper = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    Q = np.zeros((model.nq, samples))
    for k in range(samples):
        q = pin.neutral(model)
        if robot.floating_base:
            q[:3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
        q[robot.q_index] = rng.uniform(lower, upper)
        Q[:, k] = q
    return Q, rng.normal(size=(model.nv, samples)), rng.normal(size=(model.nv, samples)), rng


def _frames_function(tree):
    """("q", "v", "a") -> all frames' R (3, 3F), p (3, F), local and world-aligned twists (6, F),
    local accelerations (6, F), from one forward pass."""
    import casadi

    from . import spatial as sp
    from .rnea import _express, _forward, _split_q

    q, v, a = (casadi.SX.sym(n, s) for n, s in (("q", tree.nq), ("v", tree.nv), ("a", tree.nv)))
    base_M, bv, ba, qj, vj, aj = _split_q(tree, sp.elements(q, tree.nq), sp.elements(v, tree.nv),
                                          sp.elements(a, tree.nv))
    oMi, vel, acc, _ = _forward(tree, base_M, bv, ba, qj, vj, aj)
    Rs, ps, vl, vw, al = [], [], [], [], []
    for frame in tree.frames:
        R, p = sp.l_compose(oMi[frame.parent_joint], frame.placement)
        Rs.append(sp.pack3x3(sp.CASADI, R))
        ps.append(sp.pack(sp.CASADI, p))
        j = frame.parent_joint
        vl.append(sp.pack(sp.CASADI, _express(frame, oMi, vel[j], "local")))
        vw.append(sp.pack(sp.CASADI, _express(frame, oMi, vel[j], "world_aligned")))
        al.append(sp.pack(sp.CASADI, _express(frame, oMi, acc[j], "local")))
    return casadi.Function("all_frames", [q, v, a],
                           [casadi.horzcat(*Rs), casadi.horzcat(*ps), casadi.horzcat(*vl),
                            casadi.horzcat(*vw), casadi.horzcat(*al)],
                           ["q", "v", "a"], ["R", "p", "v_local", "v_world", "a_local"])


def _jt_function(tree, frame_id):
    import casadi

    from .rnea import frame_jacobian_transpose_times

    q, w = casadi.SX.sym("q", tree.nq), casadi.SX.sym("w", 6)
    return casadi.Function("jt", [q, w], [frame_jacobian_transpose_times(tree, q, frame_id, w)])


def _rnea_fext_frames(tree, frame_ids):
    import casadi

    from .rnea import rnea

    q, v, a = (casadi.SX.sym(n, s) for n, s in (("q", tree.nq), ("v", tree.nv), ("a", tree.nv)))
    fs = [casadi.SX.sym(f"f{i}", 6) for i in range(len(frame_ids))]
    tau = rnea(tree, q, v, a, fext=dict(zip(frame_ids, fs)))
    return casadi.Function("rnea_fext_frames", [q, v, a, *fs], [tau])


def check_model(robot, samples: int = 20, seed: int = 0) -> dict:
    """Worst relative errors against Pinocchio: {"nv", "samples", "max_<quantity>", ...}."""
    import pinocchio as pin

    from .functions import SymbolicModel

    sm = SymbolicModel.for_robot(robot)
    tree, model = sm.tree, robot.model
    data = model.createData()
    N = samples
    Q, V, A, rng = random_states(robot, N, seed)
    col = lambda X, k: np.asarray(X)[:, k]  # noqa: E731
    err: dict[str, float] = {}

    def record(name, value):
        err[name] = max(err.get(name, 0.0), value)

    # Inverse dynamics, without and with external wrenches.
    tau = np.asarray(sm.rnea.map(N)(Q, V, A))
    for k in range(N):
        record("max_rnea", relative_error(tau[:, k], pin.rnea(model, data, Q[:, k], V[:, k], A[:, k])))
    frame_ids = [c.frame_id for c in robot.contacts.values()] or [model.nframes - 1]
    W = [rng.normal(size=(6, N)) * np.array([[100.0] * 3 + [10.0] * 3]).T for _ in frame_ids]
    fun = sm.rnea_fext if robot.contacts else _rnea_fext_frames(tree, frame_ids)
    tau_f = np.asarray(fun.map(N)(Q, V, A, *W))
    for k in range(N):
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for fid, w in zip(frame_ids, W):
            frame = model.frames[fid]
            fext[frame.parentJoint] += frame.placement.act(pin.Force(w[:, k]))
        ref = pin.rnea(model, data, Q[:, k], V[:, k], A[:, k], fext)
        record("max_rnea_fext", relative_error(tau_f[:, k], ref))

    # Derivatives in the tangent space.
    nv = model.nv
    dq, dv, da = (np.asarray(x) for x in sm.rnea_derivatives.map(N)(Q, V, A))
    for k in range(N):
        ref = pin.computeRNEADerivatives(model, data, Q[:, k], V[:, k], A[:, k])
        sl = slice(k * nv, (k + 1) * nv)
        for name, ours, r in (("dq", dq, ref[0]), ("dv", dv, ref[1]), ("da", da, ref[2])):
            record(f"max_drnea_{name}", relative_error(ours[:, sl], r))

    # Frames, centre of mass, J^T w.
    nf = model.nframes
    R, P, VL, VW, AL = (np.asarray(x) for x in _frames_function(tree).map(N)(Q, V, A))
    com = np.asarray(sm.com.map(N)(Q))
    jt_frame = frame_ids[0]
    Wj = rng.normal(size=(6, N))
    jt = np.asarray(_jt_function(tree, jt_frame).map(N)(Q, Wj))
    for k in range(N):
        q = Q[:, k]
        pin.forwardKinematics(model, data, q, V[:, k], A[:, k])
        pin.updateFramePlacements(model, data)
        for fid in range(nf):
            c = k * nf + fid
            record("max_frame_placement",
                   max(relative_error(R[:, 3 * c:3 * c + 3], data.oMf[fid].rotation),
                       relative_error(P[:, c], data.oMf[fid].translation)))
            record("max_frame_velocity", max(
                relative_error(VL[:, c], pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector),
                relative_error(VW[:, c], pin.getFrameVelocity(
                    model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector)))
            record("max_frame_acceleration", relative_error(
                AL[:, c], pin.getFrameAcceleration(model, data, fid, pin.LOCAL).vector))
        record("max_com", relative_error(com[:, k], pin.centerOfMass(model, data, q)))
        J = pin.computeFrameJacobian(model, data, q, jt_frame, pin.LOCAL)
        record("max_jacobian_transpose", relative_error(jt[:, k], J.T @ Wj[:, k]))

    # Floating base held by each contact, and the wrench that balances the base rows.
    if robot.floating_base:
        for name, contact in robot.contacts.items():
            _check_support(sm, robot, name, contact.frame_id, Q, V, A, rng, record)
    out = {"nv": int(nv), "samples": int(N)}
    out.update(err)
    return out


def _check_support(sm, robot, name, fid, Q, V, A, rng, record):
    import pinocchio as pin

    model, data, N = robot.model, robot.model.createData(), Q.shape[1]
    Rf = np.hstack([pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3)) for _ in range(N)])
    pf = rng.uniform(-1.0, 1.0, (3, N))
    out = sm.support_base(name).map(N)(Rf, pf, Q[7:], V[6:], A[6:])
    Rb, pb, vb, ab, Rbf, pbf = (np.asarray(x) for x in out)
    tau_base = np.zeros((6, N))
    states = []
    for k in range(N):
        quat = pin.Quaternion(Rb[:, 3 * k:3 * k + 3]).coeffs()
        q = np.concatenate([pb[:, k], quat, Q[7:, k]])
        v = np.concatenate([vb[:, k], V[6:, k]])
        a = np.concatenate([ab[:, k], A[6:, k]])
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        record("max_support_base", max(
            relative_error(data.oMf[fid].rotation, Rf[:, 3 * k:3 * k + 3]),
            relative_error(data.oMf[fid].translation, pf[:, k]),
            relative_error(pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector, np.zeros(6)),
            relative_error(pin.getFrameAcceleration(model, data, fid, pin.LOCAL).vector, np.zeros(6))))
        tau_base[:, k] = pin.rnea(model, data, q, v, a)[:6]
        states.append((q, v, a))
    f = np.asarray(sm.support_wrench(name).map(N)(Rbf, pbf, tau_base))
    frame = model.frames[fid]
    for k, (q, v, a) in enumerate(states):
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[frame.parentJoint] = frame.placement.act(pin.Force(f[:, k]))
        rows = pin.rnea(model, data, q, v, a, fext)[:6]
        record("max_support_wrench", float(np.max(np.abs(rows)) / max(1.0, np.max(np.abs(tau_base[:, k])))))
