"""The ground-clearance, rest-contact and carried-object families on hand-made motions (no solve):
their rows against Pinocchio numbers computed here, the dense check finding a planted violation at
the instant and with the value Pinocchio gives, and the object's weight and internal grasp wrench
in the contact wrenches (tests/dense_cases.py)."""

import numpy as np
import pinocchio as pin
import pytest

from motionopt.problem.terms import clearance_ramp
from motionopt.verify.verify import PointNumeric, verify

from dense_cases import (bumped_coefficients, dense_grid, frame_world, hand_made_solution,
                         mini_problem)

DENSE = 4
T = 0.8
# the kicking sole tips about its ankle without lifting: a corner goes below the ground
SWING = {"left_ankle_pitch": 0.3}


def test_clearance_ramp_is_zero_at_placements_and_the_margin_between():
    # at a placement the study's equalities hold the sole on the ground: no clearance row there
    assert clearance_ramp(0.0, [0.0, 1.0], 0.005, 0.2) < -0.5
    assert clearance_ramp(1.0, [0.0, 1.0], 0.005, 0.2) < -0.5
    assert clearance_ramp(1e-6, [0.0, 1.0], 0.005, 0.2) == pytest.approx(0.005 * (1e-6 / 0.2) ** 3)
    assert clearance_ramp(0.5, [0.0, 1.0], 0.005, 0.2) == 0.005
    assert clearance_ramp(0.1, [0.0, 1.0], 0.005, 0.2) == pytest.approx(0.005 * 0.5 ** 3)
    assert clearance_ramp(0.3, [], 0.005, 0.2) == 0.005  # never placed: the margin throughout


def test_ground_clearance_dense_check_finds_the_lowest_corner():
    """Rows = height of each sole corner above the ground minus the ramped margin; the dense check
    reports the worst shortfall (relative to the 1 cm limit) at the instant Pinocchio finds it."""
    problem = mini_problem([{"type": "ground_clearance", "name": "clear", "margin": 0.005, "ramp": 0.2}])
    (block,) = [b for b in problem.terms.blocks if b.family == "ground_clearance"]
    assert block.name == "clear:left_foot" and block.n_params == 1
    sol = hand_made_solution(problem, bumped_coefficients(problem, SWING), T)
    sole = problem.robot.contacts["left_foot"].sole
    s = dense_grid(problem, DENSE)
    shortfall = []
    for si in s:
        R, p, _ = frame_world(problem, sol, si, "left_sole")
        z = (sole.corners() @ R.T + p)[:, 2]
        shortfall.append(max(0.0, float(np.max(clearance_ramp(si, [0.0, 1.0], 0.005, 0.2) - z))))
    assert shortfall[0] == shortfall[-1] == 0.0  # placed: nothing asked
    k = int(np.argmax(shortfall))
    assert 0 < k < len(s) - 1 and shortfall[k] > 0.002  # the planted dip: interior, millimetres
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    assert ver.families["ground_clearance"] == pytest.approx(shortfall[k] / 0.01, rel=1e-9)
    assert ver.terms_at["clear:left_foot"] == pytest.approx(s[k], abs=1e-12)


def test_rest_contacts_limit_internal_forces_and_the_rest_cop():
    """Double support at rest: a sideways squeeze between the feet (internal, it cancels in the
    total) beyond 10% of the normal force, and a CoP pushed within 20% of the sole's edge, are
    violations at the rest instants only, with Pinocchio's values."""
    problem = mini_problem([{"type": "rest_contacts", "name": "rest"}], contacts=["right_foot", "left_foot"],
                           closure="equality", final_posture="initial")
    blocks = {b.name: b for b in problem.terms.blocks if b.family == "rest_contacts"}
    assert set(blocks) == {"rest:right_foot", "rest:left_foot"}
    assert blocks["rest:left_foot"].at == (0.0, 1.0)
    lay = problem.layout
    squeeze = np.zeros((lay.n_wrench_coef, 6))
    squeeze[:, 2] = 0.5 * problem.robot.total_mass * 9.81
    squeeze[:, 1] = 40.0          # the left foot pushed sideways by 40 N
    sol = hand_made_solution(problem, bumped_coefficients(problem, {}), T, {"left_foot": squeeze})
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    weight = problem.robot.total_mass * 9.81
    point = PointNumeric(problem, sol, 0.0)
    f = point.wrench("left_foot")
    expected_tangential = ((f[0] ** 2 + f[1] ** 2) - 0.01 * f[2] ** 2) / weight / weight
    assert expected_tangential > 0.01
    # the support foot balances the squeeze: both feet violate the ratio by the same amount
    fs = point.wrench("right_foot")
    assert fs[1] == pytest.approx(-40.0, abs=1e-6)
    assert ver.terms["rest:left_foot"] >= expected_tangential * (1 - 1e-9)
    # the summary's measured rest state: 40 N sideways over the left foot's normal force
    assert ver.rest["start"]["left_foot"]["tangential_ratio"] == pytest.approx(
        np.hypot(f[0], f[1]) / f[2], rel=1e-12)
    assert ver.rest["start"]["left_foot"]["tangential_ratio"] > 0.1
    assert ver.terms_at["rest:left_foot"] in (0.0, 1.0)
    # without the squeeze the feet share the weight and nothing is violated
    share = np.zeros((lay.n_wrench_coef, 6))
    share[:, 2] = 0.5 * weight
    ok = verify(problem, hand_made_solution(problem, bumped_coefficients(problem, {}), T,
                                            {"left_foot": share}), dense_factor=DENSE, tol=0.0)
    assert ok.families["rest_contacts"] == 0.0


@pytest.fixture(scope="module")
def lift_problem():
    from optim_cases import bent_lift_problem

    return bent_lift_problem()


def test_carried_object_weight_reaches_the_ground_and_the_grasp_is_internal(lift_problem):
    """At rest, the ground wrenches carry (robot + object) g whatever the grasp wrench (an
    internal wrench); the object adds its mass to the model's; the hands stay on the grasp."""
    from motionopt.model import load_robot

    problem = lift_problem
    robot = problem.robot
    bare = load_robot("talos")
    assert robot.total_mass == pytest.approx(bare.total_mass + 8.0, abs=1e-9)
    assert problem.object["mass"] == 8.0 and problem.object["size"] == [0.3, 0.3, 0.3]
    lay = problem.layout
    assert lay.wrench_contacts == ("left_foot", "grasp:gripper_right_base_link")
    g = 9.81
    feet = np.zeros((lay.n_wrench_coef, 6))
    feet[:, 2] = 0.4 * robot.total_mass * g
    for grasp in (np.zeros(6), np.array([30.0, -120.0, 40.0, 2.0, -1.0, 3.0])):
        W = {"left_foot": feet, "grasp:gripper_right_base_link": np.tile(grasp, (lay.n_wrench_coef, 1))}
        sol = hand_made_solution(problem, np.tile(problem.initial_q[robot.q_index], (lay.n_coef, 1)),
                                 1.0, W)
        point = PointNumeric(problem, sol, 0.5)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, point.q_full)
        total = np.zeros(6)
        for c in ("right_foot", "left_foot"):
            M = data.oMf[robot.contacts[c].frame_id]
            total += M.act(pin.Force(point.wrench(c))).vector
        assert total[2] == pytest.approx((bare.total_mass + 8.0) * g, rel=1e-9)
        assert np.max(np.abs(total[:2])) < 1e-8  # nothing pushes the robot sideways at rest
        grasp_frame = robot.grasps["grasp:gripper_right_base_link"]
        err = pin.log6(data.oMf[grasp_frame.object_frame_id].actInv(data.oMf[grasp_frame.frame_id]))
        assert np.max(np.abs(err.vector)) < 1e-10


@pytest.mark.parametrize("motion, noted", [
    ({"free_initial": False, "final_posture": "initial"}, True),
    ({"free_initial": True, "final_posture": "initial"}, False),
])
def test_rest_cop_margin_on_one_foot_is_relaxed_only_for_a_given_posture(motion, noted):
    """On one foot at rest, a given posture fixes the CoP (the CoM's projection): the margin is
    what it allows, with a note; a posture the optimizer chooses (free_initial) keeps the asked
    margin and no note, and a final posture equal to that initial one (the kick) is asked only
    to stay on the sole: its CoP is the start's, which the start's row holds."""
    problem = mini_problem([{"type": "rest_contacts", "name": "rest", "cop_margin": 0.2}], **motion)
    notes = [n for n in problem.terms.notes if n.startswith("rest")]
    assert bool(notes) == noted
    if noted:  # mini_biped's initial posture stands on two feet: its CoM is off the support sole
        assert "infeasible as posed" in notes[0] or "what the posture allows" in notes[0]
    else:
        from types import SimpleNamespace

        from motionopt.problem.terms.rest import _fixed_rest_margin

        ctx = SimpleNamespace(config=problem.config)  # a chosen posture needs nothing else
        spec = {"type": "rest_contacts", "name": "rest"}
        assert _fixed_rest_margin(spec, ctx, "right_foot", 0.0, 0.2, problem.terms) == 0.2
        assert _fixed_rest_margin(spec, ctx, "right_foot", 1.0, 0.2, problem.terms) == 0.0
