"""Symbolic dynamics (CasADi SX) against Pinocchio's numerics at seeded random states.

Errors are relative to the reference's largest entry with a floor of 1: err = max|ours - ref| /
max(1, max|ref|). Agreement is ~1e-15 (same algorithm, same operation order); the bound is 1e-10.
"""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from motionopt.dynamics import rnea as dyn
from motionopt.dynamics.functions import SymbolicModel
from motionopt.dynamics.tangent import integrate_jacobian

TOL = 1e-10
N_STATES = 8


def err(ours, ref):
    ref = np.asarray(ref, dtype=float)
    ours = np.asarray(ours, dtype=float).reshape(ref.shape)  # casadi DM columns are (n, 1)
    return float(np.max(np.abs(ours - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def states(robot, seed, n=N_STATES):
    """n random (q, v, a): unit base quaternion, joints within limits, normal speeds/accelerations."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = pin.neutral(robot.model)
        if robot.floating_base:
            q[:3] = rng.uniform(-1, 1, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
        q[robot.q_index] = rng.uniform(robot.lower, robot.upper)
        out.append((q, rng.normal(size=robot.nv), rng.normal(size=robot.nv)))
    return out


def pin_fext(robot, wrenches):
    """Pinocchio per-joint forces from {frame_id: wrench in the frame}."""
    fext = [pin.Force.Zero() for _ in range(robot.model.njoints)]
    for fid, w in wrenches.items():
        frame = robot.model.frames[fid]
        fext[frame.parentJoint] += frame.placement.act(pin.Force(np.asarray(w, dtype=float)))
    return fext


@pytest.fixture(params=["talos", "mini_biped"])
def robot(request):
    return request.getfixturevalue(request.param)


@pytest.fixture(params=["talos", "mini_biped", "rotor"])
def any_robot(request):
    return request.getfixturevalue(request.param)


def test_tree_reads_joint_kinds(mini_biped, talos):
    sm = SymbolicModel.for_robot(mini_biped)
    kinds = {j.name: (j.kind, j.axis_index) for j in sm.tree.joints}
    assert kinds["root_joint"] == ("free-flyer", None)
    assert kinds["left_hip_roll"] == ("revolute", 0)
    assert kinds["torso_tilt"] == ("revolute", None)            # axis (0, 0.6, 0.8)
    assert kinds["forearm_slide"] == ("prismatic", 2)            # axis -z, aligned
    assert sm.tree.joints[mini_biped.model.getJointId("forearm_slide")].axis == (0.0, 0.0, -1.0)
    tree = SymbolicModel.for_robot(talos).tree
    fid = talos.contacts["left_foot"].frame_id
    path = tree.support_path(fid)
    assert [talos.model.names[j] for j in path] == ["root_joint"] + [f"leg_left_{i}_joint"
                                                                      for i in range(1, 7)]


def test_rnea_matches_pinocchio(any_robot):
    sm = SymbolicModel.for_robot(any_robot)
    data = any_robot.new_data()
    for q, v, a in states(any_robot, 1):
        assert err(sm.rnea(q, v, a), pin.rnea(any_robot.model, data, q, v, a)) <= TOL
        # the numeric path of the same code (floats, no casadi) too
        assert err(dyn.rnea(sm.tree, q, v, a), pin.rnea(any_robot.model, data, q, v, a)) <= TOL


def test_rnea_unnormalised_quaternion_as_pinocchio(robot):
    sm = SymbolicModel.for_robot(robot)
    data = robot.new_data()
    for q, v, a in states(robot, 2, n=3):
        q = q.copy()
        q[3:7] *= 1.37  # Eigen's rotation formula on a non-unit quaternion: not a rotation
        assert err(sm.rnea(q, v, a), pin.rnea(robot.model, data, q, v, a)) <= TOL


def test_rnea_with_contact_wrenches(robot):
    sm = SymbolicModel.for_robot(robot)
    data = robot.new_data()
    rng = np.random.default_rng(3)
    fids = [c.frame_id for c in robot.contacts.values()]
    for q, v, a in states(robot, 3):
        ws = [rng.normal(size=6) * 50 for _ in fids]
        ours = sm.rnea_fext(q, v, a, *ws)
        ref = pin.rnea(robot.model, data, q, v, a, pin_fext(robot, dict(zip(fids, ws))))
        assert err(ours, ref) <= TOL
    # tau = M a + h - sum J^T f, the brief's equation, with the frame Jacobian transpose product
    q, v, a = states(robot, 4, n=1)[0]
    w = rng.normal(size=6)
    fid = fids[0]
    with_f = dyn.rnea(sm.tree, q, v, a, fext={fid: w})
    jt = dyn.frame_jacobian_transpose_times(sm.tree, q, fid, w)
    J = pin.computeFrameJacobian(robot.model, data, q, fid, pin.LOCAL)
    assert err(jt, J.T @ w) <= TOL
    assert err(with_f, dyn.rnea(sm.tree, q, v, a) - jt) <= TOL


def test_integrate_jacobian_matches_finite_differences(robot):
    """T(q) = d(q (+) dq)/d dq at 0, against central differences of pin.integrate."""
    q = states(robot, 5, n=1)[0][0]
    T = integrate_jacobian(SymbolicModel.for_robot(robot).tree, q)
    eps = 1e-6
    fd = np.column_stack([(pin.integrate(robot.model, q, eps * e) - pin.integrate(robot.model, q, -eps * e))
                          / (2 * eps) for e in np.eye(robot.nv)])
    assert np.abs(T - fd).max() <= 1e-8  # central differences: O(eps^2) ~ 1e-12 plus rounding 1e-10


def test_rnea_derivatives_in_tangent_space(robot):
    sm = SymbolicModel.for_robot(robot)
    data = robot.new_data()
    for q, v, a in states(robot, 6, n=5):
        dq, dv, da = (np.asarray(x) for x in sm.rnea_derivatives(q, v, a))
        ref = pin.computeRNEADerivatives(robot.model, data, q, v, a)
        assert err(dq, ref[0]) <= TOL
        assert err(dv, ref[1]) <= TOL
        assert err(da, ref[2]) <= TOL


def test_frames_and_com(any_robot):
    sm = SymbolicModel.for_robot(any_robot)
    model, data = any_robot.model, any_robot.new_data()
    names = [f.name for f in model.frames]
    picked = names[-1:] + [c.frame for c in any_robot.contacts.values()] + names[len(names) // 2:][:1]
    for q, v, a in states(any_robot, 7, n=4):
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        for name in picked:
            fid = model.getFrameId(name)
            R, p = sm.frame_placement(name)(q)
            assert err(R, data.oMf[fid].rotation) <= TOL
            assert err(p, data.oMf[fid].translation) <= TOL
            for ref_name, rf in (("local", pin.LOCAL), ("world_aligned", pin.LOCAL_WORLD_ALIGNED)):
                twist = sm.frame_velocity(name, ref_name)(q, v)
                assert err(twist, pin.getFrameVelocity(model, data, fid, rf).vector) <= TOL
                acc = sm.frame_acceleration(name, ref_name)(q, v, a)
                assert err(acc, pin.getFrameAcceleration(model, data, fid, rf).vector) <= TOL
        assert err(sm.com(q), pin.centerOfMass(model, data, q)) <= TOL


def test_forward_pass_placements_and_twists(robot):
    sm = SymbolicModel.for_robot(robot)
    model, data = robot.model, robot.new_data()
    q, v, a = states(robot, 8, n=1)[0]
    base_M = (pin.Quaternion(q[3:7]).matrix(), q[:3])
    kin = dyn.forward_pass(sm.tree, base_M, v[:6], a[:6], q[7:], v[6:], a[6:])
    pin.forwardKinematics(model, data, q, v, a)
    for j in range(1, model.njoints):
        assert err(kin.oMi[j][0], data.oMi[j].rotation) <= TOL
        assert err(kin.oMi[j][1], data.oMi[j].translation) <= TOL
        assert err(kin.v[j], data.v[j].vector) <= TOL
        assert err(kin.a[j], data.a[j].vector) <= TOL


def _random_placement(rng):
    return pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3)), rng.uniform(-1, 1, 3)


def test_support_base_state_holds_the_frame(robot):
    """With the derived base, Pinocchio sees the support frame at oMf with zero twist and zero
    (LOCAL, spatial) acceleration."""
    sm = SymbolicModel.for_robot(robot)
    model, data = robot.model, robot.new_data()
    rng = np.random.default_rng(9)
    for cname, contact in robot.contacts.items():
        fun = sm.support_base(cname)
        for q, v, a in states(robot, 10, n=4):
            Rf, pf = _random_placement(rng)
            R, p, bv, ba, _, _ = (np.asarray(x) for x in fun(Rf, pf, q[7:], v[6:], a[6:]))
            qq = np.concatenate([p.ravel(), pin.Quaternion(R).coeffs(), q[7:]])
            vv = np.concatenate([bv.ravel(), v[6:]])
            aa = np.concatenate([ba.ravel(), a[6:]])
            pin.forwardKinematics(model, data, qq, vv, aa)
            pin.updateFramePlacements(model, data)
            fid = contact.frame_id
            assert err(data.oMf[fid].rotation, Rf) <= TOL
            assert err(data.oMf[fid].translation, pf) <= TOL
            assert np.abs(pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector).max() <= TOL
            assert np.abs(pin.getFrameAcceleration(model, data, fid, pin.LOCAL).vector).max() <= TOL
            # and rnea_from_base with that base equals Pinocchio's rnea at the full state
            tau = dyn.rnea_from_base(sm.tree, (R, p), bv, ba, q[7:], v[6:], a[6:])
            assert err(tau, pin.rnea(model, data, qq, vv, aa)) <= TOL


def test_support_wrench_cancels_the_base_rows(robot):
    sm = SymbolicModel.for_robot(robot)
    model, data = robot.model, robot.new_data()
    rng = np.random.default_rng(11)
    names = list(robot.contacts)
    support, other = names[0], names[1]
    fid_s, fid_o = robot.contacts[support].frame_id, robot.contacts[other].frame_id
    for q, v, a in states(robot, 12, n=4):
        Rf, pf = _random_placement(rng)
        (R, p), bv, ba, bMf = dyn.support_base_state(sm.tree, fid_s, (Rf, pf), q[7:], v[6:], a[6:],
                                                     with_frame_in_base=True)
        w_other = rng.normal(size=6) * 100
        tau = dyn.rnea_from_base(sm.tree, (R, p), bv, ba, q[7:], v[6:], a[6:], fext={fid_o: w_other})
        f = dyn.support_wrench(sm.tree, fid_s, bMf, tau[:6])
        f_sym = sm.support_wrench(support)(bMf[0], bMf[1], tau[:6])
        assert err(f_sym, f) <= TOL
        assert err(dyn.support_wrench(sm.tree, fid_s, None, tau[:6], qj=q[7:]), f) <= TOL
        qq = np.concatenate([p, pin.Quaternion(R).coeffs(), q[7:]])
        vv, aa = np.concatenate([bv, v[6:]]), np.concatenate([ba, a[6:]])
        rows = pin.rnea(model, data, qq, vv, aa, pin_fext(robot, {fid_s: f, fid_o: w_other}))[:6]
        assert np.abs(rows).max() <= TOL * max(1.0, np.abs(tau[:6]).max())


def test_rnea_base_function_matches_rnea(robot):
    sm = SymbolicModel.for_robot(robot)
    rng = np.random.default_rng(13)
    for q, v, a in states(robot, 14, n=3):
        ws = [rng.normal(size=6) for _ in robot.contacts]
        R = pin.Quaternion(q[3:7]).matrix()
        ours = sm.rnea_base(R, q[:3], v[:6], a[:6], q[7:], v[6:], a[6:], *ws)
        assert err(ours, sm.rnea_fext(q, v, a, *ws)) <= TOL


@pytest.mark.parametrize("mode", ["serial", "thread"])
def test_mapped_function_equals_unmapped(mini_biped, mode):
    sm = SymbolicModel.for_robot(mini_biped)
    sts = states(mini_biped, 15, n=6)
    Q, V, A = (np.column_stack(x) for x in zip(*sts))
    mapped = np.asarray(sm.rnea.map(len(sts), mode, 2)(Q, V, A) if mode == "thread"
                        else sm.rnea.map(len(sts), mode)(Q, V, A))
    for k, (q, v, a) in enumerate(sts):
        assert np.array_equal(mapped[:, k], np.asarray(sm.rnea(q, v, a)).ravel())
    dq = np.asarray(sm.rnea_derivatives.map(len(sts), "serial")(Q, V, A)[0])
    nv = mini_biped.nv
    assert np.array_equal(dq[:, nv:2 * nv], np.asarray(sm.rnea_derivatives(*sts[1])[0]))


def test_symbolic_model_is_cached_and_named(mini_biped):
    sm = SymbolicModel.for_robot(mini_biped)
    assert SymbolicModel.for_robot(mini_biped) is sm
    assert sm.rnea is sm.rnea
    assert sm.rnea.name_in() == ["q", "v", "a"] and sm.rnea.name_out() == ["tau"]
    assert sm.rnea_fext.name_in() == ["q", "v", "a", "f_left_foot", "f_right_foot"]
    assert sm.frame_placement("left_sole").name_out() == ["R", "p"]
    assert sm.com.name_out() == ["com"]
    assert sm.rnea.is_a("SXFunction")


def test_sx_graph_is_lean(talos):
    """Unit axes and identity rotations cost nothing: RNEA of the 36-dof Talos stays small."""
    n = SymbolicModel.for_robot(talos).rnea.n_instructions()
    assert n < 7000, n  # 6086 when written (5600 flops); Pinocchio's rnea does about as many


def test_numpy_and_symbolic_inputs_give_the_same_kinds(mini_biped):
    tree = SymbolicModel.for_robot(mini_biped).tree
    q, v, a = states(mini_biped, 16, n=1)[0]
    tau = dyn.rnea(tree, q, v, a)
    assert isinstance(tau, np.ndarray) and tau.shape == (mini_biped.nv,)
    qs = ca.SX.sym("q", mini_biped.nq)
    sym = dyn.rnea(tree, qs, v, a)
    assert isinstance(sym, ca.SX) and sym.shape == (mini_biped.nv, 1)
    assert err(ca.Function("f", [qs], [sym])(q), tau) <= TOL
