"""The start of an optimization (optimize.guess, `solver.guess`): the kinematic pre-solve keeps the
kinematic rows only, its start meets the motion's targets that the straight line misses, and the
whole optimization from it converges with the pre-solve counted among its solves."""

import io
import re
from pathlib import Path

import numpy as np

from motionopt.optimize.guess import KINEMATIC_FAMILIES, kinematic_guess, kinematic_problem
from motionopt.optimize.solve import solve, solution_from_x
from motionopt.optimize.start import default_guess
from motionopt.optimize.strategy import optimize
from motionopt.problem.build import build_problem
from motionopt.verify.verify import verify

from optim_cases import study_config

REPO = Path(__file__).resolve().parents[1]


def _mini_kick(**overrides):
    return build_problem(study_config("mini_kick", **overrides))


def test_the_kinematic_problem_keeps_kinematic_rows_and_a_smoothness_criterion():
    problem = _mini_kick()
    kin = kinematic_problem(problem)
    families = {b.family for b in problem.terms.blocks}
    assert {"voltage_limits", "contact_stability"} <= families  # the study has dynamics rows...
    assert {b.family for b in kin.terms.blocks} == families & KINEMATIC_FAMILIES  # ...the guess none
    assert [i.name for i in kin.terms.integrands] == ["smoothness"]
    assert not kin.terms.endpoints and not kin.terms.time_costs
    assert kin.terms.coefficient_bounds == problem.terms.coefficient_bounds  # joint, speed limits
    assert kin.layout is problem.layout  # the same decision vector


def test_the_kinematic_start_meets_the_kick_speed_the_straight_line_misses():
    problem = _mini_kick()
    s_con = np.linspace(0, 1, int(problem.config["discretization"]["constraint_points"]))
    solver = dict(problem.config["solver"])
    x, out = kinematic_guess(problem, s_con, lambda p, s, label, own_cache: solve(p, s, options=solver))
    assert out.converged and x is not None
    lay = problem.layout
    straight = default_guess(problem)
    # the contacts' wrenches are the straight line's (the weight shared), the joints the pre-solve's
    assert np.array_equal(x[lay.n_joint_vars:lay.time_index], straight[lay.n_joint_vars:lay.time_index])
    checks = {name: verify(problem, solution_from_x(problem, v, s_con)).terms["kick"]
              for name, v in (("straight", straight), ("kinematic", x))}
    assert checks["straight"] > 0.5       # standing still: the foot's speed target is far off
    assert checks["kinematic"] <= 0.01    # the pre-solve's start meets it (dense Pinocchio check)


def test_an_optimization_from_the_kinematic_guess_converges_and_counts_it():
    problem = _mini_kick(**{"solver.guess": "kinematic"})
    log = io.StringIO()
    result = optimize(problem, solver=dict(problem.config["solver"]), progress=log)
    out = result.outcome
    assert out.converged and result.verification.max_violation <= 0.01
    text = log.getvalue()
    first = re.search(r"^solve \[kinematic guess\]: IPOPT on \d+ variables", text, re.M)
    assert first and text.index(first.group(0)) < text.index("from the given start")
    # the pre-solve is the first of the solves the outcome sums
    assert len(out.timing["solve_iterations"]) >= 2
    assert out.iterations == sum(out.timing["solve_iterations"])


def test_the_default_guess_keeps_every_stored_point_identity(tmp_path):
    """`solver.guess` came after result stores existed: at its default (the earlier behaviour) it
    is not in the resolved config, so a point's hash is what it was; set, it is."""
    from motionopt.study.loader import load_study

    base = tmp_path / "kick.yaml"
    base.write_text("name: g\nextends: " + str(REPO / "studies" / "mini_kick.yaml") + "\n")
    kin = tmp_path / "kin.yaml"
    kin.write_text(base.read_text() + "solver: {guess: kinematic}\n")
    said = tmp_path / "said.yaml"
    said.write_text(base.read_text() + "solver: {guess: straight_line}\n")
    (plain,), (kinematic,), (explicit,) = (load_study(p).points for p in (base, kin, said))
    assert "guess" not in plain.resolved()["solver"]
    assert kinematic.resolved()["solver"]["guess"] == "kinematic"
    assert explicit.hash == plain.hash != kinematic.hash
