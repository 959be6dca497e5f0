"""Malformed studies: each gives ONE line `file:line: field: message (expected ...)`.

Table-driven: every case is a study text written to tmp_path, the line and field the message must
name, and a fragment of the expectation it must state.
"""

from pathlib import Path

import pytest

from motionopt.core.errors import FieldError, UserError
from motionopt.study.checks import check_robot_names
from motionopt.study.diagnostics import StudyError
from motionopt.study.loader import load_study

DATA = Path(__file__).parent / "data" / "studies"

# Line numbers of BASE: 1 name, 2 robot, 3 motion, 4 duration, 5 contacts, 6 initial_posture,
# 7 criteria, 8 the energy criterion; anything appended starts at line 9.
BASE = """\
name: kick
robot: mini_biped
motion:
  duration: 0.8
  contacts: [right_foot]
  initial_posture: crouch
criteria:
  - {type: energy}
"""


def edit(old, new):
    assert old in BASE
    return BASE.replace(old, new)


CASES = [
    # id, study text, line, field, fragment of the message
    ("negative duration", edit("duration: 0.8", "duration: -1"), 4, "motion.duration",
     "got -1 (expected a number > 0)"),
    ("string for number", edit("duration: 0.8", "duration: fast"), 4, "motion.duration",
     "got 'fast' (expected a number > 0)"),
    ("quoted number", edit("duration: 0.8", "duration: '0.8'"), 4, "motion.duration", "expected a number"),
    ("missing name", edit("name: kick\n", ""), 1, "name", "required field is missing"),
    ("unknown top key", BASE + "frictoin: {c_r: 3}\n", 9, "frictoin", "did you mean 'friction'?"),
    ("unknown nested key", BASE + "friction: {c_rr: 3}\n", 9, "friction.c_rr", "did you mean 'c_r'?"),
    ("unknown criterion type", edit("{type: energy}", "{type: enrgy}"), 8, "criteria[0].type",
     "unknown criterion type 'enrgy' (did you mean 'energy'?)"),
    ("criterion without type", edit("{type: energy}", "{weight: 2}"), 8, "criteria[0].type",
     "missing 'type' (expected one of: energy, time, body_speed, regularization"),
    ("bad literal", edit("{type: energy}", "{type: energy, power: positiv}"), 8, "criteria[0].power",
     "did you mean 'positive'?"),
    ("negative weight", edit("{type: energy}", "{type: energy, weight: -1}"), 8, "criteria[0].weight",
     "expected a number >= 0"),
    ("no criteria", edit("criteria:\n  - {type: energy}\n", "criteria: []\n"), 7, "criteria",
     "empty list (expected a non-empty list"),
    ("float for integer", BASE + "discretization: {degree: 2.0}\n", 9, "discretization.degree",
     "got 2.0 (expected an integer >= 1)"),
    ("coefficients <= degree", BASE + "discretization: {degree: 3, coefficients: 3}\n", 9,
     "discretization.coefficients", "expected coefficients > degree"),
    ("contact twice", edit("[right_foot]", "[right_foot, right_foot]"), 5, "motion.contacts[1]",
     "contact 'right_foot' is named twice"),
    ("free time without bounds", edit("duration: 0.8", "duration: 0.8\n  free_time: true"), 3,
     "motion.duration_bounds", "required when free_time is true"),
    ("duration outside bounds",
     edit("duration: 0.8", "duration: 5.0\n  free_time: true\n  duration_bounds: [0.3, 3.0]"), 4,
     "motion.duration", "outside duration_bounds [0.3, 3]"),
    ("bounds not ordered",
     edit("duration: 0.8", "duration: 1.0\n  free_time: true\n  duration_bounds: [3.0, 0.3]"), 6,
     "motion.duration_bounds", "expected [min, max] with min < max"),
    ("bounds too short", edit("duration: 0.8", "duration: 1.0\n  duration_bounds: [3.0]"), 5,
     "motion.duration_bounds", "got 1 item (expected a list of 2 values"),
    ("time criterion with fixed time", BASE + "  - {type: time}\n", 9, "criteria[1].type",
     "expected motion.free_time: true"),
    ("fraction out of range", BASE + "constraints:\n  - {type: body_position, frame: hand, at: 2, "
     "position: initial}\n", 10, "constraints[0].at", "got 2 (expected a number in [0, 1])"),
    ("vector of two", BASE + "constraints:\n  - {type: body_position, frame: hand, at: 0.0, "
     "position: [1, 2]}\n", 10, "constraints[0].position", "got 2 items (expected [x, y, z]"),
    ("position keyword typo", BASE + "constraints:\n  - {type: body_position, frame: hand, at: 0.0, "
     "position: initiall}\n", 10, "constraints[0].position", "did you mean 'initial'?"),
    ("bad axes", BASE + "constraints:\n  - {type: body_position, frame: hand, at: 0.0, "
     "position: final, axes: xq}\n", 10, "constraints[0].axes", "expected a non-empty subset of 'xyz'"),
    ("zero normal", BASE + "constraints:\n  - {type: half_plane, frame: hand, normal: [0, 0, 0], "
     "point: [0, 0, 0]}\n", 10, "constraints[0].normal", "must not be the zero vector"),
    ("same name twice", BASE + "constraints:\n  - {type: joint_limits}\n  - {type: joint_limits}\n",
     11, "constraints[1].name", "expected unique names"),
    ("stability contact not in motion", BASE + "constraints:\n  - {type: contact_stability, "
     "contacts: [left_foot]}\n", 10, "constraints[0].contacts[0]", "expected one of: right_foot"),
    ("sole scale above 1", BASE + "constraints:\n  - {type: contact_stability, sole_scale: 1.5}\n",
     10, "constraints[0].sole_scale", "1.5"),
    ("override limits not ordered", BASE + "constraints:\n  - {type: joint_limits, overrides: "
     "{left_knee: [1.0, 0.0]}}\n", 10, "constraints[0].overrides.left_knee", "lower < upper"),
    ("unknown constraint type", BASE + "constraints:\n  - {type: joint_limit}\n", 10,
     "constraints[0].type", "did you mean 'joint_limits'?"),
    ("hessian typo", BASE + "solver: {hessian: exat}\n", 9, "solver.hessian", "did you mean 'exact'?"),
    ("option not scalar", BASE + "solver: {options: {mu_init: [1]}}\n", 9, "solver.options.mu_init",
     "got [1] (expected a string, a number or true/false)"),
    ("unknown export format", BASE + "exports: {formats: [csv, fmu4]}\n", 9, "exports.formats[1]",
     "expected one of: 'csv', 'openhrp', 'fmu2', 'fmu3'"),
    ("string for bool", BASE + "post: {enabled: 'no'}\n", 9, "post.enabled", "expected true or false"),
    ("posture not a name", edit("initial_posture: crouch", "initial_posture: 3"), 6,
     "motion.initial_posture", "expected a posture name or a mapping {joints: {joint: value}}"),
    ("posture key typo", edit("initial_posture: crouch", "initial_posture: {jionts: {left_knee: 1}}"),
     6, "motion.initial_posture.jionts", "did you mean 'joints'?"),
    ("name with space", edit("name: kick", "name: my kick"), 1, "name", "expected a folder name"),
    ("continuation not increasing", BASE + "friction:\n  c_r: 100\n  continuation: [10, 5]\n", 11,
     "friction.continuation[1]", "expected strictly increasing values"),
    ("empty sweep list", BASE + "sweep:\n  grid: {friction.c_r: []}\n", 10, "sweep.grid.friction.c_r",
     "empty list"),
    ("unknown sweep path", BASE + "sweep:\n  grid: {friction.cr: [1, 2]}\n", 10, "sweep.grid.friction.cr",
     "'friction' has no field 'cr' (did you mean 'c_r'?)"),
    ("zip lengths differ", BASE + "sweep:\n  zip:\n    friction.c_r: [1, 2]\n    discretization.degree: [1]\n",
     12, "sweep.zip.discretization.degree", "expected zip lists of equal lengths"),
    ("bad swept value", BASE + "sweep:\n  grid:\n    friction.c_r:\n      - 10\n      - -2\n", 13,
     "friction.c_r", "got -2 (expected a number > 0) (sweep point 2: friction.c_r=-2)"),
    ("sweep overlap", BASE + "sweep:\n  grid: {friction: [{enabled: false}], friction.c_r: [1]}\n", 10,
     "sweep.grid.friction.c_r", "overlaps the swept 'friction'"),
    ("empty sweep", BASE + "sweep: {}\n", 9, "sweep", "no swept parameters"),
    ("unknown named criterion", BASE + "sweep:\n  grid: {criteria.enrgy.weight: [1, 2]}\n", 10,
     "sweep.grid.criteria.enrgy.weight", "did you mean 'energy'?"),
    ("same point twice", BASE + "sweep:\n  grid: {friction.c_r: [1, 1.0]}\n", 10,
     "sweep.grid.friction.c_r[1]", "expected distinct values"),
    ("unknown robot", edit("robot: mini_biped", "robot: mini_bipd"), 2, "robot",
     "did you mean 'mini_biped'?"),
    ("extends missing file", BASE + "extends: nothere.yaml\n", 9, "extends",
     "expected a path relative to this file"),
    ("selector of an unswept path", BASE + "dashboard: {compare_with: [friction.cr=10]}\n"
     "sweep: {grid: {friction.c_r: [10, 100]}}\n", 9, "dashboard.compare_with[0]",
     "'friction.cr' is not a swept parameter (did you mean 'friction.c_r'?)"),
    ("selector matching no point", BASE + "dashboard: {compare_with: [friction.c_r=7]}\n"
     "sweep: {grid: {friction.c_r: [10, 100]}}\n", 9, "dashboard.compare_with[0]",
     "no sweep point has friction.c_r=7"),
    ("extends key typo", BASE + "extend: base.yaml\n", 9, "extend", "did you mean 'extends'?"),
]


def _write(tmp_path, text, name="study.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _check(message: str, path: Path, line: int, field: str, fragment: str):
    assert "\n" not in message, message
    assert message.startswith(f"{path}:{line}: {field}: "), message
    assert fragment in message, message


def test_enough_cases():
    assert len(CASES) >= 25


@pytest.mark.parametrize("text,line,field,fragment", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_malformed_study(tmp_path, text, line, field, fragment):
    path = _write(tmp_path, text)
    with pytest.raises(UserError) as info:
        load_study(path)
    _check(str(info.value), path, line, field, fragment)


ROBOT_CASES = [
    ("unknown frame", BASE + "constraints:\n  - {type: body_position, frame: left_sol, at: 0.0, "
     "position: initial}\n", 10, "constraints[0].frame", "unknown frame 'left_sol' for robot "
     "'mini_biped' (did you mean 'left_sole'?)"),
    ("unknown contact", edit("[right_foot]", "[right_fot]"), 5, "motion.contacts[0]",
     "did you mean 'right_foot'?"),
    ("unknown posture", edit("initial_posture: crouch", "initial_posture: crouhc"), 6,
     "motion.initial_posture", "unknown posture 'crouhc' for robot 'mini_biped' (did you mean 'crouch'?)"),
    ("unknown joint", BASE.replace("  initial_posture: crouch\n", "  initial_posture: crouch\n"
                                   "  fixed_joints: {left_kne: 0.1}\n"), 7,
     "motion.fixed_joints.left_kne", "did you mean 'left_knee'?"),
    ("no contact on floating base", edit("  contacts: [right_foot]\n", ""), 3, "motion.contacts",
     "expected at least one contact"),
    ("unknown frame from a sweep", BASE + "sweep:\n  grid:\n    motion.extra_masses:\n      - [{frame: hand, mass: 1.0}]\n"
     "      - [{frame: hnad, mass: 1.0}]\n", 13, "motion.extra_masses[0].frame",
     "(did you mean 'hand'?) (sweep point 2: motion.extra_masses=[{frame: 'hnad'"),
]


@pytest.mark.parametrize("text,line,field,fragment", [c[1:] for c in ROBOT_CASES],
                         ids=[c[0] for c in ROBOT_CASES])
def test_robot_names(tmp_path, text, line, field, fragment):
    path = _write(tmp_path, text)
    study = load_study(path)
    with pytest.raises(StudyError) as info:
        check_robot_names(study)
    _check(str(info.value), path, line, field, fragment)


def test_malformed_yaml_gives_file_and_line():
    path = DATA / "bad" / "malformed.yaml"
    with pytest.raises(UserError) as info:
        load_study(path)
    assert str(info.value).startswith(f"{path}:5: malformed YAML")


def test_duplicate_key_is_an_error(tmp_path):
    path = _write(tmp_path, BASE + "name: again\n")
    with pytest.raises(UserError, match=r"study.yaml:9: malformed YAML: duplicate key 'name'"):
        load_study(path)


def test_yaml_tags_are_refused(tmp_path):
    path = _write(tmp_path, BASE.replace("name: kick", "name: !!python/object/apply:os.system ['true']"))
    with pytest.raises(UserError, match=r"study.yaml:1: tag .!!python/object/apply:os.system. is not plain data"):
        load_study(path)


def test_error_in_extended_file_names_that_file():
    path = DATA / "bad" / "extends_bad.yaml"
    with pytest.raises(UserError) as info:
        load_study(path)
    _check(str(info.value), DATA / "bad" / "base_bad.yaml", 11, "solver.tol", "got -1.0 (expected a number > 0)")


def test_extends_cycle(tmp_path):
    with pytest.raises(UserError, match=r"cycle_b.yaml:2: extends: .*expected no cycle"):
        load_study(DATA / "bad" / "cycle_a.yaml")


def test_top_level_not_a_mapping(tmp_path):
    path = _write(tmp_path, "- a\n- b\n")
    with pytest.raises(UserError, match=r"study.yaml:1: got list at the top level \(expected a mapping"):
        load_study(path)


def test_empty_file(tmp_path):
    path = _write(tmp_path, "# nothing\n")
    with pytest.raises(UserError, match="empty study file"):
        load_study(path)


def test_errors_come_in_file_order(tmp_path):
    path = _write(tmp_path, BASE.replace("duration: 0.8", "duration: -1") + "post: {rate: 0}\n")
    with pytest.raises(StudyError) as info:
        load_study(path)
    assert [str(p).split(": ")[0] for p in info.value.problems] == [f"{path}:4", f"{path}:9"]
    assert str(info.value) == str(info.value.problems[0])


def test_field_error_from_the_optimizer_is_located(tmp_path):
    path = _write(tmp_path, BASE + "constraints:\n  - {type: half_plane, frame: hand, normal: [0, 0, 1], "
                  "point: [0, 0, 0]}\n")
    study = load_study(path)
    err = study.locate(FieldError(("constraints", 0, "normal"), "points into the ground"))
    assert str(err) == f"{path}:10: constraints[0].normal: points into the ground"
    err = study.locate(FieldError(("motion", "duration"), "too short for this motion"))
    assert str(err) == f"{path}:4: motion.duration: too short for this motion"


def test_field_error_of_a_swept_value_points_at_the_sweep(tmp_path):
    path = _write(tmp_path, BASE + "sweep:\n  grid:\n    motion.duration: [0.5, 0.9]\n")
    study = load_study(path)
    err = study.locate(FieldError(("motion", "duration"), "too short"), study.points[0])
    assert str(err).startswith(f"{path}:11: motion.duration: too short (sweep point 1: motion.duration=0.5)")


def test_paths_outside_the_study_tree_are_reported(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "base.yaml").write_text(BASE, encoding="utf-8")
    study_dir = tmp_path / "studies"
    study_dir.mkdir()
    path = _write(study_dir, "name: child\nextends: ../shared/base.yaml\n"
                  "dashboard: {compare_with: [../../elsewhere/run]}\n")
    study = load_study(path)
    fields = {e.field: e for e in study.external_paths}
    assert fields["extends"].resolved == (shared / "base.yaml").resolve()
    assert fields["extends"].where == f"{path}:2"
    assert fields["dashboard.compare_with[0]"].resolved == (tmp_path.parent / "elsewhere" / "run").resolve()
    # A robot under models/ is inside: not reported.
    assert "robot" not in fields


STUDIES = sorted((Path(__file__).resolve().parents[1] / "studies").glob("*.yaml"))


@pytest.mark.parametrize("path", STUDIES, ids=[p.name for p in STUDIES])
def test_every_study_of_the_repository_validates(path):
    study = load_study(path)
    robots = check_robot_names(study)
    pytest.importorskip("motionopt.problem.build")
    from motionopt.runs.commands import _build_points

    _build_points(study, robots)  # the optimizer's own checks (FieldError), no solve


def test_field_errors_of_the_optimizer_are_located_by_validate_build(tmp_path):
    pytest.importorskip("motionopt.problem.build")
    from motionopt.runs.commands import _build_points

    path = _write(tmp_path, BASE.replace("initial_posture: crouch",
                                         "initial_posture: {from: crouch, joints: {left_knee: 50.0}}"))
    study = load_study(path)
    robots = check_robot_names(study)  # names are fine: only the optimizer knows the limits
    with pytest.raises(StudyError) as info:
        _build_points(study, robots)
    message = str(info.value)
    assert message.startswith(f"{path}:6: motion.initial_posture") and "left_knee" in message


def test_postures_solved_by_the_study_are_known_names(tmp_path):
    from motionopt.study.schema import StudyConfig

    if "postures" not in StudyConfig.model_fields:
        pytest.skip("the schema has no study-level postures")
    text = BASE.replace("initial_posture: crouch", "initial_posture: ready") + (
        "postures:\n  ready:\n    from: crouch\n    targets:\n      - {frame: hnad, position: [0.1, 0, 0.4]}\n")
    path = _write(tmp_path, text)
    with pytest.raises(StudyError) as info:
        check_robot_names(load_study(path))
    _check(str(info.value), path, 13, "postures.ready.targets[0].frame", "did you mean 'hand'?")
    path.write_text(text.replace("hnad", "hand"))
    check_robot_names(load_study(path))  # 'ready' is a posture of the study, not of the robot
