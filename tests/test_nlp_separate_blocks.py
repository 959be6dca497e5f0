"""Blocks with per-point constants (`Block.params`) and separate (kinematic) blocks in their own
per-point Functions: the transcription's gradient, Jacobian and Hessian against casadi's AD of the
NLP graph, the constants reaching each point, and refinement points of a separate block
(interpreted SX, mini_biped)."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription
from motionopt.problem.terms import Block
from optim_cases import (assert_first_derivatives_match_ad, bent_lift_problem, hessians,
                         perturbed_guess, study_config)


def _hand_rows(pt, pp):
    """A kinematic row pair with constants: pp[0] * |p_hand - pp[1:4]|^2 and a product of two
    joints (a coupling across chains)."""
    fid = pt.robot.model.getFrameId("forearm")
    p = pt.frame_placement(fid)[1]
    return ca.vertcat(pp[0] * ca.sumsqr(p - pp[1:4]), pt.q[0] * pt.q[-1] + pp[4])


def _params(s):
    return np.array([1.0 + s, 0.1 * s, -0.2, 0.5 + s * s, 0.01 * s])


@pytest.fixture(scope="module")
def problem():
    base = build_problem(study_config("mini_kick"))
    extra = Block(name="hand_sep", family="test", expr=_hand_rows, lb=np.array([-np.inf, -1.0]),
                  ub=np.array([1.0, 1.0]), limit=np.ones(2), labels=("dist", "prod"), n_params=5,
                  params=_params, separate=True, key="hand_sep:1")
    inline = dataclasses.replace(extra, name="hand_inline", separate=False, key="")
    terms = dataclasses.replace(base.terms, blocks=list(base.terms.blocks) + [extra, inline])
    return dataclasses.replace(base, terms=terms)


@pytest.mark.parametrize("refined", [False, True])
def test_derivatives_equal_casadi_ad(problem, refined):
    extra = {"hand_sep": [0.041, 0.333, 0.777]} if refined else None
    tr = Transcription(problem, np.linspace(0, 1, 13), hessian="exact", cache={}, extra_points=extra)
    x, p = perturbed_guess(problem, 0)
    assert_first_derivatives_match_ad(tr, x, p)
    lg = np.random.default_rng(2).normal(size=tr.g.numel())
    H1, H0 = hessians(tr, x, p, 0.7, lg)
    assert np.max(np.abs(H1 - H0)) <= 1e-11 * np.max(np.abs(H0))


def test_separate_rows_equal_the_inline_rows_point_by_point(problem):
    """The separate block and its inline twin give the same values at every constraint point,
    each with the constants of its own s (what the dense check will evaluate numerically)."""
    tr = Transcription(problem, np.linspace(0, 1, 13), cache={})
    x, p = perturbed_guess(problem, 1)
    g = np.array(ca.Function("g", [tr.x, tr.p], [tr.g])(x, p)).ravel()
    keys = tr.row_keys()
    by_key = dict(zip(keys, g))
    sep = {(k[1], k[2]): v for k, v in by_key.items() if k[0] == "hand_sep"}
    inl = {(k[1], k[2]): v for k, v in by_key.items() if k[0] == "hand_inline"}
    assert len(sep) == 2 * 13 and sep.keys() == inl.keys()
    for key in sep:
        assert sep[key] == pytest.approx(inl[key], rel=1e-12, abs=1e-14)
    # labelled rows: keys carry the labels, and the constants differ from point to point
    assert {k[2] for k in keys if k[0] == "hand_sep"} == {"dist", "prod"}
    prods = [sep[(s, "prod")] for s in sorted({s for s, _ in sep})]
    assert np.ptp(prods) > 0


def test_refinement_points_of_a_separate_block_add_only_its_rows(problem):
    base = Transcription(problem, np.linspace(0, 1, 13), cache={})
    tr = Transcription(problem, np.linspace(0, 1, 13), cache={},
                       extra_points={"hand_sep": [0.041, 0.333]})
    assert tr.g.numel() == base.g.numel() + 2 * 2
    added = set(tr.row_keys()) - set(base.row_keys())
    assert {k[0] for k in added} == {"hand_sep"} and {k[1] for k in added} == {0.041, 0.333}


def test_closed_chain_curvature_is_exact():
    """With closing chains (double support: the left leg by closed-form IK; a box held by both
    hands: the right arm by the arm IK), a separate block's curvature is casadi's full Hessian
    through the inverse kinematics, Jc^T Hess_q(lam . g) Jc + sum_k (lam . dg/dq_k) Hess_z(q_k)
    (computed per point, not per row), and the IK's own curvature is not negligible."""
    from motionopt.problem.point import PointSymbols

    base = bent_lift_problem()  # Talos in double support, both hands on the box
    assert base.setup.closed_legs and base.setup.closed_arms

    def rows(pt, pp):  # the left knee (closing leg) and the right wrist (closing arm) frames
        R, p = pt.frame_placement(pt.robot.model.getFrameId("leg_left_4_link"))
        _, h = pt.frame_placement(pt.robot.model.getFrameId("arm_right_7_link"))
        return ca.vertcat(ca.sumsqr(p - pp[0:3]), R[0, 2] * pp[3], ca.sumsqr(h - pp[0:3]) * pp[3])

    block = Block(name="shank", family="test", expr=rows, lb=np.array([-np.inf, -1.0, -1.0]),
                  ub=np.ones(3), limit=np.ones(3), n_params=4,
                  params=lambda s: np.array([0.1, 0.05, 0.2, 1.0 + s]), separate=True, key="shank:1")
    problem = dataclasses.replace(base, terms=dataclasses.replace(base.terms, blocks=[block]))
    tr = Transcription(problem, np.linspace(0, 1, 5), hessian="exact", cache={})
    (grp,) = [g for g in tr.groups if g.separate]
    fns = tr._fn("group", *grp.signature)
    hess = next(f for name, f in fns.items() if name.endswith("_hess"))
    pt = PointSymbols(problem.setup, split_dynamics=True)
    pp, lam = ca.SX.sym("pp", 4), ca.SX.sym("lam", 3)
    full = ca.Function("full", [pt.z, pp, lam], [ca.hessian(ca.dot(lam, rows(pt, pp)), pt.z)[0]])
    open_pt = PointSymbols(dataclasses.replace(problem.setup, closed_legs=(), closed_arms=()))
    grad_open = ca.Function("g", [open_pt.q, pp, lam],
                            [ca.gradient(ca.dot(lam, rows(open_pt, pp)), open_pt.q)])
    closed = ca.Function("qc", [pt.z], [pt.q])
    hess_q = ca.Function("hq", [pt.z, open_pt.q], [ca.hessian(ca.dot(open_pt.q, pt.q), pt.z)[0]])
    x, p = perturbed_guess(problem, 4, T=1.2)
    A, b, n_z, *_ = tr.point_map(grp.s[1:2])
    z = np.array(ca.mtimes(A, x) + b).ravel()
    P = np.concatenate([p, [0.1, 0.05, 0.2, 1.0 + grp.s[1]]])
    L = np.array([0.7, -1.3, 0.4])
    own = np.array(ca.densify(hess(z, P, L)))
    want = np.triu(np.array(ca.densify(full(z, P[2:], L))))
    assert np.max(np.abs(own - want)) <= 1e-9 * max(1.0, np.max(np.abs(want)))
    # the IK's own curvature, sum_k (lam . dg/dq_k) Hess_z(q_k), is a real part of it
    gq = np.array(grad_open(np.array(closed(z)).ravel(), P[2:], L)).ravel()
    ik = np.triu(np.array(ca.densify(hess_q(z, gq))))
    assert np.max(np.abs(ik)) > 1e-3 * np.max(np.abs(want))


def _plane_like_rows(pt, pp, aux):
    """Rows bilinear in a point's own variables and the kinematics (as separating planes are)."""
    fid = pt.robot.model.getFrameId("forearm")
    p = pt.frame_placement(fid)[1]
    return ca.vertcat(ca.dot(aux[0:3], p) - aux[3], ca.sumsqr(aux[0:3]), aux[3] * pt.q[0] * pt.q[-1])


def _aux_start(solution, s_values):
    return np.array([[0.3 + s, -0.2, 0.5 - s, 0.1 * s] for s in s_values])


@pytest.fixture(scope="module")
def aux_problem():
    base = build_problem(study_config("mini_kick"))
    block = Block(name="planes", family="test", expr=_plane_like_rows, lb=np.array([0.0, -np.inf, -1.0]),
                  ub=np.array([np.inf, 1.0, 1.0]), limit=np.ones(3), labels=("gap", "unit", "mix"),
                  separate=True, key="planes:1", n_aux=4, aux_lb=-np.ones(4), aux_ub=np.ones(4),
                  aux_init=_aux_start)
    terms = dataclasses.replace(base.terms, blocks=list(base.terms.blocks) + [block])
    return dataclasses.replace(base, terms=terms)


@pytest.mark.parametrize("refined", [False, True])
def test_own_variables_of_a_separate_block_have_exact_derivatives(aux_problem, refined):
    """A block with per-point variables of its own (`Block.n_aux`): x grows by 4 per point of the
    block, and the transcription's gradient, Jacobian and exact Hessian (cross terms between the
    own variables and the spline coefficients included) equal casadi's AD of the NLP graph."""
    extra = {"planes": [0.041, 0.333]} if refined else None
    tr = Transcription(aux_problem, np.linspace(0, 1, 13), hessian="exact", cache={}, extra_points=extra)
    n_points = 13 + (2 if refined else 0)
    assert tr.n_x == aux_problem.layout.n_x + 4 * n_points == len(tr.aux_keys())+ aux_problem.layout.n_x
    x, p = perturbed_guess(aux_problem, 0)
    x = tr.full_x(x) + 0.05 * np.random.default_rng(3).normal(size=tr.n_x)
    assert_first_derivatives_match_ad(tr, x, p)
    lg = np.random.default_rng(2).normal(size=tr.g.numel())
    H1, H0 = hessians(tr, x, p, 0.7, lg)
    assert np.max(np.abs(H1 - H0)) <= 1e-11 * np.max(np.abs(H0))
    assert np.any(H0[: aux_problem.layout.n_x, aux_problem.layout.n_x:] != 0)  # cross terms exist


def test_own_variables_start_from_the_block_and_carry_over_by_point(aux_problem):
    """Start values come from `aux_init` at each point; a transcription with refinement points
    keeps the values of the points both have (by key) and starts the new ones from aux_init."""
    base = Transcription(aux_problem, np.linspace(0, 1, 13), cache={})
    x, _ = perturbed_guess(aux_problem, 0)
    x0 = base.full_x(x)
    n = aux_problem.layout.n_x
    own = x0[n:].reshape(-1, 4)
    s = np.array([k[1] for k in base.aux_keys()[::4]])
    assert np.allclose(own, _aux_start(None, s))
    moved = x0.copy()
    moved[n:] += 0.25
    refined = Transcription(aux_problem, np.linspace(0, 1, 13), cache={}, extra_points={"planes": [0.5 + 1 / 48]})
    x1 = refined.full_x(moved, base.aux_keys())
    by_key = dict(zip(refined.aux_keys(), x1[n:]))
    for key, value in zip(base.aux_keys(), moved[n:]):
        assert by_key[key] == value
    assert by_key[("planes", round(0.5 + 1 / 48, 9), 0)] == pytest.approx(0.3 + 0.5 + 1 / 48)
    assert np.array_equal(x1[:n], moved[:n])


def test_own_variables_on_closed_chains_have_the_exact_hessian():
    """Own variables of a separate block on closing chains (the lift's second foot and second
    hand): the curvature through the inverse kinematics with the variables beside the open
    joints, against casadi's AD Hessian of the whole NLP."""
    base = bent_lift_problem()
    assert base.setup.closed_legs and base.setup.closed_arms

    def rows(pt, pp, aux):  # the closing leg's knee and the closing arm's wrist, bilinear in aux
        _, p = pt.frame_placement(pt.robot.model.getFrameId("leg_left_4_link"))
        _, h = pt.frame_placement(pt.robot.model.getFrameId("arm_right_7_link"))
        return ca.vertcat(ca.dot(aux[0:3], p - h), ca.sumsqr(aux[0:3]) * aux[3], aux[3] * ca.sumsqr(h))

    block = Block(name="planes", family="test", expr=rows, lb=np.array([0.0, -np.inf, -1.0]),
                  ub=np.array([np.inf, 1.0, 1.0]), limit=np.ones(3), separate=True, key="planes:cc",
                  n_aux=4, aux_lb=-np.ones(4), aux_ub=np.ones(4), aux_init=_aux_start)
    problem = dataclasses.replace(base, terms=dataclasses.replace(base.terms, blocks=[block]))
    tr = Transcription(problem, np.linspace(0, 1, 5), hessian="exact", cache={})
    x, p = perturbed_guess(problem, 4, T=1.2)
    x = tr.full_x(x)
    lg = np.random.default_rng(5).normal(size=tr.g.numel())
    H1, H0 = hessians(tr, x, p, 0.0, lg)
    assert np.max(np.abs(H1 - H0)) <= 1e-9 * np.max(np.abs(H0))
    n = problem.layout.n_x
    assert np.any(H0[:n, n:] != 0) and np.any(np.triu(H0[n:, n:], 1) != 0)
