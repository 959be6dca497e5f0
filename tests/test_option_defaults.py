"""The defaults of the fields the problem builder reads are written once: every defaulted scalar
field of the study schema's sections and terms equals its table (problem/options.py,
geometry/options.py, optimize/options.py), every table entry is such a field, and a partial
mapping builds the same problem as the study the schema validates from it (it did not: the
builder's own defaults said final_posture 'initial' and a regularization weight of 1e-6 where the
schema says 'free' and 1.0)."""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.geometry.options import SELF_COLLISION
from motionopt.optimize.options import DEFAULT_HESSIAN, POSTURE, POSTURE_TARGET
from motionopt.problem.build import build_problem
from motionopt.problem.options import DISCRETIZATION, FRICTION, MOTION, REFINEMENT, TERMS
from motionopt.study.motion import (Discretization, Friction, Motion, PostureTarget, Refinement,
                                    SolvedPosture)
from motionopt.study.schema import StudyConfig
from motionopt.study.stages import Solver
from motionopt.study.terms import CONSTRAINT_TYPES, CRITERION_TYPES

SCALARS = (bool, int, float, str)


def scalar_defaults(model) -> dict:
    """{field: default} of the model's fields with a scalar default (None, tuples and nested
    sections are not the builder's defaults)."""
    out = {}
    for name, info in model.model_fields.items():
        if info.is_required() or info.default_factory is not None:
            continue
        if isinstance(info.default, SCALARS):
            out[info.alias or name] = info.default
    return out


def drift(model, table: dict, skip=("name", "type")) -> list[str]:
    """The fields where the schema and the table disagree, or that only one of them has."""
    schema = {k: v for k, v in scalar_defaults(model).items() if k not in skip}
    out = [f"{k}: schema {schema.get(k)!r}, table {table.get(k)!r}"
           for k in sorted(set(schema) | set(table)) if schema.get(k, object) != table.get(k, object)]
    return out


SECTIONS = [(Motion, MOTION), (Discretization, DISCRETIZATION), (Refinement, REFINEMENT),
            (Friction, FRICTION), (SolvedPosture, POSTURE), (PostureTarget, POSTURE_TARGET)]


@pytest.mark.parametrize("model,table", SECTIONS, ids=[m.__name__ for m, _ in SECTIONS])
def test_section_defaults_are_their_tables(model, table):
    assert drift(model, table) == []


@pytest.mark.parametrize("kind", sorted({**CRITERION_TYPES, **CONSTRAINT_TYPES}))
def test_term_defaults_are_their_tables(kind):
    model = {**CRITERION_TYPES, **CONSTRAINT_TYPES}[kind]
    assert drift(model, TERMS[kind]) == []


def test_every_term_type_has_a_table_and_self_collision_is_geometrys():
    assert set(TERMS) == set(CRITERION_TYPES) | set(CONSTRAINT_TYPES)
    assert all(TERMS["self_collision"][k] == v for k, v in SELF_COLLISION.items())
    assert scalar_defaults(Solver)["hessian"] == DEFAULT_HESSIAN


def test_the_comparison_finds_a_default_written_twice():
    """A table that says otherwise than the schema (as the builder's final_posture 'initial' did
    against the schema's 'free') and a field the table lacks are both reported."""
    assert drift(Motion, {**MOTION, "final_posture": "initial"}) == [
        "final_posture: schema 'free', table 'initial'"]
    short = dict(TERMS["self_collision"])
    del short["activation"]
    assert drift(CONSTRAINT_TYPES["self_collision"], short) == ["activation: schema 0.03, table None"]


PARTIAL = {
    "name": "partial", "robot": "mini_biped",
    "motion": {"duration": 0.8, "contacts": ["right_foot"], "initial_posture": "crouch"},
    "discretization": {"coefficients": 7, "integration_points": 9, "constraint_points": 5},
    "criteria": [{"type": "energy"}, {"type": "regularization"},
                 {"type": "body_speed", "frame": "left_sole", "direction": [1.0, 0.0, 0.0]}],
    "constraints": [{"type": "joint_limits"}, {"type": "contact_stability"},
                    {"type": "ground_clearance"}, {"type": "rest_contacts"}],
}


def _fingerprint(problem) -> tuple:
    blocks = tuple((b.name, b.family, tuple(np.round(b.lb, 12)), tuple(np.round(b.ub, 12)),
                    tuple(b.points or ())) for b in problem.terms.blocks)
    return (problem.layout.n_x, problem.free_time, problem.setup.friction, problem.setup.c_r,
            tuple(np.round(problem.final_q, 12)), blocks,
            tuple((i.name, i.weight) for i in problem.terms.integrands),
            tuple((e.name, e.s, e.weight) for e in problem.terms.endpoints))


def test_a_partial_mapping_builds_the_problem_of_its_validated_study(mini_biped):
    validated = StudyConfig.model_validate(PARTIAL).resolved_dict()
    assert validated["motion"]["rest_order"] == MOTION["rest_order"]  # filled by the schema
    assert _fingerprint(build_problem(PARTIAL)) == _fingerprint(build_problem(validated))
