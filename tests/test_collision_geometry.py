"""Talos' self-collision geometry against coal and Pinocchio: hulls that contain the meshes, the
candidate pairs (adjacent and SRDF pairs left out), signed distances of the hulls, and the
optimizer's linearized gap rows: a lower bound of coal's distance near their linearization point,
equal to it (up to the soft minimum) at that point, with derivatives that match finite
differences. No solve."""

import casadi as ca
import numpy as np
import pytest

from motionopt.geometry import collision_model
from motionopt.geometry.constraint import (PARAMS_PER_PAIR, Linearization, pair_gaps, pair_params,
                                           support_configuration)
from motionopt.geometry.distance import body_witnesses, self_distances
from motionopt.model import load_robot
from motionopt.problem.build import build_problem
from motionopt.problem.point import PointSymbols

from optim_cases import study_config


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def cm(talos):
    return collision_model(talos)


def _coal_distance(cm, robot, q, pair):
    """Independent of motionopt's screening: every geometry-object pair of a body pair by coal on
    the objects' own convex hulls, placements by pinocchio.updateGeometryPlacements."""
    import coal
    import pinocchio as pin

    data = robot.model.createData()
    gdata = pin.GeometryData(cm.geometry)
    pin.updateGeometryPlacements(robot.model, data, cm.geometry, gdata, q)
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    best = np.inf
    for i, j in cm.shape_pairs[pair]:
        # the hull shapes are in their joint's frame: place them at the joint, not at oMg
        Mi = data.oMi[cm.geometry.geometryObjects[i].parentJoint]
        Mj = data.oMi[cm.geometry.geometryObjects[j].parentJoint]
        best = min(best, coal.distance(cm.hull_shapes[i], Mi, cm.hull_shapes[j], Mj, req, coal.DistanceResult()))
    return best


def test_pairs_leave_out_adjacent_srdf_and_touching(talos, cm):
    names = {frozenset(p.split("|")) for p in (cm.pair_name(p) for p in cm.pairs)}
    # adjacent bodies (parent-child joints) are never candidates
    assert frozenset(("leg_left_3_link", "leg_left_4_link")) not in names
    assert ("leg_left_3_link", "leg_left_4_link") in cm.excluded["adjacent"]
    # the SRDF disables arm_left_1 / arm_left_3 ("Never"): not a candidate, reported as srdf
    assert frozenset(("arm_left_1_link", "arm_left_3_link")) not in names
    assert ("arm_left_1_link", "arm_left_3_link") in cm.excluded["srdf"]
    # what the kick drove into each other is a candidate
    assert frozenset(("base_link", "arm_left_5_link")) in names
    assert frozenset(("leg_left_6_link", "leg_right_6_link")) in names
    total = len(cm.bodies) * (len(cm.bodies) - 1) // 2
    assert len(cm.pairs) + sum(len(v) for v in cm.excluded.values()) == total
    assert all(d > 0 for d in cm.rest_distance.values())  # nothing touches at half-sitting
    assert cm.rest_posture == "half_sitting"


def test_body_hulls_contain_their_meshes(talos, cm):
    """Every mesh vertex of a body, placed by Pinocchio's geometry model, is inside (or on) the
    body hull: the hull's facet planes bound it."""
    from scipy.spatial import ConvexHull

    for body in cm.bodies:
        hull = ConvexHull(body.vertices)
        for k in body.shapes:
            obj = cm.geometry.geometryObjects[k]
            if not hasattr(obj.geometry, "vertices"):
                continue
            V = np.array(obj.geometry.vertices(), float)
            V = V @ obj.placement.rotation.T + obj.placement.translation
            assert np.max(V @ hull.equations[:, :3].T + hull.equations[:, 3]) < 1e-9, body.name


def test_self_distances_equal_coal_on_every_close_pair(talos, cm):
    rng = np.random.default_rng(3)
    q0 = talos.postures["half_sitting"]
    for _ in range(3):
        q = q0.copy()
        q[7:] += rng.normal(scale=0.25, size=len(q) - 7)
        d = self_distances(cm, talos, q, screen=0.05)
        close = [p for p, v in d.items() if v <= 0.05]
        assert close
        for p in close:
            assert d[p] == pytest.approx(_coal_distance(cm, talos, q, p), abs=1e-9)
        for p, v in d.items():  # farther pairs get a lower bound of the truth
            if v > 0.05:
                assert v <= _coal_distance(cm, talos, q, p) + 1e-9


@pytest.fixture(scope="module")
def kick_problem():
    config = study_config("kick")
    config["constraints"] = [dict(c, rows="linearized") for c in config["constraints"]
                             if c["type"] == "self_collision"]  # this file's rows (planes: test_collision_planes)
    return build_problem(config)


def _gap_function(problem, pairs):
    cm = collision_model(problem.robot)
    pt = PointSymbols(problem.setup)
    pp = ca.SX.sym("pp", PARAMS_PER_PAIR * len(pairs))
    frames = {k: int(problem.robot.model.getFrameId(b.joint)) for k, b in enumerate(cm.bodies)}
    return pt, ca.Function("gap", [pt.z, pp], [pair_gaps(pt, cm, pairs, frames, pp, 1000.0)])


def _z(problem, pt, qj):
    n = problem.robot.n_joints
    return np.concatenate([qj, np.zeros(2 * n), np.zeros(pt.n_z - 3 * n - 1), [0.8]])


def test_gap_rows_bound_coal_distance_near_their_linearization(kick_problem, cm):
    """Rows linearized at q0 stay below coal's body-hull distance at nearby configurations (a
    separating plane never overestimates), and equal it at q0 up to the soft minimum."""
    robot, setup = kick_problem.robot, kick_problem.setup
    rng = np.random.default_rng(7)
    names = ["base_link|arm_left_5_link", "leg_left_3_link|leg_right_3_link",
             "torso_2_link|arm_left_2_link", "leg_left_3_link|arm_left_7_link"]
    pairs = [next(p for p in cm.pairs if cm.pair_name(p) == n) for n in names]
    pt, gap = _gap_function(kick_problem, pairs)
    q0 = kick_problem.initial_q[robot.q_index].copy()
    arm = [robot.joint_names.index(f"arm_left_{i}_joint") for i in (1, 2, 4)]
    q0[arm] += np.array([0.0, 0.25, -0.6])  # the left arm in towards the hip and thigh
    full0 = support_configuration(robot, setup, q0)
    w0 = body_witnesses(cm, robot, full0, pairs)
    params = np.concatenate([pair_params(cm, w0[p], p) for p in pairs])
    rows0 = np.array(gap(_z(kick_problem, pt, q0), params)).ravel()
    for p, r in zip(pairs, rows0):
        b = cm.bodies[p[1]]
        slack = b.support_error + np.log(len(b.support_set)) / 1000.0
        assert w0[p].distance - slack <= r <= w0[p].distance + 1e-9
    for _ in range(20):
        q = q0 + rng.normal(scale=0.03, size=len(q0))
        full = support_configuration(robot, setup, q)
        truth = body_witnesses(cm, robot, full, pairs)
        rows = np.array(gap(_z(kick_problem, pt, q), params)).ravel()
        for p, r in zip(pairs, rows):
            assert r <= truth[p].distance + 1e-9, cm.pair_name(p)


def test_gap_rows_bound_coal_distance_far_from_their_linearization(kick_problem, cm):
    """Whatever the bodies turn by, the rows stay below the truth: b's side is its support subset
    less its error, not the vertices nearest along the normal at the linearization (those let
    the friction-off kick's forearm 37 mm into the pelvis while its row read +82 mm)."""
    robot, setup = kick_problem.robot, kick_problem.setup
    rng = np.random.default_rng(11)
    names = ["base_link|arm_left_5_link", "base_link|arm_left_4_link", "leg_left_3_link|arm_left_7_link",
             "leg_left_4_link|leg_right_4_link"]
    pairs = [next(p for p in cm.pairs if cm.pair_name(p) == n) for n in names]
    pt, gap = _gap_function(kick_problem, pairs)
    q0 = kick_problem.initial_q[robot.q_index].copy()
    arm = [robot.joint_names.index(f"arm_left_{i}_joint") for i in (1, 2, 4)]
    q0[arm] += np.array([0.0, 0.25, -0.6])
    w0 = body_witnesses(cm, robot, support_configuration(robot, setup, q0), pairs)
    params = np.concatenate([pair_params(cm, w0[p], p) for p in pairs])
    moving = [robot.joint_names.index(n) for n in robot.joint_names
              if n.startswith(("arm_left", "leg_left", "torso"))]
    close = 0
    for _ in range(40):
        q = q0.copy()
        q[moving] += rng.normal(scale=0.5, size=len(moving))
        truth = body_witnesses(cm, robot, support_configuration(robot, setup, q), pairs)
        rows = np.array(gap(_z(kick_problem, pt, q), params)).ravel()
        for p, r in zip(pairs, rows):
            assert r <= truth[p].distance + 1e-9, (cm.pair_name(p), r, truth[p].distance)
            close += truth[p].distance < 0.02
    assert close >= 5  # the draws bring the pairs near or into each other, not only far apart


def test_support_subsets_bound_their_hulls(cm):
    """min over a body's subset along any direction, less its error, is at most the hull's
    (checked on directions the subset was not chosen on)."""
    rng = np.random.default_rng(5)
    D = rng.normal(size=(20000, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    for b in cm.bodies:
        assert len(b.support_set) <= 64 and b.support_error < 0.01
        lo_subset = (D @ b.support_set.T).min(axis=1) - b.support_error
        assert np.all(lo_subset <= (D @ b.vertices.T).min(axis=1) + 1e-12), b.name


def test_gap_row_derivatives_match_finite_differences(kick_problem, cm):
    robot = kick_problem.robot
    pairs = [next(p for p in cm.pairs if cm.pair_name(p) == "base_link|arm_left_5_link")]
    pt, gap = _gap_function(kick_problem, pairs)
    q0 = kick_problem.initial_q[robot.q_index]
    full0 = support_configuration(robot, kick_problem.setup, q0)
    params = pair_params(cm, body_witnesses(cm, robot, full0, pairs)[pairs[0]], pairs[0])
    jac = ca.Function("j", [pt.z], [ca.jacobian(gap(pt.z, params), pt.z)])
    z = _z(kick_problem, pt, q0)
    J = np.array(jac(z))
    h = 1e-6
    for j in [robot.joint_names.index(n) for n in ("arm_left_1_joint", "arm_left_4_joint",
                                                    "torso_2_joint", "leg_right_4_joint")]:
        dz = np.zeros_like(z)
        dz[j] = h
        fd = (float(gap(z + dz, params)) - float(gap(z - dz, params))) / (2 * h)
        assert J[0, j] == pytest.approx(fd, abs=1e-7)
    # the support leg's joints move both bodies alike: no structural dependency on them
    support = robot.joint_names.index("leg_right_4_joint")
    assert J[0, support] == 0.0


def test_linearization_screens_the_pairs_near_along_a_trajectory(kick_problem, cm):
    robot, setup = kick_problem.robot, kick_problem.setup
    q0 = kick_problem.initial_q[robot.q_index]
    lin = Linearization(robot, lambda s: support_configuration(robot, setup, q0))
    near = lin.min_distances(cm)
    exact = self_distances(cm, robot, support_configuration(robot, setup, q0), screen=0.2)
    for p in cm.pairs:
        if exact[p] < 0.2:  # screened pairs are exact body-hull distances (<= shapes' truth)
            assert near[p] <= exact[p] + 1e-9


def test_dense_check_finds_a_planted_collision_at_its_instant(cm):
    """A hand-made Talos motion turns the left shoulder into the chest around one interior dense
    instant: the dense check reports the self_collision violation there, with the value coal gives
    (computed here independently, over every candidate pair), and names the pair."""
    from motionopt.verify.verify import verify

    from dense_cases import bumped_coefficients, dense_grid, hand_made_solution

    config = study_config("kick")
    config["constraints"] = [c for c in config["constraints"] if c["type"] == "self_collision"]
    config["discretization"]["constraint_points"] = 5
    problem = build_problem(config)
    robot = problem.robot
    arm = {"arm_left_1_joint": 0.4, "arm_left_2_joint": -0.15}  # the shoulder into the chest
    sol = hand_made_solution(problem, bumped_coefficients(problem, arm), 0.8)
    s = dense_grid(problem, 4)
    worst = []  # (distance, pair) per dense instant
    for si in s:
        q, _, _ = sol.joints(np.array([si * sol.T]))
        full = support_configuration(robot, problem.setup, q[0])
        worst.append(min((_coal_distance(cm, robot, full, p), cm.pair_name(p)) for p in cm.pairs))
    k = int(np.argmin([d for d, _ in worst]))
    d_k, pair_k = worst[k]
    assert 0 < k < len(s) - 1 and d_k < 0.005 < worst[0][0]  # planted: interior, below the margin
    ver = verify(problem, sol, dense_factor=4, tol=0.0)
    assert ver.min_self_distance["distance"] == pytest.approx(d_k, abs=1e-9)
    assert ver.min_self_distance["pair"] == pair_k and ver.min_self_distance["s"] == pytest.approx(s[k])
    assert ver.terms["self_collision"] == pytest.approx((0.005 - d_k) / 0.01, rel=1e-9)
    assert ver.terms_at["self_collision"] == pytest.approx(s[k], abs=1e-12)


def test_a_penetrating_pair_keeps_the_plane_of_an_earlier_linearization(talos, cm, monkeypatch):
    """Relinearized about a solve that ran one body through another (the pair was not active
    yet: a newcomer), a pair deeper than DEEP keeps the separating direction of the latest earlier trajectory
    where it was farther apart (the penetration's own normal may point the wrong way), turned with
    body a to its placement now, the rest of the witness (placements, for the support vertices)
    its own. Pairs that do not penetrate that deep take the new witness."""
    from motionopt.geometry import trajectory
    from motionopt.geometry.distance import Witness

    a, b = cm.pairs[0], cm.pairs[1]
    table = {"apart": {a: 0.02, b: 0.04}, "through": {a: -0.17, b: -0.01}, "deeper": {a: -0.3, b: 0.01}}
    turn = {"apart": np.eye(3), "through": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
            "deeper": -np.eye(3)}  # body a's rotation in each trajectory

    def fake(_cm, _robot, q, pairs):
        return {p: Witness(table[q][p], np.array([1.0, 0.0, 0.0]) * np.sign(table[q][p]),
                           np.zeros(3), np.zeros(3), (turn[q], np.eye(3))) for p in pairs}

    monkeypatch.setattr(trajectory, "body_witnesses", fake)
    first = Linearization(talos, lambda s: "apart")
    constrained = Linearization(talos, lambda s: "through", previous=first, newcomers=frozenset({b}))
    assert np.allclose(constrained.witnesses(cm, 0.5, [a])[a].normal, [-1.0, 0.0, 0.0])  # was active
    second = Linearization(talos, lambda s: "through", previous=first, newcomers=frozenset({a, b}))
    got = second.witnesses(cm, 0.5, [a, b])
    # a's side from 'apart' (+x in a's frame), turned with a by 90 degrees about z: +y now
    assert np.allclose(got[a].normal, [0.0, 1.0, 0.0]) and got[a].distance == -0.17
    assert got[a].rotations[0] is not None and np.allclose(got[a].rotations[0], turn["through"])
    assert np.allclose(got[b].normal, [-1.0, 0.0, 0.0])  # 1 cm deep: its own witness
    third = Linearization(talos, lambda s: "deeper", previous=second, newcomers=frozenset({a}))
    got = third.witnesses(cm, 0.5, [a])
    assert np.allclose(got[a].normal, [-1.0, 0.0, 0.0])  # the side of 'apart', through the history
    alone = Linearization(talos, lambda s: "through")
    assert np.allclose(alone.witnesses(cm, 0.5, [a])[a].normal, [-1.0, 0.0, 0.0])  # nothing earlier


def test_pairs_a_solve_ran_through_are_found_and_added_on_the_same_linearization(kick_problem, cm,
                                                                                  monkeypatch):
    """run_through: when an unconstrained pair is more than THROUGH inside along a solution, every
    unconstrained pair more than DEEP inside (constrained pairs are the dense check's business;
    without one that went through, none: the next stage's rows keep their earlier side);
    with_pairs adds them to the rows, linearized about the same trajectory as the rows already there."""
    from motionopt.geometry import constraint
    from motionopt.optimize.solve import default_guess, solution_from_x

    (block,) = [b for b in kick_problem.terms.blocks if b.family == "self_collision"]
    active = set(block.params.active)
    free = [p for p in cm.pairs if p not in active]
    deep, shallow, held = free[0], free[1], sorted(active)[0]
    table = {p: 0.5 for p in cm.pairs}
    table.update({deep: -0.17, shallow: -0.06, held: -0.3, free[2]: -0.01})
    assert constraint.DEEP < 0.06 < constraint.THROUGH < 0.17
    monkeypatch.setattr(constraint.Linearization, "min_distances", lambda self, _cm: dict(table))
    s_con = np.linspace(0, 1, 13)
    sol = solution_from_x(kick_problem, default_guess(kick_problem), s_con)
    assert constraint.run_through(kick_problem, sol) == sorted([cm.pair_name(deep), cm.pair_name(shallow)])
    table[deep] = -0.09  # nothing went through: the stage is not solved again
    assert constraint.run_through(kick_problem, sol) == []
    table[deep] = -0.17
    monkeypatch.undo()
    grown = constraint.with_pairs(kick_problem, [cm.pair_name(deep)])
    (new,) = [b for b in grown.terms.blocks if b.family == "self_collision"]
    assert set(new.params.active) == active | {deep}
    assert new.params.linearization is block.params.linearization
    assert cm.pair_name(deep) in new.labels


def test_support_subset_cache_round_trip_and_damage(cm, tmp_path, monkeypatch):
    """The per-user cache gives back exactly what was computed; a damaged entry is computed
    again (and rewritten), never trusted."""
    from motionopt.geometry.collision_model import cached_support_subset, support_subset

    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path))
    V = cm.bodies[20].vertices
    S, e = support_subset(V)
    S1, e1 = cached_support_subset(V)
    files = list((tmp_path / "geometry").glob("support-*.npz"))
    assert len(files) == 1
    S2, e2 = cached_support_subset(V)
    assert np.array_equal(S1, S) and e1 == e and np.array_equal(S2, S) and e2 == e
    files[0].write_bytes(files[0].read_bytes()[:40])  # truncated
    S3, e3 = cached_support_subset(V)
    assert np.array_equal(S3, S) and e3 == e
    S4, _ = cached_support_subset(V)  # rewritten whole
    assert np.array_equal(S4, S)


def test_srdf_pairs_come_from_the_robot_model_not_robot_yaml(talos, monkeypatch):
    """The collision model takes the SRDF the loader resolved (RobotModel.srdf): built with every
    YAML read refused, it still leaves out the SRDF's pairs."""
    import motionopt.core.yamlio
    from motionopt.geometry.collision_model import _build

    def refuse(path, **_):
        raise AssertionError(f"read {path} again")

    monkeypatch.setattr(motionopt.core.yamlio, "read_text_limited", refuse)
    assert talos.srdf is not None and talos.srdf.name == "talos.srdf"
    assert ("arm_left_1_link", "arm_left_3_link") in _build(talos).excluded["srdf"]
