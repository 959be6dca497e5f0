"""toppra's torque constraint models dry friction as the optimizer does (eq. 4, atan), not with
toppra's u_d sign(q'), which jumps to u_d where the path comes to rest (mini_biped, single support)."""

import numpy as np
import pinocchio as pin
import pytest

from motionopt.physics import numeric
from motionopt.dynamics.friction import joint_friction
from motionopt.model import load_robot
from motionopt.post import check_path_toppra
from motionopt.post.physics import support_inverse_dynamics
from motionopt.post.resample import path_of
from motionopt.post.toppra_torque import dry_friction, torque_coefficients

C_R = 100.0


@pytest.fixture(scope="module")
def case():
    """A slow rest-to-rest min-jerk motion whose last sample keeps the optimizer's 1e-12 rad/s of
    speed noise, signed like the joint's torque (the lift's arm_right_5: +4.6e-13 rad/s)."""
    robot = load_robot("mini_biped")
    j = robot.joint_index
    q0 = robot.postures["crouch"][robot.q_index].copy()
    d = np.zeros(robot.n_joints)
    d[j("shoulder_pitch")], d[j("torso_tilt")] = -1.2, 0.3
    T, n = 2.0, 401
    tau = np.linspace(0.0, 1.0, n)
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    sd = (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / T
    sdd = (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / T ** 2
    q, v, a = q0 + np.outer(s, d), np.outer(sd, d), np.outer(sdd, d)
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(q0))
    placement = pin.SE3(np.eye(3), data.oMf[robot.contacts["left_foot"].frame_id].translation.copy())
    inv_dyn = support_inverse_dynamics(robot, "left_foot", placement)
    v[-1] = 1e-12 * np.sign(inv_dyn(q[-1], np.zeros_like(v[-1]), np.zeros_like(v[-1])))
    ref = numeric.reference_from_joint_motion(robot, T * tau, q, v, a, support="left_foot",
                                              support_placement=placement,
                                              meta={"support": "left_foot", "c_r": C_R})
    return robot, ref, inv_dyn


def eq4_torques(robot, ref, inv_dyn):
    """Rigid-body torque + eq. 4's dry term at every sample (the viscous term is not in toppra)."""
    act = robot.actuators
    rigid = np.array([inv_dyn(ref.q[k], ref.qd[k], ref.qdd[k]) for k in range(len(ref.t))])
    return rigid + joint_friction(ref.qd, np.zeros(robot.n_joints), act.u_d, C_R)


def test_coefficients_at_the_optimized_timing_are_rigid_body_plus_eq4(case):
    robot, ref, inv_dyn = case
    grid = path_of(ref).s
    a, b, c = torque_coefficients(lambda i, q, qd, qdd: inv_dyn(q, qd, qdd),
                                  dry_friction(robot.actuators.u_d, C_R), path_of(ref), grid)
    expected = eq4_torques(robot, ref, inv_dyn)
    # sd = 1, sdd = 0: toppra's torque is b + c; equal to eq. 4 evaluated directly to rounding
    assert np.max(np.abs(b + c - expected)) < 1e-9 * np.max(np.abs(expected))
    # at the rest end the dry term is 2 u_d / pi atan(1e-10), not u_d
    static = inv_dyn(ref.q[-1], np.zeros(robot.n_joints), np.zeros(robot.n_joints))
    assert np.max(np.abs(c[-1] - static)) < 1e-9


def test_rest_end_near_the_torque_limit_is_feasible(case):
    robot, ref, inv_dyn = case
    expected = np.abs(eq4_torques(robot, ref, inv_dyn))
    limits = np.maximum(expected.max(axis=0), 1.0) * 1.0005  # unloaded joints: 1 N m
    # precondition: some joint is most loaded at the rest end, within u_d of its limit there, so
    # toppra's u_d sign(1e-12) would empty the last gridpoint's set
    end_bound = expected[-1] + robot.actuators.u_d > limits
    assert end_bound.any()
    rep = check_path_toppra(ref, robot, torque_limits=limits, vel_limits=False, accel_limits=False,
                            post_check=False)
    fam = rep["families"]["torque"]
    assert fam["empty_gridpoints"] == 0
    assert fam["ok"] and rep["feasible"]["ok"]
