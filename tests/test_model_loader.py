"""Loader validation: every malformed robot.yaml gives one UserError naming the file and the field.

Each case copies mini_biped (URDF and robot.yaml) into tmp_path and edits one line of the YAML.
"""

import shutil
from pathlib import Path

import pytest

from motionopt.core.errors import UserError
from motionopt.model import load_robot

MODELS = Path(__file__).resolve().parents[1] / "models"
BASE = (MODELS / "mini_biped" / "robot.yaml").read_text()


def write_robot(tmp_path, old=None, new=None, text=None):
    folder = tmp_path / "robot"
    folder.mkdir()
    shutil.copy(MODELS / "mini_biped" / "mini_biped.urdf", folder)
    if text is None:
        text = BASE
        if old is not None:
            assert old in text, old
            text = text.replace(old, new, 1)
    (folder / "robot.yaml").write_text(text)
    return folder


def load_error(folder) -> str:
    with pytest.raises(UserError) as exc:
        load_robot(folder)
    message = str(exc.value)
    assert str(folder / "robot.yaml") in message  # the file is named
    assert "\n" not in message
    return message


def line_of(text, needle):
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


def test_copy_of_mini_biped_loads(tmp_path):
    robot = load_robot(write_robot(tmp_path))
    reference = load_robot(MODELS / "mini_biped")
    assert robot.joint_names == reference.joint_names and robot.nv == 6 + robot.n_joints


def test_unknown_joint_in_joints(tmp_path):
    folder = write_robot(tmp_path, "  torso_tilt:        {type: torso}",
                         "  torso_tilt:        {type: torso}\n  torso_tlit:        {type: torso}")
    msg = load_error(folder)
    assert "joints.torso_tlit" in msg and "not an actuated joint" in msg
    assert "did you mean 'torso_tilt'" in msg


def test_locked_joint_listed_in_joints(tmp_path):
    folder = write_robot(tmp_path, "  torso_tilt:        {type: torso}",
                         "  torso_tilt:        {type: torso}\n  gripper:           {type: arm}")
    msg = load_error(folder)
    assert "joints.gripper" in msg and "is locked" in msg


def test_unknown_frame_in_contacts(tmp_path):
    folder = write_robot(tmp_path, "    frame: left_sole", "    frame: left_sol")
    msg = load_error(folder)
    assert "contacts.left_foot.frame" in msg and "unknown frame 'left_sol'" in msg
    assert "did you mean 'left_sole'" in msg


def test_missing_parameter(tmp_path):
    folder = write_robot(tmp_path, "  leg:   {K_em: 6.0, R: 0.4, u_d: 2.0, u_v: 0.5}",
                         "  leg:   {R: 0.4, u_d: 2.0, u_v: 0.5}")
    msg = load_error(folder)
    assert "joints.left_hip_roll" in msg and "missing parameter 'K_em'" in msg


def test_negative_resistance(tmp_path):
    folder = write_robot(tmp_path, "R: 0.4,", "R: -0.4,")
    msg = load_error(folder)
    assert "actuator_types.leg.R" in msg and "must be >= 0" in msg


@pytest.mark.parametrize("field,value", [("K_em", "0.0"), ("K_em", "-3"), ("u_max", "0"),
                                         ("qd_max", "-1.0")])
def test_non_positive_limits(tmp_path, field, value):
    folder = write_robot(tmp_path, "  shoulder_pitch:    {type: arm}",
                         f"  shoulder_pitch:    {{type: arm, {field}: {value}}}")
    msg = load_error(folder)
    assert f"joints.shoulder_pitch.{field}" in msg and "must be > 0" in msg


def test_unknown_key_with_did_you_mean(tmp_path):
    folder = write_robot(tmp_path, "contacts:", "contacs:")
    msg = load_error(folder)
    assert "contacs" in msg and "did you mean 'contacts'" in msg
    assert f"robot.yaml:{line_of(BASE, 'contacts:')}" in msg


def test_unknown_key_in_joint_entry(tmp_path):
    folder = write_robot(tmp_path, "  torso_tilt:        {type: torso}", "  torso_tilt:        {typ: torso}")
    msg = load_error(folder)
    assert "joints.torso_tilt.typ" in msg and "did you mean 'type'" in msg


def test_malformed_yaml_names_its_line(tmp_path):
    text = BASE.replace("  leg:   {K_em: 6.0,", "  leg:   {K_em: 6.0,, [", 1)
    folder = write_robot(tmp_path, text=text)
    msg = load_error(folder)
    assert "malformed YAML" in msg
    line = line_of(text, "leg:   {K_em")
    assert f"robot.yaml:{line}" in msg or f"robot.yaml:{line + 1}" in msg


def test_locked_joint_outside_limits(tmp_path):
    folder = write_robot(tmp_path, "  gripper: 0.1", "  gripper: 0.9")
    msg = load_error(folder)
    assert "locked_joints.gripper" in msg and "outside the joint limits" in msg
    assert f"robot.yaml:{line_of(BASE, '  gripper: 0.1')}" in msg


def test_unknown_actuator_type(tmp_path):
    folder = write_robot(tmp_path, "  torso_tilt:        {type: torso}", "  torso_tilt:        {type: tors}")
    msg = load_error(folder)
    assert "joints.torso_tilt.type" in msg and "unknown actuator type 'tors'" in msg
    assert "did you mean 'torso'" in msg


def test_talos_has_30_actuated_joints_and_locked_grippers(talos):
    assert talos.n_joints == 30
    assert talos.nv == 36 and talos.nq == 37
    assert talos.floating_base
    assert set(talos.locked_joints) == {"gripper_left_joint", "gripper_right_joint"}
    for name in talos.locked_joints:
        assert not talos.model.existJointName(name)
        assert name not in talos.joint_names


SHIN_PAIR_SRDF = """<?xml version="1.0"?>
<robot name="mini_biped">
  <disable_collisions link1="left_shin" link2="right_shin" reason="Never"/>
</robot>
"""


def _plant_excludes(robot) -> set:
    from motionopt.simulate.options import PlantOptions
    from motionopt.simulate.spec import build_spec

    spec = build_spec(robot, PlantOptions(collision="meshes"))[0]
    return {frozenset((e.bodyname1, e.bodyname2)) for e in spec.excludes}


def test_robot_yaml_is_read_once(tmp_path):
    """The SRDF path and `controller:` ride on the RobotModel, through copies and pickles: the
    plant, the PD gains and the stabilizer gains are built with robot.yaml gone."""
    import dataclasses
    import pickle

    from motionopt.simulate.controller import controller_gains
    from motionopt.simulate.stabilizer import stabilizer_gains

    folder = write_robot(tmp_path, "base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}")
    (folder / "bot.srdf").write_text(SHIN_PAIR_SRDF)
    robot = load_robot(folder)
    (folder / "robot.yaml").rename(folder / "robot.yaml.away")
    assert robot.srdf == (folder / "bot.srdf").resolve()
    assert robot.controller["leg"] == {"kp": 500.0, "kd": 25.0}
    with pytest.raises(TypeError):
        robot.controller["leg"] = {}
    for copy in (robot, pickle.loads(pickle.dumps(robot)), dataclasses.replace(robot, name="copy")):
        assert copy.srdf == robot.srdf and copy.controller == robot.controller
        assert controller_gains(copy)[1]["left_knee"] == "robot.yaml:leg"
        assert stabilizer_gains(copy).k_com == 2.0
        assert frozenset(("left_shin", "right_shin")) in _plant_excludes(copy)


def test_controller_errors_name_the_line_after_loading(tmp_path):
    """The loader only checks that `controller:` is a mapping; a bad gain is found when the
    simulation asks for it, and still named by robot.yaml's line."""
    from motionopt.simulate.controller import controller_gains

    folder = write_robot(tmp_path, "leg:   {kp: 500.0", "leg:   {kq: 500.0")
    robot = load_robot(folder)
    (folder / "robot.yaml").rename(folder / "robot.yaml.away")
    with pytest.raises(UserError) as exc:
        controller_gains(robot)
    line = line_of(BASE, "  leg:   {kp: 500.0")
    assert f"robot.yaml:{line}: controller.leg.kq: unknown key 'kq'" in str(exc.value)
    text = BASE[:BASE.index("controller:")] + "controller: [1]\n"  # the section is the file's last
    (tmp_path / "list").mkdir()
    message = load_error(write_robot(tmp_path / "list", text=text))
    assert "controller: must be a mapping" in message


def test_srdf_missing_is_a_load_error_and_absent_is_none(tmp_path):
    """The loader's resolution is the one kept (the collision model's): an SRDF robot.yaml names
    but that is missing is a one-line error naming the field at load time (the plant used to
    fail later with a FileNotFoundError), and no `srdf` entry means no SRDF and no excluded pair."""
    folder = write_robot(tmp_path, "base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}")
    message = load_error(folder)
    assert "srdf.file: file 'bot.srdf' not found next to robot.yaml" in message
    (tmp_path / "plain").mkdir()
    robot = load_robot(write_robot(tmp_path / "plain"))
    assert robot.srdf is None
    assert frozenset(("left_shin", "right_shin")) not in _plant_excludes(robot)
