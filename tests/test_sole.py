"""Sole corners (`Sole.corners`) on a sole whose contact frame is z_surf above it (every shipped
robot has z_surf = 0, which hides the sign): the corners lie z_surf below the frame, and the
optimizer's ground_clearance rows and the simulation's clearance metric see the same corners."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from motionopt.dashboard.series import sole_corners_local
from motionopt.model.robot import Sole
from motionopt.problem.build import build_problem
from motionopt.simulate.metrics import sole_clearance
from motionopt.verify.verify import PointNumeric

from dense_cases import bumped_coefficients, hand_made_solution
from optim_cases import study_config

Z_SURF = 0.02  # m: the contact frame 2 cm above the sole (an ankle frame)
SOLE = Sole(x_neg=0.06, x_pos=0.10, y_neg=0.04, y_pos=0.05, z_surf=Z_SURF)


def test_corners_lie_z_surf_below_the_contact_frame_in_named_order():
    corners = SOLE.corners()
    assert corners.shape == (4, 3)
    assert np.all(corners[:, 2] == -Z_SURF)
    assert dict(zip(Sole.CORNERS, corners[:, :2].tolist())) == {
        "front_left": [0.10, 0.05], "front_right": [0.10, -0.04],
        "back_left": [-0.06, 0.05], "back_right": [-0.06, -0.04]}


def test_the_dashboard_takes_the_same_corners():
    polygon = sole_corners_local(SimpleNamespace(sole=SOLE))
    assert sorted(map(tuple, polygon)) == sorted(map(tuple, SOLE.corners()))
    x, y = polygon[:, 0], polygon[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)  # > 0: counter-clockwise
    assert area == pytest.approx((0.06 + 0.10) * (0.04 + 0.05))


@pytest.fixture(scope="module")
def raised(mini_biped):
    """mini_biped with every contact frame Z_SURF above its sole."""
    return replace(mini_biped, contacts={c: replace(ct, sole=replace(ct.sole, z_surf=Z_SURF))
                                         for c, ct in mini_biped.contacts.items()})


def test_ground_clearance_rows_and_simulate_metric_agree_below_the_frame(raised):
    """The mini kick's ground_clearance rows (clearance asked: 0) at mid-swing are the world
    heights of the corners z_surf below the sole frame, and their minimum is the clearance the
    simulate metrics measure on the same configuration."""
    config = study_config("mini_kick")
    config["constraints"] = [{"type": "ground_clearance", "name": "clear"}]
    problem = build_problem(config, robot=raised)
    (block,) = [b for b in problem.terms.blocks if b.family == "ground_clearance"]
    assert block.labels == Sole.CORNERS
    sol = hand_made_solution(problem, bumped_coefficients(problem, {"left_ankle_pitch": 0.3}), 0.8)
    point = PointNumeric(problem, sol, 0.5 * sol.T)
    rows = np.array(block.expr(point, np.zeros(1))).ravel()

    contact = raised.contacts[block.name.split(":")[1]]
    data = raised.new_data()
    pin.framesForwardKinematics(raised.model, data, point.q_full)
    oMf = data.oMf[contact.frame_id]
    expected = [oMf.act(np.array([x, y, -Z_SURF]))[2] for x, y in contact.sole.corners()[:, :2]]
    assert rows == pytest.approx(expected, abs=1e-12)

    reference = SimpleNamespace(t=np.zeros(1), q=point.q[None, :], base_pose=point.q_full[None, :7])
    assert sole_clearance(reference, raised, contact)[0] == pytest.approx(rows.min(), abs=1e-12)
