"""Checks that need the robot: joint, frame, contact and posture names a study refers to.

Run by `motionopt validate` and before `motionopt run` solves anything, so a misspelt frame is one
located line at once instead of a failure in every point. Only names are checked here; the
optimizer raises `FieldError` for anything it finds when building (see `Study.locate`).
"""

from __future__ import annotations

from typing import Callable

from ..core.errors import UserError
from .diagnostics import StudyError, located_error, suggest
from .loader import Study


def _robot_checks(config, robot) -> list[tuple[tuple, str]]:
    """(data path, message) for every unknown name in one point config, in file order of sections."""
    check = _NameCheck(robot, dict(getattr(config, "postures", None) or {}))  # postures the study solves
    check.solved_postures()
    check.motion(config.motion)
    check.terms(config.criteria, config.constraints)
    if config.post.checks:
        from ..post.options import robot_option_problems

        check.out += [(("post", "checks") + tuple(sub), message)
                      for sub, message in robot_option_problems(dict(config.post.checks), robot)]
    return check.out


class _NameCheck:
    """The names one robot defines, and the problems found so far (`out`), one section at a time."""

    def __init__(self, robot, solved: dict):
        self.robot, self.solved, self.out = robot, solved, []
        self.joints = list(robot.joint_names)
        self.contacts = list(robot.contacts)
        self.postures = list(robot.postures) + [name for name in solved if name not in robot.postures]
        self.frames = [f.name for f in robot.model.frames]

    def joint(self, path, name):
        if name not in self.joints:
            self.out.append((path, f"unknown joint '{name}' for robot '{self.robot.name}'"
                             + suggest(name, self.joints, listing=False)))

    def frame(self, path, name):
        if not self.robot.model.existFrame(str(name)):
            self.out.append((path, f"unknown frame '{name}' for robot '{self.robot.name}'"
                             + suggest(name, self.frames, listing=False)))

    def contact(self, path, c):
        if c not in self.contacts:
            self.out.append((path, f"unknown contact '{c}' for robot '{self.robot.name}'" + suggest(c, self.contacts)))

    def solved_postures(self):
        """The study-level `postures:` (their base posture, contacts, target frames, fixed joints)."""
        robot = self.robot
        for pname, spec in self.solved.items():
            base = getattr(spec, "from_", None)
            if base is not None and base not in robot.postures:
                self.out.append((("postures", pname, "from"), f"unknown posture '{base}' for robot '{robot.name}'"
                                 + suggest(base, list(robot.postures))))
            for i, c in enumerate(getattr(spec, "contacts", None) or ()):
                self.contact(("postures", pname, "contacts", i), c)
            for i, target in enumerate(getattr(spec, "targets", None) or ()):
                self.frame(("postures", pname, "targets", i, "frame"), target.frame)
            for name in getattr(spec, "fixed_joints", None) or {}:
                self.joint(("postures", pname, "fixed_joints", name), name)

    def motion(self, m):
        """`motion:`: contacts, the initial and final postures, fixed joints, masses, the object."""
        robot, contacts, out = self.robot, self.contacts, self.out
        if robot.floating_base and not m.all_contacts:
            out.append((("motion", "contacts"), f"robot '{robot.name}' has a floating base: expected at least "
                        f"one contact fixed to the ground (one of: {', '.join(contacts) or 'none defined'})"))
        named = [(("motion", "contacts", i), c) for i, c in enumerate(m.contacts)]
        named += [(("motion", "phases", k, "contacts", i), c) for k, p in enumerate(m.phases or ())
                  for i, c in enumerate(p.contacts)]
        for path, c in named:
            if c not in contacts:
                extra = suggest(c, contacts) if contacts else " (this robot defines no contacts)"
                out.append((path, f"unknown contact '{c}' for robot '{robot.name}'{extra}"))
        for key in ("initial_posture", "final_posture"):
            self.posture_ref(key, getattr(m, key))
        for name in m.fixed_joints:
            self.joint(("motion", "fixed_joints", name), name)
        for i, mass in enumerate(m.extra_masses):
            self.frame(("motion", "extra_masses", i, "frame"), mass.frame)
        if m.object is not None:
            from ..core.errors import FieldError
            from ..problem.carried import check_object_hands

            try:  # names first (with the robot's frames to suggest), then what the hands can hold
                check_object_hands(robot, list(m.object.hands))
            except FieldError as exc:
                out.append((exc.path, exc.message))

    def posture_ref(self, key, value):
        """motion.initial_posture / final_posture: a posture name, or joints `from` a named one."""
        robot, postures = self.robot, self.postures
        if isinstance(value, str):
            if key == "final_posture" and value in ("initial", "free"):
                return
            if value not in postures:
                choices = postures + (["initial", "free"] if key == "final_posture" else [])
                extra = suggest(value, choices) if choices else " (this robot defines no postures; use {joints: {...}})"
                self.out.append((("motion", key), f"unknown posture '{value}' for robot '{robot.name}'{extra}"))
            return
        if value.from_ is not None and value.from_ not in postures:
            extra = suggest(value.from_, postures) if postures else " (this robot defines no postures)"
            self.out.append((("motion", key, "from"), f"unknown posture '{value.from_}' for robot "
                             f"'{robot.name}'{extra}"))
        for name in value.joints:
            self.joint(("motion", key, "joints", name), name)
        if value.base is not None and not robot.floating_base:
            self.out.append((("motion", key, "base"), f"robot '{robot.name}' has a fixed base "
                             "(expected no base pose)"))

    def terms(self, criteria, constraints):
        """The frames, joints and contacts criteria and constraints name."""
        for i, term in enumerate(criteria):
            if getattr(term, "frame", None) is not None:
                self.frame(("criteria", i, "frame"), term.frame)
        for i, term in enumerate(constraints):
            if getattr(term, "frame", None) is not None:
                self.frame(("constraints", i, "frame"), term.frame)
            if term.type == "half_plane" and term.relative_to != "world":
                self.frame(("constraints", i, "relative_to"), term.relative_to)
            if term.type == "joint_limits":
                for name in term.overrides:
                    self.joint(("constraints", i, "overrides", name), name)
            if term.type == "ground_clearance":
                for j, c in enumerate(term.contacts or ()):
                    self.contact(("constraints", i, "contacts", j), c)


def check_robot_names(study: Study, load: Callable | None = None) -> dict:
    """Check every point against its robot; StudyError (first problem in file order) if any.

    Returns {robot value: RobotModel} of the robots loaded, for callers that need them.
    """
    if load is None:
        from ..model import load_robot as load
    robots: dict = {}
    problems: list[tuple] = []
    seen = set()
    for point in study.points:
        key = point.config.robot
        if key not in robots:
            robots[key] = load(key)
        for path, message in _robot_checks(point.config, robots[key]):
            err = located_error(point.sources, path, message)
            text = str(err)
            if text in seen:
                continue
            seen.add(text)
            if point.overrides and _from_sweep(point, path):
                err = UserError(f"{text} (sweep point {point.index + 1}: {point.label})")
            problems.append((point.sources.line(path), len(problems), err))
    if problems:
        problems.sort(key=lambda p: (p[0], p[1]))
        raise StudyError([p[2] for p in problems])
    return robots


def check_linear_solvers(study: Study, available: Callable | None = None) -> None:
    """A linear solver other than the built-in ones (an HSL solver, Pardiso) must load in this
    IPOPT: probed once per name, so `validate` says so instead of every point failing."""
    from ..optimize.ipopt_options import BUILT_IN_SOLVERS

    probed: dict = {}
    for point in study.points:
        solver = point.config.solver
        for path, name in ((("solver", "linear_solver"), solver.linear_solver),
                           (("solver", "options", "linear_solver"), solver.options.get("linear_solver"))):
            if name is None or name in BUILT_IN_SOLVERS:
                continue
            if name not in probed:
                if available is None:
                    from ..optimize.solve import linear_solver_available as available
                probed[name] = available(name)
            if not probed[name]:
                raise located_error(point.sources, path, f"linear solver '{name}' is not available: "
                                    "IPOPT cannot load it (HSL / Pardiso library not installed; "
                                    f"expected one of: {', '.join(BUILT_IN_SOLVERS)})")


def _from_sweep(point, path) -> bool:
    doc, src = point.sources.origin(tuple(path))
    return bool(src) and src[0] == "sweep"
