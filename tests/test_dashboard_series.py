"""The displayed series (motionopt.dashboard.series) against independent formulas.

Fixture: one smooth swing of every joint of mini_biped standing on its left foot, evaluated by
Pinocchio numerics with friction (c_r = 100) and without.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from motionopt.dashboard.examples import swing_motion
from motionopt.dashboard.series import (Case, as_cases, check_compatible, compute_all,
                                        compute_series, convex_hull_2d, load_case,
                                        polygon_margin, unique_slugs)
from motionopt.core.errors import UserError
from motionopt.physics.numeric import reference_from_joint_motion


@pytest.fixture(scope="module")
def pair(mini_biped):
    t, q, qd, qdd = swing_motion(mini_biped, duration=2.0, samples=61, posture="crouch")
    on = reference_from_joint_motion(mini_biped, t, q, qd, qdd, support="left_foot",
                                     friction=True, c_r=100.0)
    off = reference_from_joint_motion(mini_biped, t, q, qd, qdd, support="left_foot",
                                      friction=False)
    return on, off


@pytest.fixture(scope="module")
def series(pair, mini_biped):
    return compute_all([("friction on", pair[0]), ("friction off", pair[1])], mini_biped)


def _trapz(t, y):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def test_energy_terms_match_independent_integrals(series, pair, mini_biped):
    act = mini_biped.actuators
    for s, ref in zip(series, pair):
        joule = _trapz(ref.t, np.sum(act.R / act.K_em**2 * ref.tau**2, axis=1))
        fric = _trapz(ref.t, np.sum(ref.tau_friction * ref.qd, axis=1))
        total = _trapz(ref.t, np.sum(act.R / act.K_em**2 * ref.tau**2 + ref.tau * ref.qd, axis=1))
        # Same trapezoid, summed in another order: equal to rounding.
        assert s.energy["joule"][-1] == pytest.approx(joule, rel=1e-12)
        assert s.energy["friction"][-1] == pytest.approx(fric, rel=1e-12, abs=1e-12)
        assert s.energy["total"][-1] == pytest.approx(total, rel=1e-12)
        np.testing.assert_allclose(s.energy["total"],
                                   s.energy["joule"] + s.energy["friction"] + s.energy["work"],
                                   rtol=0, atol=1e-12)
        assert s.energy["joule"][0] == 0.0 and np.all(np.diff(s.energy["joule"]) >= 0)


def test_friction_losses_only_with_friction(series):
    on, off = series
    assert on.energy["friction"][-1] > 0.1  # J: dry friction of 11 joints over 2 s
    assert off.energy["friction"][-1] == 0.0
    assert on.energy["total"][-1] > off.energy["total"][-1]


def test_rigid_body_work_vanishes_over_a_closed_motion(series):
    # Start and end at rest in the same configuration: work = change of kinetic + potential
    # energy = 0, up to the trapezoid's error on 61 samples of a smooth motion (far below 1e-3 J).
    for s in series:
        assert abs(s.energy["work"][-1]) < 1e-3


def test_torque_speed_band(series, pair, mini_biped):
    act = mini_biped.actuators
    for s, ref in zip(series, pair):
        k = act.u_max / act.qd_max
        np.testing.assert_allclose(s.tau_high - s.tau_low, np.broadcast_to(2 * act.u_max,
                                                                           s.tau.shape))
        inside = (s.tau >= s.tau_low) & (s.tau <= s.tau_high)
        assert np.array_equal(inside, np.abs(ref.tau + k * ref.qd) <= act.u_max)
        # At rest (first sample) the band is the stall torque +-u_max.
        np.testing.assert_allclose(s.tau_high[0], act.u_max, atol=1e-12)


def test_limit_ratios(series, pair, mini_biped):
    act = mini_biped.actuators
    for s, ref in zip(series, pair):
        voltage = np.abs(ref.tau + act.u_max / act.qd_max * ref.qd) / act.u_max
        np.testing.assert_allclose(s.ratios["voltage"], voltage.max(axis=1))
        np.testing.assert_array_equal(s.ratio_joint["voltage"], voltage.argmax(axis=1))
        half = 0.5 * (mini_biped.upper - mini_biped.lower)
        mid = 0.5 * (mini_biped.upper + mini_biped.lower)
        np.testing.assert_allclose(s.ratios["position"], (np.abs(ref.q - mid) / half).max(axis=1))
        worst = s.figure("worst_limit_ratio")
        assert worst.value == max(s.figure(f"peak_{k}_ratio").value
                                  for k in ("position", "speed", "torque", "voltage"))
        assert s.figure("peak_torque_ratio").value == pytest.approx(
            float(np.max(np.abs(ref.tau) / act.u_max)), rel=1e-15)


def test_contact_series(series, pair, mini_biped):
    mu = mini_biped.contacts["left_foot"].mu
    for s, ref in zip(series, pair):
        w = ref.wrenches["left_foot"]
        c = s.contacts["left_foot"]
        np.testing.assert_array_equal(c.fz, w[:, 2])
        np.testing.assert_allclose(c.margin, mu * w[:, 2] - np.hypot(w[:, 0], w[:, 1]))
        # Standing still on it, the foot carries about the robot's weight.
        assert np.mean(c.fz) == pytest.approx(mini_biped.total_mass * 9.81, rel=0.05)
        assert set(s.soles) == {"left_foot", "right_foot"}


def test_support_polygon_is_the_support_sole(series, mini_biped):
    sole = mini_biped.contacts["left_foot"].sole
    area = (sole.x_neg + sole.x_pos) * (sole.y_neg + sole.y_pos)
    for s in series:
        for poly in (s.support_polygon[0], s.support_polygon[-1]):
            assert len(poly) == 4
            x, y = poly[:, 0], poly[:, 1]
            shoelace = 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
            assert shoelace == pytest.approx(area, rel=1e-9)  # positive: counter-clockwise
        # The support foot does not move.
        np.testing.assert_allclose(s.soles["left_foot"][0], s.soles["left_foot"][-1], atol=1e-9)


def test_polygon_helpers():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0]], float)
    hull = convex_hull_2d(square)
    assert len(hull) == 4
    assert polygon_margin(hull, np.array([0.5, 0.5])) == pytest.approx(0.5)
    assert polygon_margin(hull, np.array([0.9, 0.5])) == pytest.approx(0.1)
    assert polygon_margin(hull, np.array([2.0, 0.5])) == pytest.approx(-1.0)
    assert polygon_margin(hull, np.array([2.0, 2.0])) == pytest.approx(-np.sqrt(2))
    assert np.isnan(polygon_margin(hull[:2], np.array([0.0, 0.0])))


def test_wrong_robot_is_a_user_error(pair, mini_biped):
    with pytest.raises(UserError, match="robot 'other'"):
        check_compatible(replace(pair[0], robot="other"), mini_biped)
    renamed = replace(pair[0], joint_names=tuple(reversed(pair[0].joint_names)))
    with pytest.raises(UserError, match="joints differ"):
        compute_series(renamed, mini_biped)


def test_case_forms_and_slugs(pair):
    on, off = pair
    a = as_cases({"friction on": on, "friction off": off})
    b = as_cases([on, off])
    assert [c.label for c in a] == [c.label for c in b] == ["friction on", "friction off"]
    c = as_cases([Case("x", on)], summaries=[{"iterations": 3}])
    assert c[0].summary == {"iterations": 3}
    assert unique_slugs(["Friction on!", "friction on", ""]) == ["friction_on", "friction_on_2",
                                                                 "case"]
    with pytest.raises(UserError):
        as_cases([])


def test_load_case_from_run_folder(tmp_path, pair):
    run = tmp_path / "kick_fr"
    run.mkdir()
    pair[0].save(run / "reference.npz")
    (run / "summary.json").write_text(json.dumps({"status": "converged"}))
    case = load_case(run)
    assert case.label == "kick_fr" and case.summary == {"status": "converged"}
    assert case.reference.equals(pair[0])
    assert load_case(run / "reference.npz", "mine").label == "mine"
    with pytest.raises(UserError, match="no reference.npz"):
        load_case(tmp_path)
    with pytest.raises(UserError, match="no such run folder"):
        load_case(tmp_path / "missing")
    (run / "summary.json").write_text("{not json")
    with pytest.raises(UserError, match="cannot read summary"):
        load_case(run)
