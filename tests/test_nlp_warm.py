"""Warm starts: a solve started from a previous outcome's x and multipliers (rows matched by key
when constraint points are added) converges in a fraction of the iterations (mini_biped, SX)."""

import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription
from motionopt.optimize.solve import solve

from optim_cases import study_config


@pytest.fixture(scope="module")
def problem():
    return build_problem(study_config("mini_kick"))


def test_row_keys_identify_rows_across_constraint_grids(problem):
    s_con = np.linspace(0, 1, 13)
    a = Transcription(problem, s_con, hessian="limited-memory", cache={})
    b = Transcription(problem, np.union1d(s_con, [0.3]), hessian="limited-memory", cache={})
    ka, kb = a.row_keys(), b.row_keys()
    assert len(set(ka)) == len(ka) == a.g.numel()
    assert set(ka) < set(kb)
    added = set(kb) - set(ka)
    assert {k[1] for k in added} == {0.3}


def test_warm_start_after_adding_points(problem):
    opts = {**problem.config["solver"], "compile": False, "threads": 1}
    s_con = np.linspace(0, 1, 13)
    cache = {}
    cold = solve(problem, s_con, options=opts, cache=cache)
    assert cold.status == "converged"
    s_new = np.union1d(s_con, [0.21, 0.62])
    warm = solve(problem, s_new, options=opts, cache=cache, warm=cold)
    assert warm.status == "converged"
    assert warm.iterations <= max(5, cold.iterations // 3)
    assert warm.criterion == pytest.approx(cold.criterion, rel=1e-3)  # two more points, same optimum


def test_warm_start_barrier_depends_on_new_rows(problem, monkeypatch):
    """A warm start on the same rows (continuation) starts IPOPT at mu 1e-6; one with rows the
    previous solve did not have (refinement points) at NEW_ROWS_MU_INIT."""
    import casadi as ca

    import motionopt.optimize.solve as solve_module

    seen = []
    real = ca.nlpsol

    def spy(name, plugin, nlp, opts):
        seen.append(dict(opts["ipopt"]))
        return real(name, plugin, nlp, opts)

    monkeypatch.setattr(solve_module.ca, "nlpsol", spy)
    opts = {**problem.config["solver"], "compile": False, "threads": 1}
    s_con = np.linspace(0, 1, 13)
    cache = {}
    cold = solve(problem, s_con, options=opts, cache=cache)
    solve(problem, s_con, options=opts, cache=cache, warm=cold, c_r=50.0)
    solve(problem, s_con, options=opts, cache=cache, warm=cold, extra_points={"voltage_limits": [0.37]})
    assert "mu_init" not in seen[0]
    assert seen[1]["mu_init"] == solve_module.WARM_START_OPTIONS["mu_init"] == 1e-6
    assert seen[2]["mu_init"] == solve_module.NEW_ROWS_MU_INIT
