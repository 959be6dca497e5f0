"""Hand-made motions and planted violations for the dense-check tests (no solve needed).

A test builds a small problem (`mini_problem`), a motion from its own spline coefficients
(`hand_made_solution`, `bumped_coefficients`), computes the quantity a constraint term constrains
with Pinocchio alone at the instants the dense check samples (`world_state`, `frame_world`), and
sets that term's bound between the largest and the second largest value (`plant_upper_bound`), so
exactly one instant violates it, by a known amount. `verify` must then name that instant and that
amount. Reusable for any constraint family: give `plant_upper_bound` the term's values.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from motionopt.problem.build import MotionProblem, build_problem
from motionopt.motion.solution import Solution

from optim_cases import study_config


def mini_problem(constraints: list[dict], *, criteria=None, constraint_points: int = 5,
                 convex_hull_limits: bool = True, **motion) -> MotionProblem:
    """mini_biped problem of studies/mini_kick.yaml with exactly the given constraint terms (and
    the kick's motion section updated by `motion`, e.g. contacts=[...], closure="equality")."""
    config = study_config("mini_kick")
    config["constraints"] = list(constraints)
    if criteria is not None:
        config["criteria"] = list(criteria)
    config["discretization"].update(constraint_points=constraint_points,
                                    convex_hull_limits=convex_hull_limits)
    config["motion"].update(motion)
    return build_problem(config)


def dense_grid(problem: MotionProblem, dense_factor: int) -> np.ndarray:
    """The s values `verify(problem, sol, dense_factor=...)` samples."""
    n_con = int(problem.config["discretization"]["constraint_points"])
    return np.linspace(0.0, 1.0, max(dense_factor * (n_con - 1) + 1, 2))


def bumped_coefficients(problem: MotionProblem, bumps: dict[str, float],
                        profile=(0.0, 0.0, 0.2, 0.7, 1.0, 0.5, 0.1, 0.0, 0.0)) -> np.ndarray:
    """(n_coef, n_joints) coefficients: the initial posture held, plus `amplitude * profile` on each
    joint of `bumps` (joint name -> amplitude [rad or m]). The default profile is zero on the first
    and last three coefficients, so the motion starts and ends at rest in the initial posture and
    moves in between, with one asymmetric bump."""
    robot, lay = problem.robot, problem.layout
    profile = np.asarray(profile, float)
    if len(profile) != lay.n_coef:
        raise ValueError(f"profile has {len(profile)} values, the layout {lay.n_coef} coefficients")
    C = np.tile(problem.initial_q[robot.q_index], (lay.n_coef, 1))
    for name, amplitude in bumps.items():
        C[:, robot.joint_names.index(name)] += amplitude * profile
    return C


def hand_made_solution(problem: MotionProblem, coefficients: np.ndarray, T: float,
                       wrenches: dict[str, np.ndarray] | None = None) -> Solution:
    """A Solution of `problem` from given joint coefficients (n_coef, n_joints), final time T [s],
    and wrench coefficients (contact -> (n_wrench_coef, 6), contact frame; zeros by default)."""
    lay = problem.layout
    W = {c: np.zeros((lay.n_wrench_coef, 6)) for c in lay.wrench_contacts}
    W.update(wrenches or {})
    return Solution(joint_names=problem.robot.joint_names, degree=problem.spline.degree,
                    coefficients=np.asarray(coefficients, float), T=float(T), wrench_coefficients=W)


def world_state(problem: MotionProblem, sol: Solution, s: float):
    """Full Pinocchio (q, v) at s = t / T: joints from the splines, free-flyer base from the support
    sole held at its world placement (numeric.support_base_state). No closing legs."""
    from motionopt.physics.numeric import support_base_state

    robot, setup = problem.robot, problem.setup
    if setup.closed_legs:
        raise ValueError("world_state does not close legs: use motion closure 'equality'")
    q, qd, qdd = (a[0] for a in sol.joints(np.array([s * sol.T])))
    fid = robot.contacts[setup.support].frame_id
    qf, vf, _ = support_base_state(robot, fid, setup.support_placement, q, qd, qdd)
    return qf, vf


def frame_world(problem: MotionProblem, sol: Solution, s: float, frame: str):
    """(R, p, v) of a frame at s by Pinocchio on a fresh data: world rotation, position, and the
    linear velocity of its origin in world axes."""
    import pinocchio as pin

    robot = problem.robot
    qf, vf = world_state(problem, sol, s)
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, qf, vf)
    fid = robot.frame_id(frame)
    M = pin.updateFramePlacement(robot.model, data, fid)
    v = pin.getFrameVelocity(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    return M.rotation.copy(), M.translation.copy(), np.array(v)


def com_world(problem: MotionProblem, sol: Solution, s: float) -> np.ndarray:
    import pinocchio as pin

    qf, _ = world_state(problem, sol, s)
    return np.array(pin.centerOfMass(problem.robot.model, problem.robot.new_data(), qf))


def plant_upper_bound(values, s_values, *, limit: float):
    """Bound that only the largest of `values` (one per instant of `s_values`) exceeds: halfway
    between it and the second largest. Returns (bound, s of the violating instant, its relative
    violation (value - bound) / limit). Asserts that instant is not the last one sampled: a check
    reading the workspace of the last point built (the bug this guards against) would miss it."""
    values = np.asarray(values, float)
    order = np.argsort(values)
    k, second = order[-1], values[order[-2]]
    assert k != len(values) - 1, "the planted instant must not be the last one sampled"
    assert values[k] - second > 1e-6 * max(1.0, abs(values[k])), "no clear largest value"
    bound = 0.5 * (values[k] + second)
    return bound, float(s_values[k]), (values[k] - bound) / limit


def with_bounds(problem: MotionProblem, term: str, lb=None, ub=None) -> MotionProblem:
    """The problem with constraint term `term`'s row bounds replaced (arrays of the block's size)."""
    blocks = []
    found = False
    for b in problem.terms.blocks:
        if b.name == term:
            found = True
            b = dataclasses.replace(b, lb=b.lb if lb is None else np.asarray(lb, float),
                                    ub=b.ub if ub is None else np.asarray(ub, float))
        blocks.append(b)
    assert found, f"no term '{term}' in {[b.name for b in problem.terms.blocks]}"
    return dataclasses.replace(problem, terms=dataclasses.replace(problem.terms, blocks=blocks))
