"""A carried object held by both hands: the post stage's grasp wrench (Talos at half_sitting with a
rigid 8 kg box on both grippers, `numeric.with_object`), against Pinocchio's RNEA."""

import numpy as np
import pinocchio as pin
import pytest

from motionopt.physics import numeric
from motionopt.model import load_robot
from motionopt.post.grasps import choose_grasp_wrench, grasp_torque_map, worst_ratio
from motionopt.post.physics import full_state

HANDS = ["gripper_left_base_link", "gripper_right_base_link"]


def _holding_the_box(base, q_full):
    """(robot, meta) of `numeric.with_object`: Talos holding an 8 kg box between its hands at q_full."""
    data = base.new_data()
    pin.framesForwardKinematics(base.model, data, q_full)
    mid = 0.5 * (data.oMf[base.frame_id(HANDS[0])].translation + data.oMf[base.frame_id(HANDS[1])].translation)
    return numeric.with_object(base, HANDS, 8.0, 0.12 * np.eye(3), pin.SE3(np.eye(3), mid), q_full)


@pytest.fixture(scope="module")
def case():
    base = load_robot("talos")
    q_full = base.postures["half_sitting"]
    robot, _ = _holding_the_box(base, q_full)
    qj = q_full[robot.q_index]
    fid = robot.contacts["right_foot"].frame_id
    data = robot.new_data()  # the object's frames: a workspace of the robot carrying it
    pin.framesForwardKinematics(robot.model, data, q_full)
    placement = data.oMf[fid].copy()
    rng = np.random.default_rng(3)
    vj, aj = 0.3 * rng.standard_normal(robot.n_joints), 2.0 * rng.standard_normal(robot.n_joints)
    qf, vf, af = full_state(robot, "right_foot", placement, qj, vj, aj)
    # the left foot carries a fixed wrench, as a double support would
    feet = {"left_foot": np.array([0.0, 0.0, 300.0, 0.0, 0.0, 0.0])}
    tau0, B = grasp_torque_map(robot, qf, vf, af, "right_foot", feet, list(robot.grasps),
                               np.zeros(robot.n_joints))
    return robot, qf, vf, af, vj, feet, tau0, B


def rnea_torques(robot, qf, vf, af, support, wrenches):
    """Joint torques by Pinocchio's RNEA with the wrenches as external forces, the support's
    wrench from the base rows (independent of `numeric.support_wrench`)."""
    data = robot.model.createData()
    fext = numeric.contact_fext(robot, data, wrenches)
    base = np.array(pin.rnea(robot.model, data, qf, vf, af, fext))
    pin.computeJointJacobians(robot.model, data, qf)
    pin.framesForwardKinematics(robot.model, data, qf)
    J = pin.getFrameJacobian(robot.model, data, robot.contacts[support].frame_id, pin.LOCAL)
    w_s = np.linalg.solve(J[:, :6].T, base[:6])
    return (base - J.T @ w_s)[robot.v_index], w_s


def test_chosen_wrench_torques_match_rnea_and_stay_internal(case):
    robot, qf, vf, af, vj, feet, tau0, B = case
    (g,) = robot.grasps
    w, r, how = choose_grasp_wrench(robot, tau0, B, vj)
    tau_rnea, support_w = rnea_torques(robot, qf, vf, af, "right_foot", {**feet, g: w})
    assert np.max(np.abs(tau0 + B @ w - tau_rnea)) < 1e-8 * np.max(np.abs(tau_rnea))
    assert abs(worst_ratio(robot, tau_rnea, vj) - r) < 1e-9
    # internal: the support wrench is the one without any grasp wrench (the object's whole
    # wrench, gravity and inertia, is what the two hands together take from it)
    _, support_0 = rnea_torques(robot, qf, vf, af, "right_foot", feet)
    assert np.max(np.abs(support_w - support_0)) < 1e-8 * np.max(np.abs(support_0))


def test_chosen_wrench_beats_one_hand_and_a_given_one(case):
    robot, qf, vf, af, vj, feet, tau0, B = case
    one_hand = worst_ratio(robot, tau0, vj)          # no grasp wrench: the first hand carries all
    w, r, how = choose_grasp_wrench(robot, tau0, B, vj)
    assert r < one_hand
    # a given wrench that is outside the limits is replaced by a better one; one inside is kept
    bad = np.array([0.0, 0.0, 200.0, 0.0, 0.0, 0.0])
    w2, r2, how2 = choose_grasp_wrench(robot, tau0, B, vj, prefer=bad)
    assert r2 <= min(worst_ratio(robot, tau0 + B @ bad, vj), one_hand) and how2 != "preferred"
    if r <= 1.0:
        w3, r3, how3 = choose_grasp_wrench(robot, tau0, B, vj, prefer=w)
        assert how3 == "preferred" and np.array_equal(w3, w)


def _lp_optimum(robot, tau0, B, qd) -> float:
    """The smallest worst ratio over all wrenches, by HiGHS's interior-point method (the code
    uses its simplex): min t s.t. |tau0 + B w| <= t u_max, |tau0 + B w + k qd| <= t u_max."""
    from scipy.optimize import linprog

    act = robot.actuators
    m = B.shape[1]
    A, b = [], []
    for shift in (np.zeros_like(tau0), act.u_max / act.qd_max * qd):
        for sgn in (1.0, -1.0):
            A.append(np.hstack([sgn * B, -act.u_max[:, None]]))
            b.append(-sgn * (tau0 + shift))
    lp = linprog(np.r_[np.zeros(m), 1.0], A_ub=np.vstack(A), b_ub=np.concatenate(b),
                 bounds=[(None, None)] * m + [(0, None)], method="highs-ipm")
    assert lp.status == 0
    return float(lp.fun)


def test_minimax_is_the_smallest_worst_ratio(case):
    """On limits where the grasp wrench decides (the arms' limits scaled down, every other
    joint's up, so the worst joint is one the wrench moves) the chosen wrench's worst ratio is
    the LP optimum found independently, and no random wrench around it does better."""
    robot, qf, vf, af, vj, feet, tau0, B = case
    from dataclasses import replace
    moved = np.abs(B).max(axis=1) > 1e-9 * np.abs(B).max()
    act = robot.actuators
    tight = replace(robot, actuators=replace(act, u_max=act.u_max * np.where(moved, 0.05, 100.0),
                                             qd_max=act.qd_max * np.where(moved, 1.0, 100.0)))
    w, r, how = choose_grasp_wrench(tight, tau0, B, vj)
    assert r > 1.0 and how == "minimax"
    tau = tau0 + B @ w
    t = tight.actuators
    per_joint = np.maximum(np.abs(tau), np.abs(tau + t.u_max / t.qd_max * vj)) / t.u_max
    assert moved[int(np.argmax(per_joint))]          # the wrench matters at the worst joint
    assert abs(r - _lp_optimum(tight, tau0, B, vj)) < 1e-6 * r
    assert r < 0.9 * worst_ratio(tight, tau0, vj)   # far better than one hand carrying it all
    rng = np.random.default_rng(0)
    for _ in range(200):
        trial = w + rng.standard_normal(6) * np.r_[5.0, 5.0, 5.0, 0.5, 0.5, 0.5]
        assert worst_ratio(tight, tau0 + B @ trial, vj) >= r * (1.0 - 1e-9)


def test_a_tie_to_round_off_keeps_the_earlier_candidate():
    """Where every wrench is optimal (the worst joint is one no wrench moves), two solvers'
    optima differ by round-off only: the earlier candidate (least squares) is kept."""
    from motionopt.post.grasps import TIE, _best

    a, b = np.zeros(6), np.ones(6)
    w, r, how = _best([(28.08429407048576, a, "least_squares"), (28.08429407048564, b, "minimax")])
    assert how == "least_squares" and np.array_equal(w, a)
    w, r, how = _best([(28.0 * (1 + 10 * TIE), a, "least_squares"), (28.0, b, "minimax")])
    assert how == "minimax"


def test_the_object_from_the_reference_meta_is_the_optimized_one():
    """`numeric.with_object_meta` on the JSON meta.object `with_object` wrote (a point folder's
    reference.npz) gives the same model, both hands' grasps included: `motionopt post` checks the
    robot the motion was optimized for without building its problem."""
    import json

    base = load_robot("talos")
    robot, meta = _holding_the_box(base, base.postures["half_sitting"])
    again = numeric.with_object_meta(base, json.loads(json.dumps(meta)))
    a, b = robot.model, again.model
    assert [f.name for f in a.frames] == [f.name for f in b.frames]
    assert all(np.array_equal(f.placement.homogeneous, g.placement.homogeneous) for f, g in zip(a.frames, b.frames))
    assert all(np.array_equal(i.toDynamicParameters(), j.toDynamicParameters())
               for i, j in zip(a.inertias, b.inertias))
    assert again.grasps == robot.grasps and len(again.grasps) == 1
