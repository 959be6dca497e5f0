"""Every supported joint kind, on a synthetic Pinocchio model built here (random placements and
inertias): PX, PY, PZ, RX, RY, RZ, revolute and prismatic about unaligned axes (and about -z),
with a fixed base and with a free-flyer. Errors relative with a floor of 1, bound 1e-10."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from motionopt.dynamics import rnea as dyn
from motionopt.dynamics.tangent import integrate_jacobian
from motionopt.dynamics.tree import KinematicTree
from motionopt.core.errors import UserError

TOL = 1e-10


def err(ours, ref):
    ref = np.asarray(ref, dtype=float)
    ours = np.asarray(ours, dtype=float).reshape(ref.shape)
    return float(np.max(np.abs(ours - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def synthetic_model(floating: bool, seed: int = 0):
    rng = np.random.default_rng(seed)

    def placement():
        return pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)), rng.uniform(-0.3, 0.3, 3))

    def inertia():
        return pin.Inertia(float(rng.uniform(0.5, 3.0)), rng.uniform(-0.1, 0.1, 3),
                           np.diag(rng.uniform(0.01, 0.05, 3)))

    unit = rng.normal(size=3)
    unit /= np.linalg.norm(unit)
    other = rng.normal(size=3)
    other /= np.linalg.norm(other)
    joints = [pin.JointModelPX(), pin.JointModelRZ(), pin.JointModelPY(), pin.JointModelRX(),
              pin.JointModelPZ(), pin.JointModelRY(), pin.JointModelRevoluteUnaligned(unit),
              pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, -1.0])),
              pin.JointModelPrismaticUnaligned(other)]
    model = pin.Model()
    parent = 0
    if floating:
        parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
        model.appendBodyToJoint(parent, inertia(), pin.SE3.Identity())
    ids = []
    for k, jm in enumerate(joints):
        # a branch: the last three joints hang from the second one
        par = parent if k == 0 else (ids[1] if k == 6 else ids[-1])
        jid = model.addJoint(par, jm, placement(), f"j{k}")
        model.appendBodyToJoint(jid, inertia(), pin.SE3.Identity())
        ids.append(jid)
    for jid in (ids[5], ids[-1]):
        model.addFrame(pin.Frame(f"tip{jid}", jid, 0, placement(), pin.FrameType.OP_FRAME))
    return model


def random_state(model, rng, floating):
    q = rng.uniform(-1.0, 1.0, model.nq)
    if floating:
        q[3:7] /= np.linalg.norm(q[3:7])
    return q, rng.normal(size=model.nv), rng.normal(size=model.nv)


@pytest.mark.parametrize("floating", [False, True])
def test_every_joint_kind_against_pinocchio(floating):
    model = synthetic_model(floating)
    data = model.createData()
    tree = KinematicTree.from_model(model)
    kinds = [(j.kind, j.axis_index) for j in tree.joints[1 + floating:]]
    assert kinds == [("prismatic", 0), ("revolute", 2), ("prismatic", 1), ("revolute", 0),
                     ("prismatic", 2), ("revolute", 1), ("revolute", None), ("revolute", 2),
                     ("prismatic", None)]
    q, v, a = (ca.SX.sym(n, s) for n, s in (("q", model.nq), ("v", model.nv), ("a", model.nv)))
    tips = [f.name for f in model.frames if f.name.startswith("tip")]
    fids = [model.getFrameId(n) for n in tips]
    ws = [ca.SX.sym(f"w{i}", 6) for i in range(len(fids))]
    tau = dyn.rnea(tree, q, v, a, fext=dict(zip(fids, ws)))
    J = ca.jacobian(tau, ca.vertcat(q, v, a))
    dq = ca.mtimes(J[:, :model.nq], integrate_jacobian(tree, q))
    f = ca.Function("f", [q, v, a, *ws], [tau, dq, J[:, model.nq:model.nq + model.nv],
                                          J[:, model.nq + model.nv:]])
    g = ca.Function("g", [q, v], [ca.vertcat(*dyn.frame_placement(tree, q, fids[1])[0].elements()),
                                  dyn.frame_placement(tree, q, fids[1])[1],
                                  dyn.frame_velocity(tree, q, v, fids[1], "world_aligned"),
                                  dyn.center_of_mass(tree, q)])
    rng = np.random.default_rng(1)
    for _ in range(5):
        qn, vn, an = random_state(model, rng, floating)
        wn = [rng.normal(size=6) for _ in fids]
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for fid, w in zip(fids, wn):
            fr = model.frames[fid]
            fext[fr.parentJoint] += fr.placement.act(pin.Force(w))
        out = f(qn, vn, an, *wn)
        assert err(out[0], pin.rnea(model, data, qn, vn, an, fext)) <= TOL
        ref = pin.computeRNEADerivatives(model, data, qn, vn, an, fext)
        for ours, r in zip(out[1:], ref):
            assert err(ours, r) <= TOL
        R, p, vel, com = g(qn, vn)
        pin.forwardKinematics(model, data, qn, vn)
        pin.updateFramePlacements(model, data)
        assert err(np.asarray(R).reshape(3, 3, order="F"), data.oMf[fids[1]].rotation) <= TOL
        assert err(p, data.oMf[fids[1]].translation) <= TOL
        assert err(vel, pin.getFrameVelocity(model, data, fids[1], pin.LOCAL_WORLD_ALIGNED).vector) <= TOL
        assert err(com, pin.centerOfMass(model, data, qn)) <= TOL


def test_support_base_through_every_joint_kind():
    model = synthetic_model(True, seed=3)
    data = model.createData()
    tree = KinematicTree.from_model(model)
    fid = [f.id for f in tree.frames if f.name.startswith("tip")][-1]  # through the unaligned joints
    rng = np.random.default_rng(4)
    for _ in range(5):
        qn, vn, an = random_state(model, rng, True)
        oMf = (pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, 3)), rng.normal(size=3))
        (R, p), bv, ba = dyn.support_base_state(tree, fid, oMf, qn[7:], vn[6:], an[6:])
        q = np.concatenate([p, pin.Quaternion(R).coeffs(), qn[7:]])
        pin.forwardKinematics(model, data, q, np.r_[bv, vn[6:]], np.r_[ba, an[6:]])
        pin.updateFramePlacements(model, data)
        assert err(data.oMf[fid].rotation, oMf[0]) <= TOL and err(data.oMf[fid].translation, oMf[1]) <= TOL
        assert np.abs(pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector).max() <= TOL
        assert np.abs(pin.getFrameAcceleration(model, data, fid, pin.LOCAL).vector).max() <= TOL


def test_unsupported_joint_is_a_user_error_naming_it():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(UserError, match="joint 'ball' .*JointModelSpherical"):
        KinematicTree.from_model(model)
