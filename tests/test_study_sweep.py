"""Sweep expansion (grid, zip, both), swept paths, overrides and the nearest-neighbour warm start."""

from pathlib import Path

import pytest

from motionopt.study.loader import load_study
from motionopt.study.schema import StudyConfig
from motionopt.study.sweep import coordinates, nearest, parse_key, resolve_key

DATA = Path(__file__).parent / "data" / "studies"
BASE = """\
name: sw
robot: mini_biped
motion: {duration: 0.8, contacts: [right_foot], initial_posture: crouch}
criteria:
  - {type: energy}
  - {type: regularization, name: smooth, weight: 0.001}
constraints:
  - {type: joint_limits}
"""


def _study(tmp_path, sweep: str):
    path = tmp_path / "s.yaml"
    path.write_text(BASE + sweep, encoding="utf-8")
    return load_study(path)


def test_no_sweep_is_one_point(tmp_path):
    study = _study(tmp_path, "")
    assert len(study.points) == 1 and dict(study.points[0].overrides) == {} and study.swept == ()


def test_grid_is_a_cartesian_product_in_file_order(tmp_path):
    study = _study(tmp_path, "sweep:\n  grid: {friction.enabled: [true, false], friction.c_r: [10, 100, 1000]}\n")
    got = [(p.config.friction.enabled, p.config.friction.c_r) for p in study.points]
    assert got == [(True, 10), (True, 100), (True, 1000), (False, 10), (False, 100), (False, 1000)]
    assert study.swept == ("friction.enabled", "friction.c_r")
    assert len({p.hash for p in study.points}) == 6
    assert [p.index for p in study.points] == list(range(6))


def test_zip_advances_together(tmp_path):
    study = _study(tmp_path, "sweep:\n  zip:\n    discretization.coefficients: [7, 9, 11]\n"
                             "    discretization.constraint_points: [11, 13, 15]\n")
    got = [(p.config.discretization.coefficients, p.config.discretization.constraint_points)
           for p in study.points]
    assert got == [(7, 11), (9, 13), (11, 15)]


def test_grid_and_zip_combine_as_a_product(tmp_path):
    study = _study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100]}\n"
                             "  zip: {discretization.coefficients: [7, 9], discretization.constraint_points: [11, 13]}\n")
    got = [(p.config.friction.c_r, p.config.discretization.coefficients,
            p.config.discretization.constraint_points) for p in study.points]
    assert got == [(10, 7, 11), (10, 9, 13), (100, 7, 11), (100, 9, 13)]
    assert study.points[3].label == ("friction.c_r=100, discretization.coefficients=9, "
                                     "discretization.constraint_points=13")


def test_the_full_fixture_expands_to_twelve_points():
    study = load_study(DATA / "full.yaml")
    assert len(study.points) == 2 * 3 * 2
    assert all(p.config.sweep is None for p in study.points)
    assert study.config.sweep is not None


def test_named_and_indexed_list_items(tmp_path):
    study = _study(tmp_path, "sweep:\n  grid:\n    criteria.smooth.weight: [0.1, 0.2]\n"
                             "    criteria[0].weight: [1.0, 3.0]\n    constraints.joint_limits.margin: [0.0, 0.05]\n")
    last = study.points[-1].config
    assert last.criteria[1].weight == 0.2 and last.criteria[0].weight == 3.0
    assert last.constraints[0].margin == 0.05
    assert len(study.points) == 8


def test_whole_subtrees_and_new_keys_can_be_swept(tmp_path):
    study = _study(tmp_path, "sweep:\n  grid:\n    motion.final_posture: [initial, free, {joints: {left_knee: 0.5}}]\n"
                             "    solver.options.mu_init: [0.1, 0.01]\n")
    assert study.points[4].config.motion.final_posture.joints == {"left_knee": 0.5}
    assert study.points[5].config.solver.options == {"mu_init": 0.01}


def test_overrides_do_not_leak_between_points(tmp_path):
    study = _study(tmp_path, "sweep:\n  grid: {friction.continuation: [[1.0], [1.0, 5.0]]}\n")
    assert [p.config.friction.continuation for p in study.points] == [(1.0,), (1.0, 5.0)]
    assert study.config.friction.continuation == ()


@pytest.mark.parametrize("key,path", [
    ("friction.c_r", ("friction", "c_r")),
    ("criteria[1].weight", ("criteria", 1, "weight")),
    ("criteria.smooth.weight", ("criteria", 1, "weight")),
    ("criteria.energy", ("criteria", 0)),
    ("motion.initial_posture.joints.left_knee", ("motion", "initial_posture", "joints", "left_knee")),
    ("solver.options.anything", ("solver", "options", "anything")),
    ("motion.duration_bounds[1]", ("motion", "duration_bounds", 1)),
])
def test_resolve_key(key, path):
    import yaml

    raw = yaml.safe_load(BASE)
    raw["motion"]["initial_posture"] = {"joints": {}}
    assert resolve_key(key, raw, StudyConfig) == path


@pytest.mark.parametrize("key,fragment", [
    ("frcition.c_r", "the study has no field 'frcition' (did you mean 'friction'?)"),
    ("motion.duration.x", "'motion.duration' is a number: it has no field 'x'"),
    ("criteria[5].weight", "index [5] is out of range: 'criteria' has 2 items"),
    ("constraints.speed_limits.scale", "no constraints named 'speed_limits'"),
    ("sweep.grid", "'sweep' cannot be swept"),
    ("a..b", "cannot parse path"),
])
def test_resolve_key_errors(key, fragment):
    import yaml

    with pytest.raises(ValueError, match=None) as info:
        resolve_key(key, yaml.safe_load(BASE), StudyConfig)
    assert fragment in str(info.value)


def test_parse_key():
    assert parse_key("a.b[2][3].c") == ("a", "b", 2, 3, "c")


def test_nearest_uses_normalised_swept_parameters():
    overrides = [{"c_r": c, "friction": f} for f in (True, False) for c in (10, 100, 1000)]
    coords = coordinates(overrides)
    assert coords[0] == [0.0, "true"] and coords[2] == [1.0, "true"]
    # From (c_r=1000, off): (1000, on) is at distance 1 (a different category), (100, off) at
    # (1000 - 100) / 990 = 0.91 in normalised c_r -> (100, off) is nearer.
    assert nearest(5, [0, 2, 4], coords) == 4
    assert nearest(5, [0, 2], coords) == 2
    assert nearest(0, [], coords) is None
    # Ties go to the earliest point in sweep order.
    assert nearest(1, [0, 2], coordinates([{"x": 0}, {"x": 1}, {"x": 2}])) == 0
