"""Blocks with per-point constants (`Block.params`) and separate (kinematic) blocks in their own
per-point Functions: the transcription's gradient, Jacobian and Hessian against casadi's AD of the
NLP graph, the constants reaching each point, and refinement points of a separate block
(interpreted SX, mini_biped)."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.problem.nlp import Transcription
from motionopt.problem.terms import Block
from optim_cases import hessians, perturbed_guess, study_config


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
    ref = ca.Function("ref", [tr.x, tr.p], [tr.f, ca.gradient(tr.f, tr.x), tr.g, ca.jacobian(tr.g, tr.x)])
    x, p = perturbed_guess(problem, 0)
    f0, grad0, g0, J0 = (np.array(v) for v in ref(x, p))
    f1, grad1 = (np.array(v) for v in tr.grad_f_function()(x, p))
    g1, J1 = (np.array(v) for v in tr.jac_g_function()(x, p))
    assert f1 == pytest.approx(f0, rel=1e-13)
    assert np.max(np.abs(grad1 - grad0)) <= 1e-12 * np.max(np.abs(grad0))
    assert np.max(np.abs(g1 - g0)) <= 1e-12 * max(1.0, np.max(np.abs(g0)))
    assert np.max(np.abs(J1 - J0)) <= 1e-12 * np.max(np.abs(J0))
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
