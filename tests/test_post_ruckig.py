"""ruckig transitions and the jerk check (no Pinocchio evaluation: arrays and limits only)."""

import numpy as np
import pytest

from motionopt.model import load_robot
from motionopt.post import KinematicLimits, check_jerk, transition
from motionopt.post.ruckig_checks import chain, finite_differences

RATE = 200.0
DT = 1.0 / RATE


@pytest.fixture(scope="module")
def biped():
    return load_robot("mini_biped")


@pytest.fixture(scope="module")
def states(biped):
    rest = biped.postures["crouch"][biped.q_index].copy()
    rest[biped.joint_index("forearm_slide")] = 0.02
    rng = np.random.default_rng(7)
    centre = 0.5 * (biped.lower + biped.upper)
    half = 0.5 * (biped.upper - biped.lower)
    moving = {"q": centre + 0.5 * half * rng.uniform(-1, 1, biped.n_joints),
              "qd": 0.2 * biped.actuators.qd_max * rng.uniform(-1, 1, biped.n_joints),
              "qdd": 0.3 * biped.actuators.qd_max * rng.uniform(-1, 1, biped.n_joints)}
    return rest, moving


def assert_within(tr, limits):
    # ruckig keeps velocity/acceleration/jerk limits to ~1e-12; the jerk here is a finite
    # difference of sampled accelerations of a piecewise-constant-jerk profile, so it cannot exceed
    # j_max either (up to rounding).
    assert np.all(np.abs(tr["qd"]) <= limits.v_max * (1 + 1e-9))
    assert np.all(np.abs(tr["qdd"]) <= limits.a_max * (1 + 1e-9))
    assert np.all(np.abs(tr["jerk"]) <= limits.j_max * (1 + 1e-6))


@pytest.mark.parametrize("direction", ["to_motion", "back_to_rest"])
def test_transition_hits_requested_states_within_limits(biped, states, direction):
    rest, moving = states
    limits = KinematicLimits.for_transitions(biped)
    a, b = (rest, moving) if direction == "to_motion" else (moving, rest)
    tr = transition(biped, a, b, limits, rate=RATE)
    assert tr["status"] == "ok", tr["message"]
    start = {"q": a, "qd": 0 * a, "qdd": 0 * a} if isinstance(a, np.ndarray) else a
    end = {"q": b, "qd": 0 * b, "qdd": 0 * b} if isinstance(b, np.ndarray) else b
    # The last sample is ruckig's state at its (whole-period) duration, within 1e-8 of the target.
    m = len(tr["t"]) - 1
    assert tr["duration"] == pytest.approx(m * DT, abs=1e-12)
    for key in ("q", "qd", "qdd"):
        np.testing.assert_allclose(tr[key][0], start[key], atol=1e-12)
        np.testing.assert_allclose(tr[key][-1], end[key], atol=1e-12)
    # Samples just before the end converge to the target (no jump on the last sample).
    np.testing.assert_allclose(tr["q"][-2], end["q"], atol=limits.v_max.max() * DT * 1.01)
    assert_within(tr, limits)
    assert tr["check"]["ok"]
    assert np.all(tr["q"] >= biped.lower - 1e-9) and np.all(tr["q"] <= biped.upper + 1e-9)
    # finite differences of the sampled positions agree with ruckig's velocities
    (v, _), _, _ = finite_differences(tr["t"], tr["q"])
    np.testing.assert_allclose(v, 0.5 * (tr["qd"][1:] + tr["qd"][:-1]), atol=limits.a_max.max() * DT)


def test_transition_reports_invalid_input_instead_of_raising(biped, states):
    rest, moving = states
    limits = KinematicLimits.for_transitions(biped)
    too_fast = dict(moving, qd=2.0 * limits.v_max)
    tr = transition(biped, rest, too_fast, limits, rate=RATE)
    assert tr["status"] == "invalid_input" and "velocity" in tr["message"]
    assert tr["duration"] is None


def test_limits_defaults_and_validation(biped):
    lim = KinematicLimits.from_robot(biped)
    qd = biped.actuators.qd_max
    np.testing.assert_allclose(lim.v_max, qd)
    np.testing.assert_allclose(lim.a_max, qd / 0.25)
    np.testing.assert_allclose(lim.j_max, qd / 0.25 / 0.05)
    tr = KinematicLimits.for_transitions(biped)
    np.testing.assert_allclose(tr.v_max, 0.5 * qd)
    np.testing.assert_allclose(tr.a_max, qd)
    np.testing.assert_allclose(tr.j_max, 10 * qd)
    with pytest.raises(ValueError):
        KinematicLimits(np.ones(2), np.zeros(2), np.ones(2))
    assert KinematicLimits.coerce({"v_max": 1.0, "a_max": 2.0, "j_max": 3.0}, 3).j_max.tolist() == [3.0] * 3


def smooth_motion(n_joints, T=1.0):
    t = np.arange(int(round(T * RATE)) + 1) * DT
    tau = t / T
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    d = np.linspace(0.2, 0.6, n_joints)
    return {"t": t, "q": np.outer(s, d), "joint_names": [f"j{i}" for i in range(n_joints)]}


def test_check_jerk_finds_a_planted_spike():
    motion = smooth_motion(3)
    limits = KinematicLimits(np.full(3, 5.0), np.full(3, 20.0), np.full(3, 400.0))
    clean = check_jerk(motion, limits)
    assert clean["ok"]
    # min-jerk peak jerk 60 d / T^3 = 36 for d = 0.6 at the ends; the first finite difference sits
    # 1.5 periods in, where it is 5 % lower
    assert clean["jerk"]["worst_ratio"] == pytest.approx(60 * 0.6 / 400.0, rel=0.06)
    k, j, delta = 93, 1, 1e-4
    spiked = {**motion, "q": motion["q"].copy()}
    spiked["q"][k, j] += delta
    res = check_jerk(spiked, limits)
    assert not res["jerk"]["ok"]
    assert res["jerk"]["at"] == "j1"
    assert abs(res["jerk"]["time"] - motion["t"][k]) <= 1.5 * DT
    # third difference of a bump: (1, -3, 3, -1) delta / dt^3, the smooth part adds < 36
    expected = 3 * delta / DT ** 3 / 400.0
    assert res["jerk"]["worst_ratio"] == pytest.approx(expected, rel=0.02)
    assert res["velocity"]["ok"]  # 1e-4 rad in 5 ms is only 0.02 rad/s


def test_check_jerk_hold_flags_a_start_with_acceleration():
    t = np.arange(201) * DT
    tau = t / t[-1]
    q = (0.5 * (3 * tau ** 2 - 2 * tau ** 3))[:, None]  # cubic: qdd(0) = 3 rad/s^2, not 0
    motion = {"t": t, "q": q, "joint_names": ["spin"]}
    limits = KinematicLimits(np.array([5.0]), np.array([20.0]), np.array([100.0]))
    assert check_jerk(motion, limits)["ok"]
    held = check_jerk(motion, limits, hold=True)
    assert not held["jerk"]["ok"]
    # Sampled, the step from rest to a0 = 3 rad/s^2 spreads over two differences (a0 / 2 then a0):
    # jerk a0 / (2 dt) = 300 rad/s^3.
    assert held["jerk"]["worst_ratio"] == pytest.approx(3.0 / (2 * DT) / 100.0, rel=0.02)


def test_sequence_of_transitions_and_motion_is_continuous(biped, states):
    rest, _ = states
    motion = smooth_motion(biped.n_joints, T=0.6)
    motion["q"] = rest + 0.1 * motion["q"]
    limits = KinematicLimits.for_transitions(biped)
    first = {"q": motion["q"][0]}
    tr_in = transition(biped, rest, first, limits, rate=RATE)
    assert tr_in["status"] == "ok" and tr_in["duration"] == 0.0 and len(tr_in["t"]) == 1
    other = rest + 0.05
    tr_in = transition(biped, other, first, limits, rate=RATE)
    tr_out = transition(biped, motion["q"][-1], other, limits, rate=RATE)
    seq = chain([tr_in, motion, tr_out], biped.joint_names)
    assert len(seq["t"]) == len(tr_in["t"]) + len(motion["t"]) + len(tr_out["t"]) - 2
    assert np.all(np.diff(seq["t"]) > 0)
    res = check_jerk(seq, KinematicLimits.from_robot(biped), hold=True)
    assert res["ok"], res
