"""The transcription's own derivative Functions (grad_f, jac_g, hess_lag) against casadi's AD of the
NLP graph, and the local-coefficient map against the point map A (interpreted SX, mini_biped)."""

import casadi as ca
import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription

from optim_cases import assert_first_derivatives_match_ad, hessians, perturbed_guess, study_config


@pytest.fixture(scope="module")
def problem():
    return build_problem(study_config("mini_kick"))


@pytest.fixture(scope="module")
def cache():
    return {}  # shared by the module's transcriptions, as the pipeline shares it across rounds


def test_local_coefficients_reproduce_the_point_map(problem, cache):
    """z_k = Lk(basis_k) S_k x + b_k: the basis values and scatter give A_k exactly."""
    tr = Transcription(problem, np.linspace(0, 1, 13), cache=cache)
    basis = ca.SX.sym("basis", 3 * (problem.spline.degree + 1))
    Lk = ca.Function("Lk", [basis], [ca.densify(tr._local_matrix(basis))])
    for grp, A, b, n_z, Z, Y, starts, B in tr.maps:
        A = np.array(ca.densify(A))
        S = np.array(ca.densify(tr._scatter(starts)))
        L = tr.n_local
        for k in range(len(grp.s)):
            local = np.array(Lk(np.array(B[:, k]).ravel()))
            assert np.array_equal(local @ S[k * L:(k + 1) * L], A[k * n_z:(k + 1) * n_z])


def test_gradient_and_jacobian_equal_casadi_ad(problem, cache):
    tr = Transcription(problem, np.linspace(0, 1, 13), cache=cache)
    x, p = perturbed_guess(problem, 0)
    assert_first_derivatives_match_ad(tr, x, p)  # same expressions in another order: to rounding


@pytest.mark.parametrize("refined", [False, True])
def test_exact_hessian_equals_casadi_ad(problem, cache, refined):
    """Exact Hessian = casadi's Hessian of the Lagrangian, also on refined (irregular) points."""
    s_con = np.linspace(0, 1, 13)
    if refined:
        s_con = np.union1d(s_con, [0.037, 0.5123, 0.9])
    tr = Transcription(problem, s_con, hessian="exact", cache=cache)
    x, p = perturbed_guess(problem, 1)
    lg = np.random.default_rng(2).normal(size=tr.g.numel())
    H1, H0 = hessians(tr, x, p, 0.7, lg)
    assert np.max(np.abs(H1 - H0)) <= 1e-11 * np.max(np.abs(H0))


def test_gauss_newton_modes_differ_only_by_the_curvature(problem, cache):
    """'exact-constraints' = exact at constraint points + Gauss-Newton elsewhere: with lam_f = 0
    (no criterion) the integration-only points carry no curvature, so it equals 'exact'; with
    lam_g = 0 at constraint points too it equals 'gauss-newton' plus the criterion's curvature."""
    s_con = np.linspace(0, 1, 13)
    H = {m: Transcription(problem, s_con, hessian=m, cache=cache).hessian_function()
         for m in ("exact", "gauss-newton", "exact-constraints")}
    x, p = perturbed_guess(problem, 3)
    n_g = H["exact"].size1_in(3)
    lg = np.random.default_rng(4).normal(size=n_g)
    ev = {m: np.array(ca.densify(h(x, p, 0.0, lg))) for m, h in H.items()}
    scale = np.max(np.abs(ev["exact"]))
    assert np.max(np.abs(ev["exact-constraints"] - ev["exact"])) <= 1e-12 * scale
    assert np.max(np.abs(ev["gauss-newton"] - ev["exact"])) > 1e-6 * scale
    ev = {m: np.array(ca.densify(h(x, p, 1.0, lg))) for m, h in H.items()}
    assert np.max(np.abs(ev["exact-constraints"] - ev["exact"])) > 1e-6 * scale


def test_limited_memory_builds_no_hessian(problem):
    tr = Transcription(problem, np.linspace(0, 1, 13), hessian="limited-memory", cache={})
    assert set(tr.solver_functions(hessian=False)) == {"grad_f", "jac_g"}
    assert not any(k[1] == "local" for k in tr.cache if isinstance(k, tuple) and len(k) > 1)


def test_unknown_hessian_mode_is_refused(problem):
    with pytest.raises(ValueError, match="unknown Hessian mode"):
        Transcription(problem, np.linspace(0, 1, 13), hessian="newton")


@pytest.mark.parametrize("support", ["single", "double"])
def test_local_transpose_product_equals_the_local_matrix(problem, support):
    """Lk^T v computed without Lk (the gradient's map to local coefficients) equals the product
    with the matrix, for random basis values and v; in double support held by closure
    equalities, with the second foot's wrench coefficients."""
    if support == "double":
        from dense_cases import mini_problem

        problem = mini_problem([{"type": "joint_limits"}], contacts=["right_foot", "left_foot"],
                               closure="equality")
        assert problem.layout.wrench_contacts
    tr = Transcription(problem, np.linspace(0, 1, 5), hessian="limited-memory", cache={})
    nb = problem.spline.degree + 1
    basis, v = ca.SX.sym("basis", 3 * nb), ca.SX.sym("v", tr._local_matrix(ca.SX.sym("b", 3 * nb)).shape[0])
    f = ca.Function("f", [basis, v], [ca.mtimes(tr._local_matrix(basis).T, v),
                                      tr._local_transpose_times(v, basis)])
    rng = np.random.default_rng(7)
    a, b = (np.array(r) for r in f(rng.normal(size=3 * nb), rng.normal(size=v.numel())))
    assert a.shape == b.shape and np.max(np.abs(a - b)) <= 1e-14 * np.max(np.abs(a))
