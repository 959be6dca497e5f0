"""Post-processing on mini_biped (free-flyer, supported by its left foot): references built with
numeric.reference_from_joint_motion, the checks compared with independent evaluations."""

import json

import numpy as np
import pinocchio as pin
import pytest

from motionopt.physics import numeric
from motionopt.core.errors import UserError
from motionopt.model import load_robot
from motionopt.post import (check_limits, check_path_toppra, post_process, retime,
                            write_post_report)
from motionopt.post.physics import derived_accel_limits, support_inverse_dynamics, support_placement
from motionopt.post.retime import reference_from_states

RATE = 200.0


def min_jerk(T, n):
    t = np.linspace(0.0, T, n)
    tau = t / T
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    sd = (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / T
    sdd = (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / T ** 2
    return t, s, sd, sdd


def flat_placement(robot, qj, contact):
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(qj))
    return pin.SE3(np.eye(3), data.oMf[robot.contacts[contact].frame_id].translation.copy())


def joint_motion(robot, T, double):
    """Rest-to-rest minimum-jerk motion. Single support: pelvis rolled over the left foot (CoM above
    the sole), right leg and arm swing. Double support: both feet down, torso and arm move."""
    j = robot.joint_index
    q0 = robot.postures["crouch"][robot.q_index].copy()
    q0[j("forearm_slide")] = 0.05
    d = np.zeros(robot.n_joints)
    if double:
        d[j("shoulder_pitch")], d[j("torso_tilt")], d[j("forearm_slide")] = -1.2, 0.3, 0.03
    else:
        q0[j("left_hip_roll")] = q0[j("right_hip_roll")] = 0.35
        d[j("right_hip_pitch")], d[j("right_knee")], d[j("shoulder_pitch")] = -0.5, 0.4, -1.0
    t, s, sd, sdd = min_jerk(T, int(round(T * RATE)) + 1)
    return t, q0 + np.outer(s, d), np.outer(sd, d), np.outer(sdd, d), flat_placement(robot, q0, "left_foot")


@pytest.fixture(scope="module")
def biped():
    return load_robot("mini_biped")


@pytest.fixture(scope="module")
def single(biped):
    t, q, v, a, placement = joint_motion(biped, 0.8, double=False)
    return numeric.reference_from_joint_motion(biped, t, q, v, a, support="left_foot",
                                               support_placement=placement, meta={"support": "left_foot"})


@pytest.fixture(scope="module")
def double(biped):
    t, q, v, a, placement = joint_motion(biped, 0.8, double=True)
    return reference_from_states(biped, t, q, v, a, support="left_foot", placement=placement,
                                 others=("right_foot",),
                                 meta={"support": "left_foot", "others": ["right_foot"]})


def test_single_support_reference_passes_and_cop_matches_numeric(biped, single):
    res = check_limits(single, biped)
    assert res["ok"], res
    foot = res["contacts"]["left_foot"]
    assert foot["ok"] and foot["loaded_fraction"] == 1.0
    # Independent twin: numeric's world CoP brought into the (flat) sole frame.
    placement = support_placement(biped, single, 0, "left_foot")
    local = np.array([placement.actInv(p) for p in single.cop["left_foot"]])
    sole = biped.contacts["left_foot"].sole
    rx = np.where(local[:, 0] >= 0, local[:, 0] / sole.x_pos, -local[:, 0] / sole.x_neg)
    ry = np.where(local[:, 1] >= 0, local[:, 1] / sole.y_pos, -local[:, 1] / sole.y_neg)
    assert foot["cop_x"]["worst_ratio"] == pytest.approx(rx.max(), rel=1e-9)
    assert foot["cop_y"]["worst_ratio"] == pytest.approx(ry.max(), rel=1e-9)
    w = single.wrenches["left_foot"]
    mu = biped.contacts["left_foot"].mu
    assert foot["friction_cone"]["worst_ratio"] == pytest.approx(
        np.max(np.hypot(w[:, 0], w[:, 1]) / (mu * w[:, 2])), rel=1e-12)


def test_fast_motion_fails_where_and_by_how_much(biped):
    t, q, v, a, placement = joint_motion(biped, 0.25, double=False)
    fast = numeric.reference_from_joint_motion(biped, t, q, v, a, support="left_foot",
                                               support_placement=placement)
    res = check_limits(fast, biped, tol=1e-3)
    assert not res["ok"]
    speed = np.abs(fast.qd) / biped.actuators.qd_max
    k, j = np.unravel_index(np.argmax(speed), speed.shape)
    assert res["joint_speed"]["worst_ratio"] == pytest.approx(speed.max())
    assert res["joint_speed"]["at"] == biped.joint_names[j] and res["joint_speed"]["index"] == k
    # shoulder_pitch: 1.875 * 1.0 rad / 0.25 s = 7.5 rad/s against qd_max 6 rad/s
    assert speed.max() == pytest.approx(7.5 / 6.0)
    assert not res["contacts"]["left_foot"]["ok"]  # the swing throws the CoP off the sole


def test_inverse_dynamics_callable_matches_reference_torques(biped, single):
    placement = support_placement(biped, single, 0, "left_foot")
    inv_dyn = support_inverse_dynamics(biped, "left_foot", placement)
    for k in (0, 37, 80, 160):
        tau = inv_dyn(single.q[k], single.qd[k], single.qdd[k]) + single.tau_friction[k]
        np.testing.assert_allclose(tau, single.tau[k], atol=1e-9)


def test_derived_accel_limits_are_u_max_over_inertia(biped, single):
    amax = derived_accel_limits(biped, single.q[::40])
    data = biped.new_data()
    M = pin.crba(biped.model, data, biped.configuration(single.q[0]))
    assert np.all(amax <= biped.actuators.u_max / np.diag(M)[biped.v_index] * (1 + 1e-12))


def test_toppra_single_support_inside_and_velocity_family_agrees(biped, single):
    res = check_path_toppra(single, biped, post_check=False)
    assert res["ok"] and res["feasible"]["ok"] and res["controllable"]["ok"]
    assert res["families"]["torque"]["empty_gridpoints"] == 0
    # The velocity family's tightest point is the sample where max_j |qd_j| / qd_max_j peaks.
    speed = check_limits(single, biped)["joint_speed"]["worst_ratio"]
    assert res["families"]["velocity"]["worst_ratio"] == pytest.approx(speed, rel=1e-6)
    to = res["time_optimal"]
    assert to["status"] == "ok" and 1.0 < to["ratio"] < 10.0
    assert "support 'left_foot'" in res["constraints"]["torque"]["inverse_dynamics"]


def test_toppra_double_support_and_fast_motion_outside(biped, double):
    res = check_path_toppra(double, biped, max_gridpoints=81, post_check=False)
    assert res["ok"]
    assert "least-squares" in res["constraints"]["torque"]["inverse_dynamics"]
    t, q, v, a, placement = joint_motion(biped, 0.25, double=False)
    fast = numeric.reference_from_joint_motion(biped, t, q, v, a, support="left_foot",
                                               support_placement=placement)
    res = check_path_toppra(fast, biped, support="left_foot", post_check=False)
    assert not res["ok"]
    assert res["families"]["velocity"]["worst_ratio"] == pytest.approx(7.5 / 6.0, rel=1e-6)


def test_retime_half_speed_biped(biped, single):
    half = retime(single, biped, factor=0.5, friction=False)
    assert half.duration == pytest.approx(2 * single.duration, rel=1e-12)
    even = slice(0, None, 2)
    np.testing.assert_allclose(half.q[even], single.q, atol=1e-12)
    np.testing.assert_allclose(half.qd[even], 0.5 * single.qd, atol=1e-12)
    np.testing.assert_allclose(half.qdd[even], 0.25 * single.qdd, atol=1e-9)
    np.testing.assert_allclose(half.base_twist[even], 0.5 * single.base_twist, atol=1e-10)
    np.testing.assert_allclose(half.base_pose[even], single.base_pose, atol=1e-12)
    # Rigid body: tau(q, f qd, f^2 qdd) = g(q) + f^2 (tau(q, qd, qdd) - g(q)).
    placement = support_placement(biped, single, 0, "left_foot")
    zeros = np.zeros_like(single.q)
    rigid = numeric.reference_from_joint_motion(biped, single.t, single.q, single.qd, single.qdd,
                                                support="left_foot", support_placement=placement,
                                                friction=False)
    static = numeric.reference_from_joint_motion(biped, single.t, single.q, zeros, zeros,
                                                 support="left_foot", support_placement=placement,
                                                 friction=False)
    np.testing.assert_allclose(half.tau[even], static.tau + 0.25 * (rigid.tau - static.tau), atol=1e-8)
    assert half.meta["retime"]["check"]["ok"]
    assert half.meta["friction"] is False


def test_retime_double_support_reproduces_then_shares(biped, double):
    same = retime(double, biped, factor=1.0)
    for name in ("left_foot", "right_foot"):
        np.testing.assert_allclose(same.wrenches[name], double.wrenches[name], atol=1e-8)
    np.testing.assert_allclose(same.tau, double.tau, atol=1e-8)
    half = retime(double, biped, factor=0.5)
    res = check_limits(half, biped)
    assert res["ok"]
    # The change of the base wrench is shared: both feet still carry about half the weight.
    weight = biped.total_mass * 9.81
    fz = half.wrenches["left_foot"][:, 2] + half.wrenches["right_foot"][:, 2]
    assert np.all(np.abs(fz / weight - 1) < 0.2)
    assert np.all(half.wrenches["right_foot"][:, 2] > 0.3 * weight)


def test_post_process_biped_end_to_end(biped, single, tmp_path):
    report = post_process(single, biped, {"toppra_gridpoints": 81, "rest_posture": "crouch"})
    assert report["reference"]["support"] == "left_foot"
    assert report["verdict"]["limits"] and report["verdict"]["toppra"]
    assert report["retime"][0]["factor"] == pytest.approx(0.5) and report["retime"][0]["ok"]
    tr = report["transitions"]
    assert tr["to_start"]["status"] == "ok" and tr["to_start"]["check"]["ok"]
    # Standing on the left foot in the crouch (CoM between the feet) is not balanced: the
    # transition's physics check says so.
    assert not tr["to_start"]["physics"]["ok"]
    assert report["ok"] is False
    back = json.loads(write_post_report(tmp_path / "post.json", report).read_text())
    assert back["toppra"]["not_in_toppra"] and back["verdict"] == report["verdict"]
    with pytest.raises(UserError):
        post_process(single, biped, {"rest_posture": "crouchh"})


def test_pulling_contact_fails_and_stays_json_safe(biped, single):
    from dataclasses import replace

    from motionopt.post import json_safe

    w = single.wrenches["left_foot"].copy()
    w[40:45, 2] = -5.0  # the ground pulls: no CoP, outside every cone
    bad = replace(single, wrenches={"left_foot": w})
    res = check_limits(bad, biped)
    foot = res["contacts"]["left_foot"]
    assert not res["ok"] and not foot["unilateral"]["ok"]
    assert foot["unilateral"]["min_fz"] == -5.0 and foot["unilateral"]["index"] == 40
    assert foot["cop_x"]["worst_ratio"] == np.inf and foot["friction_cone"]["worst_ratio"] == np.inf
    text = json.dumps(json_safe(res), allow_nan=False)
    assert json.loads(text)["contacts"]["left_foot"]["cop_x"]["worst_ratio"] is None
