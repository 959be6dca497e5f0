"""solver.options allow-list against IPOPT itself, failed solves with a message, limits in the docs.

The reference is IPOPT: every option the allow-list accepts, at a value it accepts, must be taken by
IPOPT (no Invalid_Option), and a value just outside the allow-list's range must be refused by IPOPT
too, so the ranges are IPOPT's and not guesses.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from motionopt.optimize import ipopt_options as io
from motionopt.core.limits import LIMITS

DOCS = Path(__file__).resolve().parents[1] / "docs" / "studies.md"


def _ipopt_status(options: dict) -> str:
    import casadi as ca

    x = ca.SX.sym("x", 2)
    try:
        solver = ca.nlpsol("t", "ipopt", {"x": x, "f": ca.sumsqr(x - 1)},
                           {"ipopt": {"print_level": 0, "sb": "yes", **options}, "print_time": False,
                            "error_on_fail": False})
        solver(x0=[0.0, 0.0])
    except RuntimeError as exc:  # IPOPT refused the value when casadi handed it over
        assert "Invalid options were detected by Ipopt" in str(exc), exc
        return "Invalid_Option"
    return solver.stats()["return_status"]


def _inside(spec):
    if not io._numeric(spec):
        return spec[0] if spec != io.YES_NO else True
    kind, lo, lo_in, hi, hi_in = spec
    if lo == -math.inf:
        value = (hi - 1.0) if hi != math.inf else 0.0
    elif hi == math.inf:
        value = lo + (1 if kind == io.INT else 0.5)
    else:
        value = (lo + hi) / 2
    return int(math.ceil(value)) if kind == io.INT else float(value)


# options IPOPT also checks against other options: tested at their default
_DEFAULTS = {"residual_ratio_max": 1e-10, "linear_solver": "mumps"}


def test_ipopt_takes_every_allowed_option_and_refuses_values_outside_its_range():
    wrong = []
    for name, spec in sorted(io.OPTIONS.items()):
        value = _DEFAULTS.get(name, _inside(spec))
        if io.check_option(name, value) is not None:
            wrong.append(f"{name}={value!r}: refused by the allow-list")
        elif _ipopt_status({name: io.to_ipopt(name, value)}) == "Invalid_Option":
            wrong.append(f"{name}={value!r}: allowed but IPOPT refuses it")
        if io._numeric(spec) and spec[1] != -math.inf:
            kind, lo, lo_in, hi, hi_in = spec
            below = lo - 1 if lo_in else lo
            below = int(below) if kind == io.INT else float(below)
            if io.check_option(name, below) is None:
                wrong.append(f"{name}={below!r}: below the range but allowed")
            elif _ipopt_status({name: io.to_ipopt(name, below)}) != "Invalid_Option":
                wrong.append(f"{name}={below!r}: refused but IPOPT takes it (range too narrow)")
    assert not wrong, "\n".join(wrong)
    assert len(io.OPTIONS) > 150


@pytest.mark.parametrize("name", sorted(io.REFUSED))
def test_options_naming_files_or_libraries_are_refused_with_their_name(name):
    message = io.check_option(name, "/tmp/x")
    assert message.startswith(f"IPOPT option '{name}' ") and "a study may not set it" in message


def test_a_missing_linear_solver_fails_with_a_message_and_no_garbage_iterations():
    from motionopt.problem.build import build_problem
    from motionopt.optimize.solve import solve

    from optim_cases import rotor_config

    problem = build_problem(rotor_config())
    out = solve(problem, np.linspace(0, 1, 5), options={**problem.config["solver"], "linear_solver": "ma57"})
    assert out.status == "failed" and out.solver_status == "Invalid_Option"
    assert out.iterations == 0
    assert out.error.startswith("linear solver 'ma57' is not available")
    # yes/no options also take YAML's true/false (converted for IPOPT)
    ok = solve(problem, np.linspace(0, 1, 5), options={**problem.config["solver"],
                                                       "options": {"honor_original_bounds": True}})
    assert ok.status == "converged" and ok.error is None


def test_docs_list_every_limit_and_every_allowed_option():
    text = DOCS.read_text(encoding="utf-8")
    for limit in LIMITS.values():
        row = next((line for line in text.splitlines() if f"`{limit.env}`" in line), None)
        assert row is not None, limit.env
        assert f"| {limit.default} |" in row
    listed = text[text.index("The allowed options"):text.index("\n## post\n")]
    for name in io.OPTIONS:
        assert f"`{name}`" in listed, name
    for name in io.REFUSED:
        assert f"`{name}`" in text


def test_a_point_that_fails_without_a_reason_still_has_an_error_line(tmp_path):
    from motionopt.runs.commands import _point_error
    from motionopt.study.loader import load_study
    from motionopt.runs.runner import run_study
    from test_study_fakes import misbehaving_runner

    path = tmp_path / "s.yaml"
    path.write_text("name: silent\nrobot: mini_biped\nmotion: {duration: 0.8, contacts: [right_foot], "
                    "initial_posture: crouch}\ncriteria: [{type: energy}]\ndescription: silent\n")
    study = load_study(path)
    report = run_study(study, tmp_path / "out", runner=misbehaving_runner, workers=1, progress=False)
    record = report.records[study.points[0].hash]
    assert record["status"] == "failed" and report.exit_code == 1
    assert record["error"] == "the runner reported 'failed' without a reason (Restoration_Failed)"
    assert _point_error(study, study.points[0], record) == record["error"]
