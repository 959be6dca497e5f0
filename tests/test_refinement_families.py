"""Refinement points per constraint term (Transcription `extra_points`): a term's refinement points
add that term's rows only; the criterion and its gradient do not change; the transcription's own
Jacobian and Hessian stay right on the new groups (mini_biped, interpreted SX)."""

import shutil
from collections import Counter

import casadi as ca
import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription, _tag

from optim_cases import hessians, perturbed_guess, study_config

S_CON = np.linspace(0, 1, 13)
# 0.05 is an integration point (61 points), 0.037 and 0.7321 are not; 0.5 is on the constraint
# grid (and the kick instant): it adds nothing
EXTRA = {"voltage_limits": [0.037, 0.05, 0.5, 0.7321]}
NEW = {0.037, 0.05, 0.7321}


@pytest.fixture(scope="module")
def problem():
    return build_problem(study_config("mini_kick"))


@pytest.fixture(scope="module")
def cache():
    return {}


@pytest.fixture(scope="module")
def base(problem, cache):
    return Transcription(problem, S_CON, hessian="exact", cache=cache)


@pytest.fixture(scope="module")
def refined(problem, cache):
    return Transcription(problem, S_CON, hessian="exact", cache=cache, extra_points=EXTRA)


def _rows_per_term(tr):
    return Counter(k[0] for k in tr.row_keys())


def test_extra_points_add_rows_of_that_term_only(problem, base, refined):
    (volt,) = [b for b in problem.terms.blocks if b.name == "voltage_limits"]
    assert refined.extra_points.keys() == {"voltage_limits"}
    assert set(np.round(refined.extra_points["voltage_limits"], 9)) == NEW  # 0.5 is on s_con
    kb, kr = base.row_keys(), refined.row_keys()
    assert len(set(kr)) == len(kr) == refined.g.numel() == len(refined.lbg)
    assert set(kb) < set(kr)
    added = Counter(k[0] for k in set(kr) - set(kb))
    assert added == {"voltage_limits": len(NEW) * len(volt.lb)}
    assert {k[1] for k in set(kr) - set(kb)} == NEW
    assert _rows_per_term(refined) - _rows_per_term(base) == added
    # the new rows have the term's own bounds
    lb = dict(zip(kr, refined.lbg))
    ub = dict(zip(kr, refined.ubg))
    for k in set(kr) - set(kb):  # a labelled row's key ends with its label (the joint)
        i = volt.labels.index(k[2])
        assert lb[k] == volt.lb[i] and ub[k] == volt.ub[i]
    # one group per signature; the refinement group evaluates the voltage rows only
    sigs = [g.signature for g in refined.groups]
    assert len(sigs) == len(set(sigs))
    (grp,) = [g for g in refined.groups if g.extra]
    assert grp.extra == ("voltage_limits",) and not grp.con and grp.instant is None
    assert [b.name for b, _, _ in grp.rows] == ["voltage_limits"]
    assert set(np.round(grp.s, 9)) == NEW
    assert grp.w[list(np.round(grp.s, 9)).index(0.05)] > 0  # still an integration point


def test_closure_rows_get_no_refinement_points():
    """Double support: the closure equalities of the extra contact stay on the constraint grid when
    another term gets refinement points (no more equalities than the grid needs)."""
    config = study_config("mini_kick")
    config["motion"]["contacts"] = ["right_foot", "left_foot"]
    config["constraints"] = [c for c in config["constraints"] if c["type"] in
                             ("joint_limits", "speed_limits", "voltage_limits", "contact_stability")]
    problem = build_problem(config)
    names = {b.name for b in problem.terms.blocks}
    assert "closure:left_foot" in names
    extra = {"voltage_limits": [0.11, 0.42], "contact_stability:left_foot": [0.42, 0.9]}
    a = Transcription(problem, S_CON, hessian="limited-memory", cache={})
    b = Transcription(problem, S_CON, hessian="limited-memory", cache={}, extra_points=extra)
    added = _rows_per_term(b) - _rows_per_term(a)
    size = {blk.name: len(blk.lb) for blk in problem.terms.blocks}
    assert added == {"voltage_limits": 2 * size["voltage_limits"],
                     "contact_stability:left_foot": 2 * size["contact_stability:left_foot"]}
    # 0.42 carries both terms, 0.11 and 0.9 one each: three signatures
    assert sorted(g.extra for g in b.groups if g.extra) == [
        ("contact_stability:left_foot",), ("contact_stability:left_foot", "voltage_limits"),
        ("voltage_limits",)]


def test_extra_points_only_for_per_point_terms(problem):
    with pytest.raises(ValueError, match="not a constraint term evaluated at every"):
        Transcription(problem, S_CON, hessian="limited-memory", extra_points={"kick": [0.3]})
    with pytest.raises(ValueError, match="not a constraint term evaluated at every"):
        Transcription(problem, S_CON, hessian="limited-memory", extra_points={"nonsense": [0.3]})
    with pytest.raises(ValueError, match="outside"):
        Transcription(problem, S_CON, hessian="limited-memory",
                      extra_points={"voltage_limits": [1.5]})


def test_group_names_are_distinct_and_stable(problem, cache, refined):
    """A refinement signature has its own Function names (so its own compiled library), the same
    in every transcription; the names of the other groups do not change."""
    other = Transcription(problem, S_CON, hessian="exact", cache=cache,
                          extra_points={"contact_stability:right_foot": [0.2],
                                        "voltage_limits": [0.037]})
    tags = {g.signature: _tag(g) for tr in (refined, other) for g in tr.groups}
    assert len(set(tags.values())) == len(tags)
    for sig, tag in tags.items():
        if not sig[2]:
            assert "_ref_" not in tag
    (grp,) = [g for g in refined.groups if g.extra]
    fns = refined._fn("group", *grp.signature)
    assert "jac_mo_" + _tag(grp) in fns and "mo_" + _tag(grp) + "_hess" in fns
    again = Transcription(problem, S_CON, hessian="limited-memory", cache={},
                          extra_points={"voltage_limits": [0.7321]})
    assert [_tag(g) for g in again.groups if g.extra] == [_tag(grp)]


def test_criterion_and_gradient_do_not_change(problem, base, refined):
    x, p = perturbed_guess(problem, 0)
    f0, g0 = (np.array(v) for v in base.grad_f_function()(x, p))
    f1, g1 = (np.array(v) for v in refined.grad_f_function()(x, p))
    assert f1 == pytest.approx(f0, rel=1e-13)
    assert np.max(np.abs(g1 - g0)) <= 1e-12 * np.max(np.abs(g0))
    F0 = float(ca.Function("f", [base.x, base.p], [base.f])(x, p))
    F1 = float(ca.Function("f", [refined.x, refined.p], [refined.f])(x, p))
    assert F1 == pytest.approx(F0, rel=1e-13)


def test_jacobian_with_refinement_groups_matches_finite_differences(problem, refined):
    tr = refined
    x, p = perturbed_guess(problem, 1)
    g_fun = ca.Function("g", [tr.x, tr.p], [tr.g])
    g0, J = (np.array(ca.densify(v)) for v in tr.jac_g_function()(x, p))
    assert np.max(np.abs(g0.ravel() - np.array(g_fun(x, p)).ravel())) <= 1e-12 * max(1.0, np.max(np.abs(g0)))
    # casadi's AD of the NLP graph: to rounding
    J_ad = np.array(ca.densify(ca.Function("j", [tr.x, tr.p], [ca.jacobian(tr.g, tr.x)])(x, p)))
    assert np.max(np.abs(J - J_ad)) <= 1e-12 * np.max(np.abs(J_ad))
    # central differences, on the rows of the refinement group and on all rows
    rows = np.array([i for i, k in enumerate(tr.row_keys())
                     if k[0] == "voltage_limits" and k[1] in NEW])
    assert rows.size == 3 * 13
    assert np.max(np.abs(J[rows])) > 0
    h = 1e-6
    cols = np.random.default_rng(2).choice(x.size, 12, replace=False)
    cols = np.union1d(cols, [problem.layout.time_index])
    for i in cols:
        e = np.zeros_like(x)
        e[i] = h
        fd = (np.array(g_fun(x + e, p)).ravel() - np.array(g_fun(x - e, p)).ravel()) / (2 * h)
        scale = np.maximum(1.0, np.abs(fd))
        assert np.max(np.abs(J[:, i] - fd) / scale) < 1e-5
        assert np.max(np.abs(J[rows, i] - fd[rows]) / scale[rows]) < 1e-5


def test_exact_hessian_with_refinement_groups_equals_casadi_ad(problem, refined):
    tr = refined
    x, p = perturbed_guess(problem, 3)
    lg = np.random.default_rng(4).normal(size=tr.g.numel())
    H1, H0 = hessians(tr, x, p, 0.7, lg)
    assert np.max(np.abs(H1 - H0)) <= 1e-11 * np.max(np.abs(H0))


@pytest.mark.codegen
@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="no C compiler")
def test_compiled_refinement_group_equals_interpreted(problem):
    """The refinement signature compiles to a library of its own (keyed by its source), which a
    second transcription loads; its values equal the interpreted ones (1e-9)."""
    extra = {"voltage_limits": [0.037, 0.7321]}
    sx = Transcription(problem, S_CON, hessian="gauss-newton", cache={}, extra_points=extra)
    compiled = Transcription(problem, S_CON, hessian="gauss-newton", compile=True, cache={},
                             threads=2, extra_points=extra)
    x, p = perturbed_guess(problem, 5)
    lg = np.random.default_rng(6).normal(size=sx.g.numel())
    for a, b in ((sx.jac_g_function()(x, p), compiled.jac_g_function()(x, p)),
                 (sx.grad_f_function()(x, p), compiled.grad_f_function()(x, p)),
                 ([sx.hessian_function()(x, p, 0.9, lg)], [compiled.hessian_function()(x, p, 0.9, lg)])):
        for u, v in zip(a, b):
            u, v = np.array(ca.densify(u)), np.array(ca.densify(v))
            assert u.shape == v.shape
            assert np.max(np.abs(u - v)) <= 1e-9 * max(1.0, np.max(np.abs(u)))
    again = Transcription(problem, S_CON, hessian="gauss-newton", compile=True, cache={},
                          threads=2, extra_points=extra)
    assert again.timing["libraries_built"] == 0
