"""The optimizer: closed-form optimum, derivatives against finite differences, the dense check."""

import casadi as ca
import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription
from motionopt.optimize.solve import default_guess, solve
from motionopt.verify.verify import verify

from optim_cases import rotor_config, study_config


def test_rotor_closed_form_rest_to_rest():
    """J qdd = u, min int R u^2/K^2 dt, q: 0 -> D in T: qdd = 6D/T^2 (1 - 2t/T), cost R/K^2 J^2 12 D^2/T^3."""
    D, T, J, R, K = 1.0, 0.5, 0.05, 0.5, 2.0
    problem = build_problem(rotor_config(D, T))
    out = solve(problem, np.linspace(0, 1, 5), options=problem.config["solver"])
    assert out.status == "converged"
    expected = R / K ** 2 * J ** 2 * 12 * D ** 2 / T ** 3
    # the cubic optimum is representable exactly; what is left is the trapezoid rule on 201 points
    assert out.criterion == pytest.approx(expected, rel=2e-4)
    t = np.linspace(0, T, 41)
    q, qd, qdd = out.solution.joints(t)
    assert np.allclose(qdd[:, 0], 6 * D / T ** 2 * (1 - 2 * t / T), atol=0.01 * 6 * D / T ** 2)
    assert q[0, 0] == pytest.approx(0.0, abs=1e-12) and q[-1, 0] == pytest.approx(D, abs=1e-9)
    assert abs(qd[0, 0]) < 1e-9 and abs(qd[-1, 0]) < 1e-9


@pytest.fixture(scope="module")
def mini_kick_problem():
    return build_problem(study_config("mini_kick"))


def _random_x(problem, seed=0):
    x = default_guess(problem)
    rng = np.random.default_rng(seed)
    x = x + 0.05 * rng.normal(size=x.size)
    if problem.layout.free_time:
        x[problem.layout.time_index] = 0.7
    return x


def test_nlp_gradients_match_finite_differences(mini_kick_problem):
    tr = Transcription(mini_kick_problem, np.linspace(0, 1, 13))
    f = ca.Function("f", [tr.x, tr.p], [tr.f, tr.g])
    jac = ca.Function("j", [tr.x, tr.p], [ca.gradient(tr.f, tr.x), ca.jacobian(tr.g, tr.x)])
    x, p = _random_x(mini_kick_problem), [100.0, 1.0]
    grad, J = (np.array(v) for v in jac(x, p))
    h = 1e-6
    idx = np.random.default_rng(1).choice(x.size, 12, replace=False)
    for i in idx:
        e = np.zeros_like(x); e[i] = h
        fp, gp = (np.array(v).ravel() for v in f(x + e, p))
        fm, gm = (np.array(v).ravel() for v in f(x - e, p))
        assert grad[i, 0] == pytest.approx((fp[0] - fm[0]) / (2 * h), rel=1e-5, abs=1e-6)
        fd = (gp - gm) / (2 * h)
        scale = np.maximum(1.0, np.abs(fd))
        assert np.max(np.abs(J[:, i] - fd) / scale) < 1e-5


@pytest.mark.parametrize("mode", ["exact", "gauss-newton"])
def test_hessian_against_finite_differences(mini_kick_problem, mode):
    """Exact: equals FD of the Lagrangian gradient. Gauss-Newton: differs only by the dynamics'
    own curvature, so it is exact when that curvature's weight mu is zero (no torque terms)."""
    tr = Transcription(mini_kick_problem, np.linspace(0, 1, 13), hessian=mode)
    H = tr.hessian_function()
    lam_f = ca.MX.sym("lf")
    lam_g = ca.MX.sym("lg", tr.g.numel())
    lag = lam_f * tr.f + ca.dot(lam_g, tr.g)
    grad = ca.Function("g", [tr.x, tr.p, lam_f, lam_g], [ca.gradient(lag, tr.x)])
    x, p = _random_x(mini_kick_problem, 2), [100.0, 1.0]
    lg = np.random.default_rng(3).normal(size=tr.g.numel())
    Hx = np.array(H(x, p, 1.0, lg))
    Hx = np.triu(Hx) + np.triu(Hx, 1).T
    h = 1e-6
    fd = np.zeros_like(Hx)
    for i in range(x.size):
        e = np.zeros_like(x); e[i] = h
        fd[:, i] = (np.array(grad(x + e, p, 1.0, lg)) - np.array(grad(x - e, p, 1.0, lg))).ravel() / (2 * h)
    fd = 0.5 * (fd + fd.T)
    scale = np.max(np.abs(fd))
    err = np.max(np.abs(Hx - fd)) / scale
    if mode == "exact":
        assert err < 1e-6
    else:
        assert err > 1e-4  # the dropped curvature is real ...
        assert np.max(np.abs(Hx - fd)) < scale  # ... but the approximation has the right size


def test_layout_rest_and_return(mini_kick_problem):
    """Rest at both ends (zero velocity and acceleration) and the final posture equal to the initial."""
    prob = mini_kick_problem
    x = _random_x(prob, 4)
    from motionopt.optimize.solve import solution_from_x

    sol = solution_from_x(prob, x, np.linspace(0, 1, 13))
    q, qd, qdd = sol.joints(np.array([0.0, sol.T]))
    assert np.allclose(qd, 0, atol=1e-10) and np.allclose(qdd, 0, atol=1e-8)
    assert np.allclose(q[0], q[1], atol=1e-12)


@pytest.fixture(scope="module")
def mini_kick_solution(mini_kick_problem):
    out = solve(mini_kick_problem, np.linspace(0, 1, 13),
                options=dict(mini_kick_problem.config["solver"]))
    return out


def test_mini_kick_converges_and_passes_dense_check(mini_kick_problem, mini_kick_solution):
    out = mini_kick_solution
    assert out.status == "converged", out.solver_status
    ver = verify(mini_kick_problem, out.solution, dense_factor=10)
    assert ver.max_violation <= 0.01, ver.families
    assert set(ver.families) >= {"joint_limits", "speed_limits", "voltage_limits", "contact_stability",
                                 "body_position", "body_velocity"}
    # the kick returns to its stance at rest: mechanical work ~ 0, energy = Joule + friction
    e = ver.energy
    assert abs(e["mechanical_work"]) < 1e-3 * e["joule_losses"]
    assert e["energy_signed"] == pytest.approx(out.criterion, rel=0.01)


def test_dense_check_reports_a_tightened_limit(mini_kick_problem, mini_kick_solution):
    """Verification is independent of the solve: shrink the voltage limit and it must see it."""
    import dataclasses

    from motionopt.problem.terms import Block

    prob = mini_kick_problem
    blocks = []
    for b in prob.terms.blocks:
        if b.family == "voltage_limits":
            b = dataclasses.replace(b, lb=b.lb * 0.01, ub=b.ub * 0.01)
        blocks.append(b)
    tight = dataclasses.replace(prob, terms=dataclasses.replace(prob.terms, blocks=blocks))
    ver = verify(tight, mini_kick_solution.solution, dense_factor=5)
    assert ver.families["voltage_limits"] > 0.5
    assert isinstance(blocks[0], Block)


def test_infeasible_problem_is_a_status():
    config = rotor_config(D=5.0, T=0.5)
    config["constraints"].append({"type": "torque_limits", "scale": 0.01})
    problem = build_problem(config)
    out = solve(problem, np.linspace(0, 1, 5), options={**problem.config["solver"], "max_iter": 200})
    assert out.status in ("infeasible", "max_iterations", "failed")
    assert out.status != "converged"


def test_criteria_are_reported_per_term_with_pinocchio_numbers(mini_kick_problem, mini_kick_solution):
    """The per-term values recomputed with Pinocchio add up to the solver's objective."""
    ver = verify(mini_kick_problem, mini_kick_solution.solution, dense_factor=2)
    assert set(ver.criteria) == {it.name for it in mini_kick_problem.terms.integrands} | \
        {e.name for e in mini_kick_problem.terms.endpoints} | {t.name for t in mini_kick_problem.terms.time_costs}
    assert sum(ver.criteria.values()) == pytest.approx(mini_kick_solution.criterion, rel=1e-9)
    assert set(ver.terms) >= {b.name for b in mini_kick_problem.terms.blocks}


def _cop_ratio(problem, sol, n=121) -> float:
    """Worst centre-of-pressure x of the support sole over the motion, as a fraction of the sole's
    half-length on its side, from Pinocchio numerics at n instants (verify.PointNumeric)."""
    from motionopt.verify.verify import PointNumeric

    sole = problem.robot.contacts[problem.setup.support].sole
    worst = 0.0
    for t in np.linspace(0.0, sol.T, n):
        f = PointNumeric(problem, sol, t).wrench(problem.setup.support)
        px = -(f[4] + sole.z_surf * f[0]) / f[2]
        worst = max(worst, px / sole.x_pos, -px / sole.x_neg)
    return worst


def test_sole_scale_keeps_the_cop_in_the_shrunk_sole(mini_kick_problem, mini_kick_solution):
    """contact_stability's sole_scale shrinks the sole the CoP must stay in: with a scale below the
    unscaled optimum's worst CoP ratio, the new optimum's CoP stays within the scaled sole."""
    free = _cop_ratio(mini_kick_problem, mini_kick_solution.solution)
    assert 0.2 < free <= 1.01
    scale = 0.8 * min(free, 1.0)
    config = study_config("mini_kick")
    for c in config["constraints"]:
        if c["type"] == "contact_stability":
            c["sole_scale"] = scale
    problem = build_problem(config)
    out = solve(problem, np.linspace(0, 1, 13), options=dict(config["solver"]))
    assert out.status == "converged", out.solver_status
    assert _cop_ratio(problem, out.solution) <= scale * 1.02  # 2%: between constraint points
