"""Where a solve starts and how an x is read: the default guess (the straight line between the
initial and final postures, extra contacts sharing the weight) and the solution of a decision
vector. Its own module so that the transcription (which completes a start with its own
variables) and the solve both use it without importing each other."""

from __future__ import annotations

import numpy as np

from ..motion.solution import Solution
from ..problem.build import MotionProblem


def default_guess(problem: MotionProblem) -> np.ndarray:
    """Constant posture at the initial configuration; extra contacts share the weight."""
    lay, robot = problem.layout, problem.robot
    q0 = problem.initial_q[robot.q_index]
    qf = problem.final_q[robot.q_index]
    ramp = problem.spline.greville()[:, None]
    C = q0[None, :] * (1 - ramp) + qf[None, :] * ramp
    wrenches = {}
    ground = [c for c in lay.wrench_contacts if c not in robot.grasps]  # grasps start at zero
    if ground:
        share = robot.total_mass * 9.81 / (len(ground) + 1)
        for c in ground:
            W = np.zeros((lay.n_wrench_coef, 6))
            W[:, 2] = share
            wrenches[c] = W
    return lay.x_from(C, wrenches, problem.duration)


def solution_from_x(problem: MotionProblem, x: np.ndarray, s_con: np.ndarray) -> Solution:
    lay = problem.layout
    T = float(x[lay.time_index]) if lay.free_time else problem.duration
    return Solution(joint_names=problem.robot.joint_names, degree=problem.spline.degree,
                    coefficients=lay.joint_coefficients(x), T=T,
                    wrench_coefficients=lay.wrench_coefficients(x), x=np.array(x), s_con=np.array(s_con),
                    closed_joints=tuple(problem.robot.joint_names[d] for d in problem.setup.driven_dofs))
