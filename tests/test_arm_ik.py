"""Closed-form arm IK of a second hand holding a carried object (dynamics/arm_ik.py) against
Pinocchio: the angles reproduce seeded postures of Talos' right arm, the symbolic closure of the
lift problem (joints and their s-derivatives) equals the Pinocchio twin numeric.close_chains, and
arms of other shapes are refused with the reason."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from motionopt.dynamics.arm_ik import arm_angles, arm_chain
from motionopt.dynamics.leg_ik import leg_chain
from motionopt.model import load_robot
from motionopt.problem.point import PointSymbols, tree_of


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def test_angles_reproduce_seeded_postures(talos):
    m, tree = talos.model, tree_of(talos)
    fid = m.getFrameId("gripper_right_base_link")
    chain = arm_chain(tree, fid)
    assert [talos.joint_names[d] for d in chain.dofs] == [f"arm_right_{i}_joint" for i in range(1, 8)]
    idx = talos.q_index[list(chain.dofs)]
    q0 = talos.postures["half_sitting"]
    rng = np.random.default_rng(11)
    data = m.createData()
    worst = 0.0
    hi = m.upperPositionLimit[idx] - 0.05
    hi[3] = chain.straight - 0.05  # the elbow bent the way it is at rest (as closing arms keep it)
    assert -0.2 < chain.straight < -0.1  # Talos: its elbow offsets make it straight at -0.149 rad
    for _ in range(12):
        q = q0.copy()
        q[idx] = np.clip(q[idx] + rng.normal(scale=0.3, size=7), m.lowerPositionLimit[idx] + 0.05, hi)
        pin.framesForwardKinematics(m, data, q)
        T, P = data.oMf[fid], data.oMi[chain.parent]
        # the elbow's Newton steps start 0.1 rad off (in a motion: the other arm's elbow)
        ang = np.array(arm_angles(chain, ca.DM(P.rotation), ca.DM(P.translation), ca.DM(T.rotation),
                                  ca.DM(T.translation), q[idx[2]], q[idx[3]] + 0.1)).ravel()
        worst = max(worst, float(np.max(np.abs(ang - q[idx]))))
    assert worst < 1e-9


def test_chains_of_other_shapes_are_refused(talos):
    tree = tree_of(talos)
    with pytest.raises(ValueError, match="hangs below 6 joints of the base; a closed-form arm needs 7"):
        arm_chain(tree, talos.model.getFrameId("left_sole_link"))  # a leg: six joints
    leg_chain(tree, talos.model.getFrameId("left_sole_link"))      # (which is a leg)
    # seven joints whose axes are not z, x, z, y, z, x, y: the head hangs below the torso (2 + 2)
    with pytest.raises(ValueError, match="hangs below 4 joints"):
        arm_chain(tree, talos.model.getFrameId("rgbd_link"))


@pytest.fixture(scope="module")
def lift():
    from optim_cases import bent_lift_problem

    return bent_lift_problem()


def test_symbolic_closure_equals_the_pinocchio_twin(lift):
    from motionopt.physics.numeric import close_chains

    setup, robot = lift.setup, lift.robot
    assert setup.grasps == ("grasp:gripper_right_base_link",)
    pt = PointSymbols(setup)
    f = ca.Function("closed", [pt.z], [pt.q, pt.q_s, pt.q_ss])
    n, T = robot.n_joints, 1.2
    q0 = lift.initial_q[robot.q_index]
    rng = np.random.default_rng(5)
    free = [j for j in range(n) if j not in setup.driven_dofs]
    _, chain, _ = setup.closed_arms[0]
    for _ in range(4):
        q, qd, qdd = q0.copy(), np.zeros(n), np.zeros(n)
        q[free] += rng.normal(scale=0.03, size=len(free))
        # with its upper-arm roll fixed, an arm cannot reach every hand placement: take the roll
        # of a reachable one (the whole arm solved by Pinocchio), as a feasible motion would
        q[chain.free] = _reachable_roll(robot, setup, q, chain)
        qd[free] = rng.normal(scale=0.3, size=len(free))
        qdd[free] = rng.normal(scale=1.0, size=len(free))
        z = np.concatenate([q, qd * T, qdd * T * T, np.zeros(pt.n_z - 3 * n - 1), [T]])
        qs, q_s, q_ss = (np.array(v).ravel() for v in f(z))
        qn, vn, an = close_chains(robot, setup, q, qd, qdd)
        assert np.max(np.abs(qs - qn)) < 1e-10
        assert np.max(np.abs(q_s / T - vn)) < 1e-8
        assert np.max(np.abs(q_ss / T ** 2 - an)) < 1e-6
        # the second hand sits on its grasp of the object, moving with it
        data = robot.model.createData()
        qf = robot.configuration(qn)
        pin.framesForwardKinematics(robot.model, data, qf)
        grasp = robot.grasps["grasp:gripper_right_base_link"]
        err = pin.log6(data.oMf[grasp.object_frame_id].actInv(data.oMf[grasp.frame_id])).vector
        assert np.max(np.abs(err)) < 1e-10


def _reachable_roll(robot, setup, q, chain):
    """The upper-arm roll with which the whole arm (7 joints, Pinocchio Newton) puts the second
    hand on its grasp of the object, the other joints as in q."""
    from motionopt.physics.numeric import close_legs, hold_frame, support_base_state

    grasp = next(iter(robot.grasps.values()))
    qj, _, _ = close_legs(robot, setup, q, 0 * q, 0 * q)
    qf, v, a = support_base_state(robot, robot.contacts[setup.support].frame_id,
                                  setup.support_placement, qj, 0 * q, 0 * q)
    dofs = list(chain.dofs)
    ok, _ = hold_frame(robot.model, robot.model.createData(), qf, v, a, grasp.frame_id, None,
                       robot.q_index[dofs], robot.v_index[dofs], tol=1e-12, max_iter=50,
                       target_frame=grasp.object_frame_id)
    assert ok
    return float(qf[robot.q_index[chain.free]])
