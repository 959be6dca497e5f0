"""The dense check evaluates every constraint term at every instant it samples (not at the last
point it built): for each body-type family, a violation planted at one interior instant of a
hand-made mini_biped motion is found there, at that s, with the value Pinocchio gives at that
instant (tests/dense_cases.py; no solve). Also the same for every per-point family against a point
built and evaluated alone, the contact drift of an extra contact, and a criterion read at an instant.
"""

import numpy as np
import pytest

from motionopt.verify.verify import PointNumeric, verify

from dense_cases import (bumped_coefficients, com_world, dense_grid, frame_world, hand_made_solution,
                         mini_problem, plant_upper_bound, with_bounds)

DENSE = 4  # 4 * (5 - 1) + 1 = 17 dense points: neighbours differ by millimetres, not microns
KICK = {"left_hip_pitch": -0.8, "left_knee": 0.6, "shoulder_pitch": -1.0, "forearm_slide": 0.05,
        "torso_tilt": 0.2}
T = 0.8
# relative violations are differences of Pinocchio numbers of order 0.1-1 divided by limits of
# order 0.01-1: the same numbers through two code paths agree to ~1e-15 absolute
REL = 1e-9


def _kick(problem):
    return hand_made_solution(problem, bumped_coefficients(problem, KICK), T)


def _found_once(ver, family, term, s_at, expected):
    """verify found exactly one violating instant, s_at, with the expected relative value."""
    assert ver.worst_points.get(family) == [pytest.approx(s_at, abs=1e-12)], ver.worst_points
    assert ver.terms_at[term] == pytest.approx(s_at, abs=1e-12)
    assert ver.terms[term] == pytest.approx(expected, rel=REL)
    assert ver.families[family] == pytest.approx(expected, rel=REL)
    assert expected > 0.01  # the planted violation is larger than the refinement tolerance


def test_half_plane_in_world_is_checked_at_every_dense_point():
    """Height of the kicking sole below a plane z <= b (normal up): b between the two highest dense
    values, so one interior dense point crosses it."""
    probe = mini_problem([])
    sol = _kick(probe)
    s = dense_grid(probe, DENSE)
    z = [frame_world(probe, sol, si, "left_sole")[1][2] for si in s]
    b, s_at, expected = plant_upper_bound(z, s, limit=0.01)
    assert z[-1] < b and z[0] < b  # the last point built (and the first) are inside the plane
    problem = mini_problem([{"type": "half_plane", "name": "sole_low", "frame": "left_sole",
                             "normal": [0, 0, 2.0], "point": [0.3, -1.0, b]}])
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    _found_once(ver, "half_plane", "sole_low", s_at, expected)


def test_half_plane_relative_to_a_body_is_checked_at_every_dense_point():
    """The hand in the torso's frame: n . (R_torso^T (p_hand - p_torso) - point) <= 0."""
    probe = mini_problem([])
    sol = _kick(probe)
    s = dense_grid(probe, DENSE)
    n = np.array([1.0, 0.0, 0.5]) / np.linalg.norm([1.0, 0.0, 0.5])
    local = []
    for si in s:
        R_t, p_t, _ = frame_world(probe, sol, si, "torso")
        _, p_h, _ = frame_world(probe, sol, si, "hand")
        local.append(float(n @ (R_t.T @ (p_h - p_t))))
    b, s_at, expected = plant_upper_bound(local, s, limit=0.01)
    point = b * n  # n . point = b
    problem = mini_problem([{"type": "half_plane", "name": "hand_clear", "frame": "hand",
                             "relative_to": "torso", "normal": [1.0, 0.0, 0.5],
                             "point": point.tolist()}])
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    _found_once(ver, "half_plane", "hand_clear", s_at, expected)


def test_com_over_support_is_checked_at_every_dense_point():
    """The CoM's x in the support sole's frame, with an upper bound planted between its two
    largest dense values (the family's bounds are the sole's: replaced in the block)."""
    probe = mini_problem([])
    sol = _kick(probe)
    s = dense_grid(probe, DENSE)
    x = []
    for si in s:
        R, p, _ = frame_world(probe, sol, si, "right_sole")
        x.append(float((R.T @ (com_world(probe, sol, si) - p))[0]))
    b, s_at, expected = plant_upper_bound(x, s, limit=0.01)
    problem = mini_problem([{"type": "com_over_support", "name": "com_in"}])
    problem = with_bounds(problem, "com_in", lb=[-np.inf, -np.inf], ub=[b, np.inf])
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    _found_once(ver, "com_over_support", "com_in", s_at, expected)


def test_body_position_is_checked_at_each_instant():
    """Kicking sole at its initial position at s = 0, 0.4375 and 1: at rest in its stance at the
    ends (no violation), away from it in between, by what Pinocchio gives there."""
    s_mid = 0.4375
    problem = mini_problem([{"type": "body_position", "name": "sole_at", "frame": "left_sole",
                             "at": [0.0, s_mid, 1.0], "position": "initial", "axes": "xz"}])
    sol = _kick(problem)
    _, p0, _ = frame_world(problem, sol, 0.0, "left_sole")
    _, p1, _ = frame_world(problem, sol, 1.0, "left_sole")
    _, p, _ = frame_world(problem, sol, s_mid, "left_sole")
    assert np.allclose(p1, p0, atol=1e-12)  # the last instant built satisfies it exactly
    expected = float(np.max(np.abs((p - p0)[[0, 2]]))) / 0.01
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    _found_once(ver, "body_position", "sole_at", s_mid, expected)


def test_body_orientation_is_checked_at_each_instant():
    """Kicking sole flat at s = 0, 0.3 and 1: the three eq. 7 angles of R_target^T R at 0.3."""
    s_mid = 0.3
    problem = mini_problem([{"type": "body_orientation", "name": "sole_flat", "frame": "left_sole",
                             "at": [0.0, s_mid, 1.0], "orientation": "initial"}])
    sol = _kick(problem)
    R0, _, _ = frame_world(problem, sol, 0.0, "left_sole")
    R, _, _ = frame_world(problem, sol, s_mid, "left_sole")
    Rr = R0.T @ R
    angles = np.array([np.arctan2(Rr[2, 0], Rr[0, 0]), np.arctan2(Rr[1, 0], Rr[0, 0]),
                       np.arctan2(Rr[2, 1], Rr[1, 1])])
    expected = float(np.max(np.abs(angles))) / 0.01
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    _found_once(ver, "body_orientation", "sole_flat", s_mid, expected)


def test_body_velocity_is_checked_at_each_instant():
    """Forward speed of the kicking sole >= min at s = 0.3 and 0.2, min between the two speeds:
    0.3 (not the last instant) is too slow by what Pinocchio gives there."""
    probe = mini_problem([])
    sol = _kick(probe)
    at = [0.3, 0.2]
    v = [frame_world(probe, sol, a, "left_sole")[2][0] for a in at]
    assert v[0] < v[1]
    vmin = 0.5 * (v[0] + v[1])
    problem = mini_problem([{"type": "body_velocity", "name": "fast", "frame": "left_sole",
                             "direction": [1, 0, 0], "at": at, "min": vmin}])
    ver = verify(problem, sol, dense_factor=DENSE, tol=0.0)
    _found_once(ver, "body_velocity", "fast", 0.3, (vmin - v[0]) / max(vmin, 0.1))


def test_body_speed_criterion_reads_its_own_instant():
    """criterion_values: a body_speed term at s = 0.25 is -weight * (direction . v) there."""
    problem = mini_problem([], criteria=[{"type": "body_speed", "name": "speed", "frame": "hand",
                                          "direction": [1, 0, 0], "at": 0.25, "weight": 2.0}])
    sol = _kick(problem)
    ver = verify(problem, sol, dense_factor=DENSE)
    v = frame_world(problem, sol, 0.25, "hand")[2]
    assert ver.criteria["speed"] == pytest.approx(-2.0 * v[0], rel=1e-12)


def test_contact_drift_of_an_extra_contact_is_its_worst_dense_distance():
    """Double support closed by equalities: a hand-made motion that lifts the left foot and puts it
    back; the drift is the largest dense distance from its place, where Pinocchio has it."""
    problem = mini_problem([], contacts=["right_foot", "left_foot"], closure="equality")
    assert problem.setup.extra_contacts == ("left_foot",) and not problem.setup.closed_legs
    sol = _kick(problem)
    s = dense_grid(problem, DENSE)
    p0 = problem.setup.contact_placements["left_foot"].translation
    dist = [float(np.linalg.norm(frame_world(problem, sol, si, "left_sole")[1] - p0)) for si in s]
    assert dist[-1] < 1e-12  # the last point built is back in place
    k = int(np.argmax(dist))
    ver = verify(problem, sol, dense_factor=DENSE)
    assert ver.contact_drift == pytest.approx(dist[k], rel=1e-12) and dist[k] > 0.1
    assert ver.contact_drift_at == pytest.approx(s[k], abs=1e-12)
    R0 = problem.setup.contact_placements["left_foot"].rotation
    import pinocchio as pin

    turn = max(np.linalg.norm(pin.log3(R0.T @ frame_world(problem, sol, si, "left_sole")[0]))
               for si in s)
    assert ver.contact_drift_rotation == pytest.approx(turn, rel=1e-12) and turn > 0.1


PER_POINT = [{"type": "joint_limits"}, {"type": "speed_limits"}, {"type": "voltage_limits"},
             {"type": "torque_limits"}, {"type": "contact_stability"},
             {"type": "com_over_support", "name": "com_in"},
             {"type": "half_plane", "name": "sole_plane", "frame": "left_sole", "normal": [0, 0, 1],
              "point": [0, 0, 0.05]},
             {"type": "half_plane", "name": "hand_plane", "frame": "hand", "relative_to": "torso",
              "normal": [1, 0, 0], "point": [0.1, 0, 0]}]


@pytest.fixture(scope="module")
def per_point():
    # joint and speed limits as point rows (not coefficient bounds), like the other families
    problem = mini_problem(PER_POINT, convex_hull_limits=False)
    return problem, _kick(problem)


def _interior_peak(values) -> bool:
    """One clear largest value, neither first nor last."""
    order = np.argsort(values)
    return 0 < order[-1] < len(values) - 1 and values[order[-1]] - values[order[-2]] > 1e-9


def _only(problem, name):
    import dataclasses

    blocks = [b for b in problem.terms.blocks if b.name == name]
    terms = dataclasses.replace(problem.terms, blocks=blocks, coefficient_bounds=[])
    return dataclasses.replace(problem, terms=terms)


def test_every_per_point_family_is_evaluated_at_every_dense_point(per_point):
    """For each per-point term and each of its rows: the row's values come from points built and
    evaluated one at a time (nothing shared); a bound planted between its two largest values (or
    above its two smallest) is violated at that one dense point only, by that amount, in verify,
    which builds every point first."""
    problem, sol = per_point
    s = dense_grid(problem, DENSE)
    families = {b.family for b in problem.terms.blocks}
    assert families >= {"joint_limits", "speed_limits", "voltage_limits", "torque_limits",
                        "contact_stability", "com_over_support", "half_plane"}
    checked = set()
    for b in problem.terms.blocks:
        assert b.at is None
        G = np.array([np.asarray(b.expr(PointNumeric(problem, sol, si * sol.T)), float).ravel()
                      for si in s])  # each point evaluated right after it is built
        for row in range(G.shape[1]):
            for sign in (1.0, -1.0):  # an upper bound on the row, else a lower one
                values = sign * G[:, row]
                if _interior_peak(values):
                    break
            else:
                continue  # no clear interior extreme (e.g. a joint that does not move)
            bound, s_at, _ = plant_upper_bound(values, s, limit=1.0)
            lb, ub = np.full(G.shape[1], -np.inf), np.full(G.shape[1], np.inf)
            if sign > 0:
                ub[row] = bound
            else:
                lb[row] = -bound
            planted = _only(with_bounds(problem, b.name, lb=lb, ub=ub), b.name)
            ver = verify(planted, sol, dense_factor=DENSE, tol=0.0)
            expected = (values.max() - bound) / b.limit[row]
            assert ver.worst_points.get(b.family) == [pytest.approx(s_at, abs=1e-12)], (b.name, row)
            assert ver.terms_at[b.name] == pytest.approx(s_at, abs=1e-12)
            assert ver.terms[b.name] == pytest.approx(expected, rel=1e-6)
            checked.add((b.family, b.name, row))
    assert {f for f, _, _ in checked} == families
    assert len(checked) >= 30, sorted(checked)
