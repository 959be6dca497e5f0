"""Post-processing of a contact sequence (issue 21): the contact checks hold only where a contact
is on the ground (states from the phases the exported table's columns come from), a contact in
the air must carry nothing, a foot whose normal force ramps to zero at a switch gets finite CoP
ratios (no NaN, no infinity), a retimed or toppra share never gives a foot in the air a wrench,
and the retimed reference's phases move with its clock. Built on mini_biped with hand-made
wrenches; the showcase run is checked in test_contact_phases.py."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from motionopt.motion.contacts import contact_states
from motionopt.model import load_robot
from motionopt.motion.reference import Reference
from motionopt.post.limits import check_contacts
from motionopt.post.phases import LIGHT_LOAD, air_at, ground_states, retimed_phases
from motionopt.post.physics import WrenchSplit
from motionopt.problem.phases import ContactPhases

T = 1.0
PHASES = ContactPhases(bounds=(0.0, 0.25, 0.75, 1.0), support="right_foot",
                       contacts=(("right_foot", "left_foot"), ("right_foot",), ("right_foot", "left_foot")))


@pytest.fixture(scope="module")
def robot():
    return load_robot("mini_biped")


def _reference(robot, left, right=None, n=101, meta=None):
    t = np.linspace(0.0, T, n)
    nj = robot.n_joints
    z = np.zeros((n, nj))
    pose = np.tile([0, 0, 0.7, 0, 0, 0, 1.0], (n, 1))
    right = np.tile([0, 0, 200.0, 0, 0, 0], (n, 1)) if right is None else right
    meta = {"contact_phases": PHASES.describe(T)} if meta is None else meta
    return Reference(robot="mini_biped", joint_names=tuple(robot.joint_names), t=t, q=z, qd=z, qdd=z,
                     base_pose=pose, base_twist=np.zeros((n, 6)), base_acc=np.zeros((n, 6)), tau=z,
                     tau_friction=z, com=np.zeros((n, 3)), zmp=np.zeros((n, 3)),
                     wrenches={"right_foot": right, "left_foot": left}, meta=meta)


def _ramped_left(n=101):
    """A left wrench like the optimizer's: fz falls like d^3 to zero at lift-off (0.25), zero in
    the swing, rises like d^3 from the touch-down (0.75); its CoP sits inside the sole."""
    t = np.linspace(0.0, T, n)
    d = np.where(t <= 0.25, 0.25 - t, np.where(t >= 0.75, t - 0.75, 0.0))
    fz = 100.0 * np.minimum(1.0, d / 0.1) ** 3
    w = np.zeros((n, 6))
    w[:, 2] = fz
    w[:, 3] = 0.02 * fz  # py = mx / fz = 0.02 m (half the sole's half-width)
    return w


def test_states_come_from_the_phases_the_table_columns_come_from(robot):
    ref = _reference(robot, _ramped_left())
    states = ground_states(ref)
    columns = contact_states(ref)  # what export writes as contact:<name>
    assert set(states) == {"left_foot", "right_foot"}
    for c in states:
        assert np.array_equal(states[c], columns[c] > 0.5)
    t = ref.t
    assert np.all(states["left_foot"][(t > 0.25 + 1e-9) & (t < 0.75 - 1e-9)] == 0)
    assert states["left_foot"][np.argmin(abs(t - 0.25))] and states["right_foot"].all()
    assert ground_states(_reference(robot, _ramped_left(), meta={})) is None  # one set of supports
    assert air_at(ref, [0.1, 0.5, 0.75]) == [frozenset(), frozenset({"left_foot"}), frozenset()]


def test_a_foot_ramping_to_zero_gets_finite_ratios_and_passes(robot):
    left = _ramped_left()
    left[np.argmin(abs(np.linspace(0, T, 101) - 0.24)), 3] += 1e-6  # a CoP 1e-6 N m off at fz ~ 0.1 N
    out = check_contacts(_reference(robot, left), robot)["left_foot"]
    assert out["ok"], out
    assert np.isfinite(out["cop_y"]["worst_ratio"]) and out["cop_y"]["worst_ratio"] == pytest.approx(0.5, abs=0.01)
    assert out["air"] == {"ok": True, "wrench_max": 0.0}
    assert out["ground_fraction"] == pytest.approx(np.mean(contact_states(_reference(robot, left))["left_foot"]))
    weight = robot.total_mass * 9.81
    assert out["light"]["force"] == pytest.approx(LIGHT_LOAD * weight)
    assert out["light"]["samples"] >= 2  # rows next to both switches


def test_a_light_foot_is_held_to_the_moment_its_force_allows(robot):
    """Below the light load the CoP is undefined; the moment the sole can carry at that load is the
    bound: a moment ten times larger fails with a finite ratio (the old check gave inf or NaN)."""
    left = _ramped_left()
    k = np.argmin(abs(np.linspace(0, T, 101) - 0.25))  # the lift-off row: fz = 0 exactly
    light = LIGHT_LOAD * robot.total_mass * 9.81
    left[k, 3] = 10.0 * light * 0.04
    out = check_contacts(_reference(robot, left), robot)["left_foot"]
    assert not out["cop_y"]["ok"] and out["cop_y"]["worst_ratio"] == pytest.approx(10.0)
    assert out["cop_y"]["time"] == pytest.approx(0.25)


def test_a_foot_in_the_air_is_not_checked_but_must_carry_nothing(robot):
    left = _ramped_left()
    swing = (np.linspace(0, T, 101) > 0.3) & (np.linspace(0, T, 101) < 0.7)
    left[swing, 4] = 5.0  # a moment with no force: a CoP at infinity if it were checked
    out = check_contacts(_reference(robot, left), robot)["left_foot"]
    assert out["cop_x"]["ok"] and out["cop_x"]["worst_ratio"] < 1.0  # not checked in the air
    assert out["air"] == {"ok": False, "wrench_max": 5.0} and not out["ok"]
    single = check_contacts(_reference(robot, left, meta={}), robot)["left_foot"]  # no phases
    assert "air" not in single and single["cop_x"]["worst_ratio"] == 0.0  # |f| = 0: unloaded, as before


def test_the_share_of_a_base_wrench_change_skips_a_foot_in_the_air(robot):
    """WrenchSplit with left_foot in the air: its share is zero and the support's wrench alone
    reproduces the base-row change (checked with Pinocchio's contact Jacobians)."""
    q = pin.neutral(robot.model)
    q[robot.q_index] = 0.2 * np.sin(np.arange(robot.n_joints))
    split = WrenchSplit(robot, "right_foot", ["left_foot"])
    delta = np.array([3.0, -2.0, 40.0, 1.0, -0.5, 0.2])
    both = split.share(q, delta)
    assert np.abs(both["left_foot"]).max() > 1.0
    split.air = frozenset({"left_foot"})
    one = split.share(q, delta)
    assert np.all(one["left_foot"] == 0.0)
    data = robot.new_data()
    pin.computeJointJacobians(robot.model, data, q)
    pin.framesForwardKinematics(robot.model, data, q)
    J = pin.getFrameJacobian(robot.model, data, robot.contacts["right_foot"].frame_id, pin.LOCAL)[:, :6]
    assert np.allclose(J.T @ one["right_foot"], delta, atol=1e-9)


def test_retimed_phases_follow_the_timing_law():
    given = PHASES.describe(T)
    s = np.linspace(0.0, T, 11)
    moved = retimed_phases(given, s, 2.0 * s + 0.5)  # half speed, starting at 0.5 s
    bounds = [x for p in moved["phases"] for x in (p["start"], p["end"])]
    assert bounds == pytest.approx([0.5, 1.0, 1.0, 2.0, 2.0, 2.5])
    assert moved["switches"]["left_foot"]["lift_off"] == pytest.approx([1.0])
    assert moved["switches"]["left_foot"]["touch_down"] == pytest.approx([2.0])
    assert retimed_phases(None, s, s) is None
