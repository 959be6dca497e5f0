"""Study schema: round trip, defaults, immutability, stable hashes, extends and overrides."""

import copy
import hashlib
import json
import pickle
import typing
from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel, ValidationError

from motionopt.study.diagnostics import _split, model_keys
from motionopt.study.loader import dump_study, load_study
from motionopt.export import FORMATS
from motionopt.optimize.options import HESSIANS, LINEAR_SOLVERS
from motionopt.simulate.choices import COLLISION_MODES, FRICTION_MODELS, GROUND_PRESETS, SOURCES
from motionopt.simulate.variants import VARIANTS
from motionopt.study.schema import (CONSTRAINT_TYPES, CRITERION_TYPES, Exports, FrozenDict, Simulate, Solver,
                                    StudyConfig, canonical_json, point_hash)

DATA = Path(__file__).parent / "data" / "studies"
DOCS = Path(__file__).resolve().parents[1] / "docs" / "studies.md"

MINIMAL = {"name": "m", "robot": "rotor", "motion": {"duration": 1.0, "initial_posture": {"joints": {"spin": 0.0}}},
           "criteria": [{"type": "energy"}]}


def test_round_trip_load_dump_load(tmp_path):
    study = load_study(DATA / "full.yaml")
    text = dump_study(study.config)
    again_path = tmp_path / "again.yaml"
    again_path.write_text(text, encoding="utf-8")
    again = load_study(again_path)
    assert again.config == study.config
    assert again.config.resolved_dict() == study.config.resolved_dict()
    assert [p.hash for p in again.points] == [p.hash for p in study.points]


def test_resolved_dict_is_plain_and_validates_to_the_same_config():
    config = load_study(DATA / "full.yaml").points[0].config
    resolved = config.resolved_dict()
    assert json.loads(json.dumps(resolved)) == resolved  # plain JSON data only
    assert type(resolved["motion"]["fixed_joints"]) is dict
    assert StudyConfig.model_validate(resolved) == config
    assert resolved["sweep"] is None


def test_defaults_are_filled_and_the_input_is_not_written():
    data = copy.deepcopy(MINIMAL)
    before = copy.deepcopy(data)
    resolved = StudyConfig.model_validate(data).resolved_dict()
    assert data == before
    assert resolved["criteria"][0] == {"type": "energy", "name": "energy", "weight": 1.0,
                                       "power": "signed", "positive_smoothing": 1.0}
    assert resolved["discretization"] == {"degree": 3, "coefficients": 9, "integration_points": 61,
                                          "constraint_points": 13, "dense_factor": 10,
                                          "convex_hull_limits": True,
                                          "refinement": {"enabled": True, "tolerance": 0.01, "max_rounds": 3,
                                                         "warm_start": True}}
    assert resolved["friction"] == {"enabled": True, "c_r": 100.0, "continuation": []}
    assert resolved["solver"]["warm_start"] == "nearest" and resolved["solver"]["time_limit"] == 900.0
    assert resolved["motion"]["final_posture"] == "free"
    assert resolved["exports"] == {"formats": ["csv"]}


def test_configs_are_immutable_values():
    config = StudyConfig.model_validate({**MINIMAL, "solver": {"options": {"mu_init": 0.1}}})
    with pytest.raises(ValidationError):
        config.name = "other"
    with pytest.raises(ValidationError):
        config.friction.c_r = 3.0
    with pytest.raises(TypeError):
        config.solver.options["mu_init"] = 1.0
    assert isinstance(config.criteria, tuple) and isinstance(config.friction.continuation, tuple)
    # Values pickle and copy as themselves (they cross process boundaries as resolved dicts anyway).
    assert pickle.loads(pickle.dumps(config)) == config
    assert copy.deepcopy(config) == config
    assert isinstance(pickle.loads(pickle.dumps(FrozenDict(a=1))), FrozenDict)


def test_point_hash_is_sha256_of_canonical_json():
    data = {"b": [1, 2.5], "a": {"y": True, "x": None}}
    expected = hashlib.sha256(b'{"a":{"x":null,"y":true},"b":[1,2.5]}').hexdigest()[:12]
    assert canonical_json(data) == '{"a":{"x":null,"y":true},"b":[1,2.5]}'
    assert point_hash(data) == expected
    assert point_hash({"a": {"x": None, "y": True}, "b": [1, 2.5]}) == expected  # key order
    assert point_hash({**data, "b": [1, 2.6]}) != expected


def test_point_hash_does_not_depend_on_how_a_default_was_written():
    written = StudyConfig.model_validate({**MINIMAL, "friction": {"c_r": 100}}).resolved_dict()
    implied = StudyConfig.model_validate(MINIMAL).resolved_dict()
    assert point_hash(written) == point_hash(implied)


def test_extends_merges_mappings_and_replaces_lists():
    study = load_study(DATA / "extended_kick.yaml")
    c = study.config
    assert c.name == "extended_kick"
    assert c.robot == "mini_biped"  # from the base
    assert c.motion.duration == 1.2 and c.motion.contacts == ("right_foot",)  # merged mapping
    assert c.friction.enabled is True and c.friction.c_r == 1000.0  # merged
    assert c.friction.continuation == (10.0,)  # kept from the base
    assert [t.type for t in c.criteria] == ["energy"]  # list replaced
    assert c.criteria[0].power == "positive"
    # list replaced; the families every study gets unless it lists them follow
    assert [t.type for t in c.constraints] == ["joint_limits", "contact_stability", "self_collision",
                                               "ground_clearance", "rest_contacts"]
    assert c.solver.max_iter == 800 and c.solver.tol == 1e-5
    assert [d.source.name for d in study.files] == ["extended_kick.yaml", "base_kick.yaml"]
    # Lines of values still point at the file that wrote them.
    assert study.where(("solver", "tol")).endswith("base_kick.yaml:15")
    assert study.where(("solver", "max_iter")).endswith("extended_kick.yaml:8")
    assert study.where(("criteria", 0, "power")).endswith("extended_kick.yaml:7")


def test_the_robot_path_is_resolved_against_the_file_that_names_it(tmp_path):
    robot_dir = tmp_path / "robots" / "my_rotor"
    robot_dir.mkdir(parents=True)
    repo_models = Path(__file__).resolve().parents[1] / "models" / "rotor"
    for f in ("robot.yaml", "rotor.urdf"):
        (robot_dir / f).write_text((repo_models / f).read_text())
    (tmp_path / "base.yaml").write_text(yaml.safe_dump({**MINIMAL, "robot": "robots/my_rotor"}))
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "child.yaml").write_text("name: child\nextends: ../base.yaml\n")
    study = load_study(sub / "child.yaml")
    assert study.config.robot == str(robot_dir.resolve())
    assert [e.field for e in study.external_paths] == ["extends", "robot"]  # outside sub/: reported


def _all_keys():
    """(section, key) of every field of the schema, criteria and constraints by type."""
    seen, out = set(), []

    def visit(model, section):
        if model in seen:
            return
        seen.add(model)
        for key in model_keys(model):
            out.append((section, key))
            tp = model.model_fields[key if key in model.model_fields else key + "_"].annotation
            for sub in _models_in(tp):
                visit(sub, key)

    visit(StudyConfig, "study")
    for kind, table in (("criteria", CRITERION_TYPES), ("constraints", CONSTRAINT_TYPES)):
        for name, model in table.items():
            visit(model, name)
    return out


def _models_in(tp):
    bare, _ = _split(tp)
    if isinstance(bare, type) and issubclass(bare, BaseModel):
        return [bare]
    return [m for a in typing.get_args(bare) for m in _models_in(a)]


def test_docs_cover_every_field_and_type():
    text = DOCS.read_text(encoding="utf-8")
    missing = sorted({key for _, key in _all_keys() if f"`{key}`" not in text})
    assert not missing, f"docs/studies.md does not describe: {missing}"
    for name in list(CRITERION_TYPES) + list(CONSTRAINT_TYPES):
        assert f"`{name}`" in text, name


def test_every_study_in_the_docs_loads(tmp_path):
    """Every ```yaml block of docs/studies.md that has a name is a loadable study."""
    (tmp_path / "base_kick.yaml").write_text((DATA / "base_kick.yaml").read_text())  # for `extends`
    text = DOCS.read_text(encoding="utf-8")
    blocks = [b.split("```", 1)[0] for b in text.split("```yaml\n")[1:]]
    studies = [b for b in blocks if b.startswith("name:")]
    assert studies
    for i, block in enumerate(studies):
        path = tmp_path / f"doc{i}.yaml"
        path.write_text(block, encoding="utf-8")
        load_study(path)


# enumerated fields and the constant of the code that uses them
ENUMERATED = [(Solver, "hessian", HESSIANS), (Solver, "linear_solver", LINEAR_SOLVERS),
              (Exports, "formats", FORMATS), (Simulate, "source", SOURCES),
              (Simulate, "ground", tuple(GROUND_PRESETS)), (Simulate, "friction", FRICTION_MODELS),
              (Simulate, "collision", COLLISION_MODES)]


def _choices(model, field):
    """The values a field accepts (of its items, for a list)."""
    tp = model.model_fields[field].annotation
    if typing.get_origin(tp) is tuple:
        tp = typing.get_args(tp)[0]
    return typing.get_args(tp)


@pytest.mark.parametrize("model, field, constant", ENUMERATED, ids=lambda v: getattr(v, "__name__", None))
def test_enumerated_fields_accept_the_values_of_their_constant(model, field, constant):
    """The schema's choices are the code's: a value added to the constant is accepted at load."""
    assert _choices(model, field) == tuple(constant)
    for value in constant:
        model.model_validate({field: [value] if field == "formats" else value})
    with pytest.raises(ValidationError):
        model.model_validate({field: ["nope"] if field == "formats" else "nope"})


@pytest.mark.parametrize("field, values", [(f, c) for _, f, c in ENUMERATED] + [("robustness", tuple(VARIANTS))],
                         ids=lambda v: v if isinstance(v, str) else None)
def test_docs_list_every_accepted_value(field, values):
    rows = [line for line in DOCS.read_text(encoding="utf-8").splitlines() if line.startswith(f"| `{field}` |")]
    assert any(all(f"`{v}`" in row for v in values) for row in rows), (
        f"no row of `{field}` in docs/studies.md lists all of {values}")


def test_loading_a_study_imports_no_solver_simulator_or_viewer():
    """The schema and the loader stay light (`motionopt validate` at start-up): the stage modules
    they take their choices from import no casadi, pinocchio, MuJoCo or rerun."""
    import subprocess
    import sys

    study = Path(__file__).resolve().parents[1] / "studies" / "mini_kick_simulate.yaml"
    probe = ("import sys, motionopt.study.schema as s, motionopt.study.loader as l; "
             f"l.load_study({str(study)!r}); "
             "print(sorted(m for m in ('casadi', 'pinocchio', 'mujoco', 'rerun') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
