"""Post-processing of an optimized motion: checks against the robot's limits, retiming, transitions.

The stage receives a `Reference` sampled at the controller rate, the `RobotModel` and the contact
setup (reference.meta: "support", "others", "friction", "c_r"); never the optimizer object.
toppra, ruckig and Pinocchio are imported by the functions that use them.

Public API (docs/post.md):

- `check_limits(reference, robot)`: dense, Pinocchio-free check of joint, speed, torque, voltage and
  contact limits;
- `check_path_toppra(reference, robot, inv_dyn=None, ...)`: optimized timing against toppra's
  feasible/controllable sets, time-optimal duration of the same path;
- `retime(reference, robot, factor=None, duration=None, ...)`: the same path at another speed,
  recomputed with Pinocchio;
- `transition(robot, from_state, to_state, limits)`, `check_jerk(reference, limits)`: ruckig
  transitions and the jerk check;
- `post_process(reference, robot, options)` -> post.json content; `write_post_report(path, report)`;
  `format_post_summary(report)`: verdicts, failures and advisory (derived) limits as text
  (`python -m motionopt.post post.json`).
"""

from ..core.jsonsafe import json_safe
from .limits import check_limits
from .options import PostOptions
from .report import post_process, write_post_report
from .retime import retime
from .ruckig_checks import KinematicLimits, check_jerk, transition
from .summary_text import format_post_summary
from .toppra_checks import check_path_toppra

__all__ = ["KinematicLimits", "PostOptions", "check_jerk", "check_limits", "check_path_toppra",
           "format_post_summary", "json_safe", "post_process", "retime", "transition", "write_post_report"]
