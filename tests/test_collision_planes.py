"""Self-collision rows with separating planes as variables (geometry/planes.py) on Talos, against
coal: the gap along any |n| <= 1 never overstates the hulls' distance, at coal's normal it is
within the soft minimum of it, the start planes are coal's normals; the block has one structure
(no per-point constants) and a relinearization leaves it as it is. No solve."""

import casadi as ca
import numpy as np
import pytest

from motionopt.geometry import collision_model
from motionopt.geometry.constraint import relinearized, support_configuration
from motionopt.geometry.distance import body_witnesses
from motionopt.geometry.planes import PLANE_SMOOTHING, VARS_PER_PAIR, block_pairs, plane_rows
from motionopt.problem.build import build_problem
from motionopt.problem.point import PointSymbols

from optim_cases import study_config

NAMES = ["base_link|arm_left_5_link", "leg_left_3_link|leg_right_3_link",
         "torso_2_link|arm_left_2_link", "leg_left_3_link|arm_left_7_link"]


@pytest.fixture(scope="module")
def kick_problem():
    config = study_config("kick")
    config["constraints"] = [c for c in config["constraints"] if c["type"] == "self_collision"]
    return build_problem(config)


@pytest.fixture(scope="module")
def cm(kick_problem):
    return collision_model(kick_problem.robot)


def _rows_function(problem, pairs):
    cm = collision_model(problem.robot)
    pt = PointSymbols(problem.setup)
    aux = ca.SX.sym("aux", VARS_PER_PAIR * len(pairs))
    frames = {k: int(problem.robot.model.getFrameId(b.joint)) for k, b in enumerate(cm.bodies)}
    rows = plane_rows(pt, cm, pairs, frames, aux, 1.0 / PLANE_SMOOTHING)
    return pt, ca.Function("rows", [pt.z, aux], [rows])


def _z(problem, pt, qj):
    n = problem.robot.n_joints
    return np.concatenate([qj, np.zeros(2 * n), np.zeros(pt.n_z - 3 * n - 1), [0.8]])


def _soft_slack(cm, pair) -> float:
    """The most the two soft extremes may understate the gap: log(vertices) smoothings each."""
    return sum(np.log(len(cm.bodies[b].vertices)) * PLANE_SMOOTHING for b in pair)


def test_plane_gap_bounds_coal_distance_for_any_normal_and_meets_it_at_coal_normal(kick_problem, cm):
    robot, setup = kick_problem.robot, kick_problem.setup
    pairs = [next(p for p in cm.pairs if cm.pair_name(p) == n) for n in NAMES]
    pt, rows = _rows_function(kick_problem, pairs)
    rng = np.random.default_rng(11)
    q0 = kick_problem.initial_q[robot.q_index].copy()
    arm = [robot.joint_names.index(f"arm_left_{i}_joint") for i in (1, 2, 4)]
    q0[arm] += np.array([0.0, 0.25, -0.6])  # the left arm in towards the hip and thigh
    for trial in range(12):
        q = q0 + (0 if trial == 0 else rng.normal(scale=0.05, size=len(q0)))
        truth = body_witnesses(cm, robot, support_configuration(robot, setup, q), pairs)
        at_coal = np.concatenate([truth[p].rotations[0].T @ truth[p].normal for p in pairs])
        values = np.array(rows(_z(kick_problem, pt, q), at_coal)).ravel()
        for k, p in enumerate(pairs):
            gap, unit = values[2 * k], values[2 * k + 1]
            assert unit == pytest.approx(1.0, abs=1e-9)
            d = truth[p].distance
            assert d - _soft_slack(cm, p) <= gap <= d + 1e-9, cm.pair_name(p)
        for _ in range(5):  # any other direction within the unit ball: never above the distance
            n = rng.normal(size=(len(pairs), 3))
            n *= rng.uniform(0.2, 1.0, size=(len(pairs), 1)) / np.linalg.norm(n, axis=1, keepdims=True)
            values = np.array(rows(_z(kick_problem, pt, q), n.ravel())).ravel()
            for k, p in enumerate(pairs):
                d = truth[p].distance
                # |n| < 1 scales a positive gap down; a negative one (penetration) is bounded by it
                assert values[2 * k] <= max(d, d * np.linalg.norm(n[k])) + 1e-9, cm.pair_name(p)


def test_the_block_starts_from_coal_normals_and_has_no_per_point_constants(kick_problem, cm):
    (block,) = [b for b in kick_problem.terms.blocks if b.family == "self_collision"]
    assert block.n_params == 0 and block.params is None and block.separate
    names = [label.rsplit(":", 1)[0] for label in block.labels[::2]]  # the block's pair order
    assert set(names) == block_pairs(block)
    assert block.n_aux == VARS_PER_PAIR * len(names) and len(block.lb) == 2 * len(names)
    assert block.aux_names[:3] == (f"{names[0]}:nx", f"{names[0]}:ny", f"{names[0]}:nz")

    from motionopt.optimize.solve import default_guess, solution_from_x

    sol = solution_from_x(kick_problem, default_guess(kick_problem), np.linspace(0, 1, 13))
    start = block.aux_init(sol, np.array([0.0, 0.5]))
    assert start.shape == (2, block.n_aux)
    robot, setup = kick_problem.robot, kick_problem.setup
    q, _, _ = sol.joints(np.array([0.5 * sol.T]))
    pairs = [next(p for p in cm.pairs if cm.pair_name(p) == n) for n in names]
    truth = body_witnesses(cm, robot, support_configuration(robot, setup, q[0]), pairs)
    for k, p in enumerate(pairs):
        expected = truth[p].rotations[0].T @ truth[p].normal
        assert np.allclose(start[1, 3 * k:3 * k + 3], expected / np.linalg.norm(expected), atol=1e-12)


def test_a_relinearization_keeps_the_plane_block_and_only_adds_named_pairs(kick_problem, cm):
    from motionopt.optimize.solve import default_guess, solution_from_x

    (block,) = [b for b in kick_problem.terms.blocks if b.family == "self_collision"]
    sol = solution_from_x(kick_problem, default_guess(kick_problem), np.linspace(0, 1, 13))
    again = relinearized(kick_problem, sol)
    (same,) = [b for b in again.terms.blocks if b.family == "self_collision"]
    assert same is block  # nothing to relinearize: the same rows, the same compiled functions
    far = next(cm.pair_name(p) for p in cm.pairs if cm.pair_name(p) not in block_pairs(block))
    grown = relinearized(kick_problem, sol, forced=[far])
    (more,) = [b for b in grown.terms.blocks if b.family == "self_collision"]
    assert block_pairs(more) == block_pairs(block) | {far} and more.key != block.key
