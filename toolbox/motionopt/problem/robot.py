"""The study's robot: loaded from `robot:` with its `motion.extra_masses`, and the robot a finished
point was solved with (`saved_robot`), without building the problem."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import FieldError
from ..model import load_robot
from ..model.robot import RobotModel


def saved_robot(config: dict, object_meta: dict | None, *, base_dir: Path | None = None) -> RobotModel:
    """The robot `build_problem` made for a finished point, from its config.yaml and its
    reference's carried object (`reference.meta["object"]`, placements included): what the stages
    after the optimizer need, without solving postures or building the problem."""
    from ..core.errors import UserError
    from ..physics.numeric import with_object_meta

    robot = _robot_with_masses(config, base_dir)
    if not (config.get("motion") or {}).get("object"):
        return robot
    if not object_meta:
        raise UserError("the study carries an object but the point's reference.npz does not describe "
                        "it (no meta.object): run the point again", field="motion.object")
    return with_object_meta(robot, object_meta)


def _robot_with_masses(config: dict, base_dir: Path | None, robot: RobotModel | None = None) -> RobotModel:
    """The study's robot (loaded unless given) with its motion.extra_masses merged in."""
    from ..physics.numeric import with_extra_masses

    if robot is None:
        robot = load_robot(_robot_path(config["robot"], base_dir))
    masses = []
    for k, m in enumerate((config.get("motion") or {}).get("extra_masses") or []):
        if not robot.model.existFrame(m["frame"]):
            raise FieldError(("motion", "extra_masses", k, "frame"), f"unknown frame '{m['frame']}'")
        masses.append((m["frame"], float(m["mass"]), np.asarray(m.get("offset") or [0, 0, 0], float)))
    return with_extra_masses(robot, masses)


def _robot_path(robot: str, base_dir: Path | None):
    from ..model import resolve_robot_dir

    return resolve_robot_dir(robot, base=base_dir)
