"""Derived acceleration / jerk limits are advisory; real ones (post options accel_limits,
jerk_limits) count; the flat `failures` list of post.json names what failed.

Closed forms on the rotor (one fixed-base joint, J = 0.05 kg m^2, u_max = qd_max = 20, no gravity,
friction off): a rest-to-rest cubic q = D (3 tau^2 - 2 tau^3) has |qdd| = 6 D / T^2 at both ends
(the largest), constant jerk 12 D / T^3, and the derived limit is u_max / J = 400 rad/s^2. A push
on the rotor's marker that helps the motion (its moment is -J qdd / 2) lets the joint accelerate
beyond u_max / J with |tau| = J |qdd| / 2 <= u_max: the derived limit is not a limit of the robot.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from motionopt.physics import numeric
from motionopt.core.errors import UserError
from motionopt.model import Contact, Sole, load_robot
from motionopt.post import check_path_toppra, format_post_summary, post_process, write_post_report
from motionopt.post.__main__ import main as summary_main
from motionopt.post.failures import collect_failures

from optim_cases import rest_to_rest_cubic

J = 0.05
U_MAX = 20.0
DERIVED = U_MAX / J  # 400 rad/s^2
D = 0.5
N = 101


@pytest.fixture(scope="module")
def rotor():
    return load_robot("rotor")


@pytest.fixture(scope="module")
def pushed(rotor):
    fid = rotor.frame_id("marker")
    return replace(rotor, contacts={"tip": Contact("tip", "marker", fid, Sole(0.05, 0.05, 0.05, 0.05), 1.0)})


def cubic(D, T, n=N):
    """The rest-to-rest cubic on this file's N samples."""
    return rest_to_rest_cubic(D, T, n)


def peak_accel(D, T):
    return 6 * D / T ** 2


def pushed_reference(robot, D, T):
    """The cubic with a tangential push on the marker whose moment is -J qdd / 2 (plus a normal
    force so the contact stays inside its cone)."""
    t, q, v, a = cubic(D, T)
    unit = np.tile([0.0, 1.0, 0.0, 0.0, 0.0, 0.0], (len(t), 1))
    probe = numeric.reference_from_joint_motion(robot, t, q, v, a, other_wrenches={"tip": unit},
                                                friction=False, meta={"others": ["tip"]})
    arm = float(np.mean(probe.tau[:, 0] - J * probe.qdd[:, 0]))  # moment of 1 N along y
    assert abs(arm) == pytest.approx(0.2, rel=1e-9)
    fy = -0.5 * J * a[:, 0] / arm
    push = np.zeros((len(t), 6))
    push[:, 1] = fy
    push[:, 2] = 2.0 * np.abs(fy) + 1.0  # along the marker's z: no moment about the spin axis
    ref = numeric.reference_from_joint_motion(robot, t, q, v, a, other_wrenches={"tip": push},
                                              friction=False, meta={"others": ["tip"]})
    np.testing.assert_allclose(ref.tau[:, 0], 0.5 * J * ref.qdd[:, 0], atol=1e-9)
    return ref


def options(**extra):
    return {"rest_posture": [0.0], "toppra_gridpoints": 101, "retime_factors": [], "transitions": False,
            **extra}


# ---------------------------------------------------------------------------------------------
# toppra: derived = advisory, given = counts


def test_acceleration_beyond_derived_passes_toppra_without_real_limits(pushed):
    T_ = np.sqrt(6 * D / (1.5 * DERIVED))  # peak acceleration 1.5 x u_max / J
    ref = pushed_reference(pushed, D, T_)
    assert np.max(np.abs(ref.qdd)) == pytest.approx(1.5 * DERIVED, rel=1e-9)
    assert np.max(np.abs(ref.tau)) == pytest.approx(0.75 * U_MAX, rel=1e-9)
    res = check_path_toppra(ref, pushed, vel_limits=False, post_check=False)
    assert res["ok"] and "acceleration" not in res["families"]
    adv = res["advisory"]["acceleration"]
    assert adv["limits"]["spin"] == pytest.approx(DERIVED)
    assert adv["reference"]["at"] == "spin" and not adv["reference"]["within"]
    assert adv["reference"]["worst_ratio"] == pytest.approx(1.5, rel=1e-9)
    assert adv["reference"]["time"] in (0.0, pytest.approx(T_))
    # the derived family alone: at a rest end q' = 0 and q'' x <= 400 gives x <= 1 / 1.5
    assert adv["family"]["worst_ratio"] == pytest.approx(np.sqrt(1.5), rel=1e-6)
    # torque: |J q'' x - J q'' / 2| <= u_max at the start, x <= (u_max + 0.75 u_max) / (1.5 u_max)
    assert res["families"]["torque"]["worst_ratio"] == pytest.approx(np.sqrt(1.5 / 1.75), rel=1e-6)


def test_real_acceleration_limit_below_the_motion_fails_toppra(pushed):
    T_ = np.sqrt(6 * D / (1.5 * DERIVED))
    ref = pushed_reference(pushed, D, T_)
    limit = 500.0  # below the motion's 600 rad/s^2, above the derived 400
    res = check_path_toppra(ref, pushed, vel_limits=False, accel_limits=limit, post_check=False)
    assert not res["ok"] and res["advisory"] == {}
    fam = res["families"]["acceleration"]
    assert not fam["ok"] and fam["joint"] == "spin"
    assert fam["worst_ratio"] == pytest.approx(np.sqrt(600.0 / limit), rel=1e-6)
    assert res["constraints"]["acceleration"]["source"] == "parameter"
    # a limit above the motion's acceleration passes
    assert check_path_toppra(ref, pushed, vel_limits=False, accel_limits=700.0, post_check=False)["ok"]


def test_derived_limit_counts_when_asked(pushed):
    T_ = np.sqrt(6 * D / (1.5 * DERIVED))
    res = check_path_toppra(pushed_reference(pushed, D, T_), pushed, vel_limits=False,
                            accel_limits="derived", post_check=False)
    assert not res["ok"] and res["families"]["acceleration"]["worst_ratio"] == pytest.approx(np.sqrt(1.5), rel=1e-6)


def test_time_optimal_margin_ignores_the_advisory_limit(pushed):
    """Without real acceleration limits the time-optimal profile is shorter than with the derived
    one counted (the push lets the torque go further)."""
    ref = pushed_reference(pushed, D, np.sqrt(6 * D / (1.5 * DERIVED)))
    free = check_path_toppra(ref, pushed, vel_limits=False, post_check=False)["time_optimal"]
    held = check_path_toppra(ref, pushed, vel_limits=False, accel_limits="derived",
                             post_check=False)["time_optimal"]
    assert free["status"] == held["status"] == "ok"
    assert free["duration"] < held["duration"] * 0.99
    # the derived acceleration alone gives at least the bang-bang time at 400 rad/s^2
    assert held["duration"] >= 2 * np.sqrt(D / DERIVED) * 0.99


# ---------------------------------------------------------------------------------------------
# post_process: verdicts, failures, advisory, round trip


def test_post_process_verdicts_follow_real_limits_only(pushed):
    T_ = np.sqrt(6 * D / (1.5 * DERIVED))
    ref = pushed_reference(pushed, D, T_)
    free = post_process(ref, pushed, options())
    assert free["verdict"]["toppra"] and free["verdict"]["jerk"]
    assert not any(f["verdict"] in ("toppra", "jerk") for f in free["failures"])
    assert free["jerk"]["limit_sources"]["acceleration"]["counts"] is False
    assert "acceleration" in free["jerk"]["advisory"] and "acceleration" not in free["jerk"]
    adv = {(a["check"], a["quantity"]): a for a in free["advisory"]}
    a = adv[("jerk", "acceleration")]
    assert a["joint"] == "spin" and not a["within"] and a["worst_ratio"] > 1.4
    assert not adv[("toppra", "acceleration (samples)")]["within"]

    given = post_process(ref, pushed, options(accel_limits=[500.0]))
    assert not given["verdict"]["toppra"] and not given["verdict"]["jerk"] and not given["ok"]
    assert given["jerk"]["limit_sources"]["acceleration"]["counts"] is True
    assert not [a for a in given["advisory"] if a["quantity"].startswith("acceleration")]
    by = {(f["verdict"], f["quantity"]): f for f in given["failures"]}
    fam = by[("toppra", "acceleration family")]
    assert fam["joint"] == "spin" and fam["worst_ratio"] == pytest.approx(np.sqrt(1.2), rel=1e-6)
    assert fam["time"] in (0.0, pytest.approx(T_))
    acc = by[("jerk", "acceleration")]
    # finite differences at the samples next to the ends: 600 (1 - 2 / 100) / 500
    assert acc["joint"] == "spin" and acc["worst_ratio"] == pytest.approx(1.2, rel=0.03)
    assert acc["where"] == "jerk.acceleration"


def test_real_jerk_limit_counts_and_names_the_joint(rotor):
    D_, T_ = 0.5, 0.5  # jerk 12 D / T^3 = 48 rad/s^3, well inside every other limit
    ref = numeric.reference_from_joint_motion(rotor, *cubic(D_, T_), friction=False)
    ok = post_process(ref, rotor, options(jerk_limits=60.0, accel_limits=100.0))
    assert ok["verdict"]["jerk"] and ok["jerk"]["advisory"] == {}
    bad = post_process(ref, rotor, options(jerk_limits={"spin": 40.0}, accel_limits=100.0))
    assert not bad["verdict"]["jerk"]
    (f,) = [f for f in bad["failures"] if f["verdict"] == "jerk"]
    assert f["quantity"] == "jerk" and f["joint"] == "spin"
    assert f["worst_ratio"] == pytest.approx(48.0 / 40.0, rel=1e-6)  # third difference of a cubic
    # derived jerk counted on request: a / 0.05 s with a = 100 -> 2000 rad/s^3, passes
    assert post_process(ref, rotor, options(jerk_limits="derived", accel_limits=100.0))["verdict"]["jerk"]


def test_every_false_verdict_has_a_failure_entry(rotor):
    ref = numeric.reference_from_joint_motion(rotor, *cubic(2.0, 0.1), friction=False)  # 1.5 qd_max, 3 u_max
    report = post_process(ref, rotor, {"rest_posture": [0.0], "toppra_gridpoints": 51})
    assert not report["ok"]
    failing = {k for k, v in report["verdict"].items() if not v}
    assert failing == {f["verdict"] for f in report["failures"]}
    by = {(f["verdict"], f["quantity"]): f for f in report["failures"]}
    assert by[("limits", "torque")]["joint"] == "spin"
    assert by[("limits", "torque")]["worst_ratio"] == pytest.approx(3.0)
    assert by[("limits", "joint_speed")]["worst_ratio"] == pytest.approx(1.5)
    assert by[("toppra", "torque family")]["worst_ratio"] == pytest.approx(np.sqrt(3.0), rel=1e-6)
    # no failure entry for a passing verdict, and collect_failures is a function of the report
    assert collect_failures(report) == report["failures"]


def test_post_json_round_trip_and_text_summary(pushed, tmp_path, capsys):
    T_ = np.sqrt(6 * D / (1.5 * DERIVED))
    report = post_process(pushed_reference(pushed, D, T_), pushed, options(accel_limits=500.0))
    path = write_post_report(tmp_path / "post.json", report)
    back = json.loads(path.read_text())
    assert back["format"] == "motionopt.post/2"
    assert back["failures"] == json.loads(json.dumps(report["failures"]))
    assert back["options"]["accel_limits"] == [500.0]
    assert collect_failures(back) == back["failures"]  # recomputable from the written file
    text = format_post_summary(back)
    assert "toppra FAIL" in text and "acceleration family" in text and "spin" in text
    assert summary_main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "failures (" in out and "spin" in out
    assert summary_main([str(tmp_path / "missing.json")]) == 2


@pytest.mark.parametrize("key, value, message", [
    ("accel_limits", -1.0, "finite and > 0"),
    ("accel_limits", "fast", "unknown value 'fast'"),
    ("accel_limits", True, "true is not a limit"),
    ("accel_limits", [1.0, 2.0], "needs one number or 1"),
    ("jerk_limits", {"spinn": 5.0}, "did you mean 'spin'"),
    ("jerk_limits", False, "false is not a limit"),
    ("jerk_limits", "abc", "unknown value"),
    ("jerk_limits", [float("nan")], "finite and > 0"),
    ("jerk_time", 0.0, "must be a number > 0"),
])
def test_bad_limit_options_are_one_line_errors(rotor, key, value, message):
    ref = numeric.reference_from_joint_motion(rotor, *cubic(0.5, 0.5), friction=False)
    with pytest.raises(UserError, match=message) as info:
        post_process(ref, rotor, options(**{key: value}))
    assert f"post.{key}" in str(info.value) and "\n" not in str(info.value)
