"""Post-processing on the rotor (one fixed-base joint, pure inertia J = 0.05 kg m^2, no gravity
torque, no friction, u_max = qd_max = 20): every figure has a closed form.

A rest-to-rest cubic q = D (3 tau^2 - 2 tau^3), tau = t / T has peak speed 1.5 D / T at T/2, peak
acceleration 6 D / T^2 at both ends, torque J qdd; under |u| <= u_max alone its time-optimal
duration is the bang-bang time 2 sqrt(D J / u_max).
"""

import json

import numpy as np
import pytest

from motionopt.physics import numeric
from motionopt.core.errors import UserError
from motionopt.model import load_robot
from motionopt.post import check_limits, check_path_toppra, post_process, retime, write_post_report
from motionopt.post.resample import HermitePath, const_accel_profile, uniform_grid

from optim_cases import rest_to_rest_cubic as cubic

J = 0.05
U_MAX = 20.0
QD_MAX = 20.0


@pytest.fixture(scope="module")
def rotor():
    return load_robot("rotor")


def cubic_reference(robot, D=0.5, T=0.5, n=101):
    return numeric.reference_from_joint_motion(robot, *cubic(D, T, n), friction=False)


def test_rotor_model_is_the_documented_one(rotor):
    assert rotor.n_joints == 1 and not rotor.floating_base
    assert rotor.actuators.u_max[0] == U_MAX and rotor.actuators.qd_max[0] == QD_MAX
    ref = cubic_reference(rotor)
    np.testing.assert_allclose(ref.tau, J * ref.qdd, atol=1e-12)


def test_hermite_path_is_exact_at_samples_and_for_quintics():
    s = np.linspace(0.0, 2.0, 9)
    p = lambda x: np.stack([x ** 5 - 2 * x ** 3, 3 * x ** 2], axis=1)  # noqa: E731
    dp = lambda x: np.stack([5 * x ** 4 - 6 * x ** 2, 6 * x], axis=1)  # noqa: E731
    ddp = lambda x: np.stack([20 * x ** 3 - 12 * x, 6 + 0 * x], axis=1)  # noqa: E731
    path = HermitePath(s, p(s), dp(s), ddp(s))
    x = np.linspace(0.0, 2.0, 501)
    for order, f in enumerate((p, dp, ddp)):
        np.testing.assert_allclose(path(x, order), f(x), atol=1e-9)
    assert path(1.0).shape == (2,)
    assert path.dof == 2 and list(path.path_interval) == [0.0, 2.0]


def test_uniform_grid_keeps_whole_periods_and_rounds_up():
    grid, T = uniform_grid(2.0, 0.005)
    assert len(grid) == 401 and T == pytest.approx(2.0, abs=1e-12)
    grid, T = uniform_grid(0.0123, 0.005)
    assert len(grid) == 4 and T == pytest.approx(0.015)


def test_check_limits_closed_form_ratios(rotor):
    D, T = 0.5, 0.5
    ref = cubic_reference(rotor, D, T)
    res = check_limits(ref, rotor)
    assert res["ok"]
    assert res["joint_speed"]["worst_ratio"] == pytest.approx(1.5 * D / T / QD_MAX, rel=1e-12)
    assert res["joint_speed"]["time"] == pytest.approx(T / 2)
    assert res["torque"]["worst_ratio"] == pytest.approx(J * 6 * D / T ** 2 / U_MAX, rel=1e-12)
    # voltage u + (u_max / qd_max) qd = J D (6 - 12 tau) / T^2 + 6 D (tau - tau^2) / T peaks at
    # tau* = 1/2 - J / T = 0.4 (a sample of the 101-point grid).
    tau = 0.5 - J / T
    peak = J * D * (6 - 12 * tau) / T ** 2 + U_MAX / QD_MAX * 6 * D * (tau - tau ** 2) / T
    assert res["voltage"]["worst_ratio"] == pytest.approx(peak / U_MAX, rel=1e-12)
    assert res["voltage"]["time"] == pytest.approx(tau * T)
    # |q - centre| / half-width with limits [-6, 6]
    assert res["joint_position"]["worst_ratio"] == pytest.approx(D / 6.0)
    assert res["contacts"] == {}


def test_violating_motion_fails_with_the_right_worst_ratio(rotor):
    D, T = 2.0, 0.1  # peak speed 30 rad/s (1.5 x qd_max), torque 60 N m (3 x u_max) at t = 0
    res = check_limits(cubic_reference(rotor, D, T), rotor)
    assert not res["ok"]
    assert not res["joint_speed"]["ok"] and res["joint_speed"]["worst_ratio"] == pytest.approx(1.5)
    assert not res["torque"]["ok"] and res["torque"]["worst_ratio"] == pytest.approx(3.0)
    assert res["torque"]["time"] in (0.0, pytest.approx(T))
    assert res["torque"]["at"] == "spin"


def test_toppra_time_optimal_is_the_bang_bang_time(rotor):
    D, T = 0.5, 0.5
    ref = cubic_reference(rotor, D, T)
    res = check_path_toppra(ref, rotor, vel_limits=False, post_check=False)
    bang_bang = 2 * np.sqrt(D * J / U_MAX)
    to = res["time_optimal"]
    assert to["status"] == "ok"
    # 101 gridpoints (5 ms apart in s): toppra's discretisation error is about a grid step of the
    # profile at each end, well under 1 % here.
    assert to["duration"] == pytest.approx(bang_bang, rel=5e-3)
    assert to["ratio"] == pytest.approx(T / to["duration"])
    # Inside the set; the tightest point is a rest end, where J q''(0) sd^2 <= u_max gives
    # sd_max = T sqrt(u_max / (6 D J)).
    assert res["ok"] and res["feasible"]["ok"] and res["controllable"]["ok"]
    sd_max = T * np.sqrt(U_MAX / (6 * D * J))
    assert res["families"]["torque"]["worst_ratio"] == pytest.approx(1 / sd_max, rel=1e-6)
    # Derived acceleration limit u_max / J = 400 rad/s^2 is the same bound; without real
    # acceleration limits it is advisory: reported, not one of toppra's constraint families.
    assert res["advisory"]["acceleration"]["limits"]["spin"] == pytest.approx(U_MAX / J)
    assert "acceleration" not in res["constraints"] and "acceleration" not in res["families"]


def test_toppra_velocity_family_and_voltage_post_check(rotor):
    ref = cubic_reference(rotor, 0.5, 0.5)
    res = check_path_toppra(ref, rotor)
    # velocity family: qd_max / |q'(T/2)| = 20 / 1.5
    assert res["families"]["velocity"]["worst_ratio"] == pytest.approx(1.5 / QD_MAX, rel=1e-6)
    # The time-optimal profile saturates |u| = u_max at speed: the voltage limit, which toppra cannot
    # hold, is violated, and the post-check says so.
    post = res["time_optimal"]["post_check"]
    assert not post["ok"] and post["worst"]["voltage"] > 1.0
    assert post["worst"]["torque"] <= 1.0 + 1e-3
    assert any("voltage" in note for note in res["not_in_toppra"])


def test_toppra_flags_an_optimized_timing_outside_the_set(rotor):
    D, T = 0.5, 0.05  # torque 6 D J / T^2 = 60 N m = 3 u_max at both ends
    res = check_path_toppra(cubic_reference(rotor, D, T), rotor, vel_limits=False, post_check=False)
    assert not res["ok"] and not res["feasible"]["ok"]
    # torque is J q'' sd^2 at the ends: sd_max = 1 / sqrt(3)
    assert res["families"]["torque"]["worst_ratio"] == pytest.approx(np.sqrt(3.0), rel=1e-6)
    assert res["time_optimal"]["duration"] == pytest.approx(2 * np.sqrt(D * J / U_MAX), rel=5e-3)
    assert res["time_optimal"]["ratio"] < 1.0


def test_const_accel_profile_matches_toppras_parametrizer(rotor):
    from toppra.parametrizer import ParametrizeConstAccel

    from motionopt.post.resample import path_of

    ref = cubic_reference(rotor)
    path = path_of(ref)
    grid = path.s[::5]
    sd = 1.0 + 0.5 * np.sin(np.linspace(0, np.pi, len(grid)))
    times, _ = const_accel_profile(grid, sd)
    assert times[-1] == pytest.approx(ParametrizeConstAccel(path, grid, sd).duration, rel=1e-12)


def test_retime_half_speed_doubles_duration_and_scales_derivatives(rotor):
    ref = cubic_reference(rotor, 0.5, 0.5)
    half = retime(ref, rotor, factor=0.5)
    assert half.duration == pytest.approx(2 * ref.duration, rel=1e-12)
    assert len(half.t) == 2 * (len(ref.t) - 1) + 1
    np.testing.assert_allclose(np.diff(half.t), np.diff(ref.t).mean(), rtol=1e-9)
    even = slice(0, None, 2)
    np.testing.assert_allclose(half.q[even], ref.q, atol=1e-12)
    np.testing.assert_allclose(half.qd[even], 0.5 * ref.qd, atol=1e-12)
    np.testing.assert_allclose(half.qdd[even], 0.25 * ref.qdd, atol=1e-10)
    np.testing.assert_allclose(half.tau[even], 0.25 * ref.tau, atol=1e-10)
    # odd samples lie on the same cubic (the Hermite path reproduces it)
    t, q, v, a = cubic(0.5, 1.0, 201)
    np.testing.assert_allclose(half.q, q, atol=1e-12)
    np.testing.assert_allclose(half.qd, v, atol=1e-12)
    info = half.meta["retime"]
    assert info["factor"] == pytest.approx(0.5) and info["check"]["ok"]


def test_retime_by_duration_and_bad_arguments(rotor):
    ref = cubic_reference(rotor, 0.5, 0.5)
    slow = retime(ref, rotor, duration=1.2312)
    assert slow.duration == pytest.approx(1.235)  # rounded up to whole 5 ms periods
    assert slow.meta["retime"]["factor"] == pytest.approx(0.5 / 1.235)
    np.testing.assert_allclose(slow.q[-1], ref.q[-1], atol=1e-12)
    with pytest.raises(UserError):
        retime(ref, rotor)
    with pytest.raises(UserError):
        retime(ref, rotor, factor=0.5, duration=1.0)
    with pytest.raises(UserError):
        retime(ref, rotor, factor=-1.0)


def test_post_report_rotor_is_json_safe(rotor, tmp_path):
    ref = cubic_reference(rotor, 0.5, 0.5)
    report = post_process(ref, rotor, {"rest_posture": [0.0], "toppra_gridpoints": 51})
    assert report["format"] == "motionopt.post/2"
    assert set(report["verdict"]) >= {"limits", "toppra", "jerk", "retime_0.5", "transition_to_start",
                                      "transition_from_end", "sequence_jerk"}
    assert report["limits"]["ok"] and report["toppra"]["ok"]
    path = write_post_report(tmp_path / "post.json", report)
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    back = json.loads(text)
    assert back["ok"] == report["ok"]
    assert back["toppra"]["time_optimal"]["ratio"] == pytest.approx(report["toppra"]["time_optimal"]["ratio"])
    assert [p.name for p in tmp_path.iterdir()] == ["post.json"]  # no temporary left behind


def test_post_options_are_validated(rotor):
    ref = cubic_reference(rotor, 0.5, 0.5)
    with pytest.raises(UserError, match="retime_factors"):
        post_process(ref, rotor, {"retime_factor": [0.5]})


def test_fixed_base_extra_contact_wrench(rotor):
    """A constant tangential push on the rotor's marker (0.2 m off the axis) adds a constant torque;
    toppra's torque family sees it at every gridpoint, retime keeps it."""
    from dataclasses import replace

    from motionopt.model import Contact, Sole

    fid = rotor.frame_id("marker")
    robot = replace(rotor, contacts={"tip": Contact("tip", "marker", fid, Sole(0.01, 0.01, 0.01, 0.01), 1.0)})
    D, T = 0.5, 0.5
    t, q, v, a = cubic(D, T, 101)
    push = np.tile([0.0, 10.0, 0.0, 0.0, 0.0, 0.0], (len(t), 1))  # 10 N along the marker's y axis
    ref = numeric.reference_from_joint_motion(robot, t, q, v, a, other_wrenches={"tip": push},
                                              friction=False, meta={"others": ["tip"]})
    offset = ref.tau[:, 0] - J * ref.qdd[:, 0]
    np.testing.assert_allclose(np.abs(offset), 0.2 * 10.0, atol=1e-9)  # the push's moment arm
    res = check_path_toppra(ref, robot, vel_limits=False, accel_limits=False, post_check=False)
    assert "fixed base" in res["constraints"]["torque"]["inverse_dynamics"]
    # tightest at a rest end, where J |q''| sd^2 + |offset| reaches u_max on the pushed side
    sd_max = np.sqrt((U_MAX - 2.0) / (J * 6 * D / T ** 2))
    assert res["families"]["torque"]["worst_ratio"] == pytest.approx(1 / sd_max, rel=1e-6)
    same = retime(ref, robot, factor=1.0)
    np.testing.assert_allclose(same.tau, ref.tau, atol=1e-9)
    np.testing.assert_allclose(same.wrenches["tip"], push, atol=1e-12)
