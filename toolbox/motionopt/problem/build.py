"""From a resolved study (plain dict) and its robot to a `MotionProblem`: setup, layout, terms.

Names in the study (joints, frames, contacts, postures) are checked here against the robot and
reported as FieldError with the field's path, which the study layer turns into file:line messages.
The parts have modules of their own: the study's robot (`robot.py`), contacts and end postures
(`postures.py`), a carried object (`carried.py`), closed-form closures (`closures.py`), what the
term builders may ask (`context.py`) and the terms (`terms/`).
"""

from __future__ import annotations

from dataclasses import dataclass
from difflib import get_close_matches
from pathlib import Path

import numpy as np

from ..core.errors import FieldError
from ..model.robot import RobotModel
from ..motion.spline import BSpline
from .carried import _carried_object, _check_final_grasp
from .closures import _closed_arms, _closed_legs
from .context import _Context
from .layout import Layout, build_layout
from .options import DISCRETIZATION, FRICTION, MOTION, option, term_option
from .phases import contact_phases, phase_placements, time_bounds, wrench_zero
from .postures import (_check_end_postures, _final_posture, _initial_posture, _joint_lookup, _level,
                       _motion_contacts)
from .robot import _robot_with_masses, saved_robot  # noqa: F401 (saved_robot: named here by its callers)
from .setup import MotionSetup
from .terms import CONSTRAINTS, CRITERIA, Terms, closure_blocks


@dataclass(frozen=True)
class MotionProblem:
    """Everything symbolic transcription needs, as values."""

    config: dict
    setup: MotionSetup
    spline: BSpline
    wrench_spline: BSpline | None
    layout: Layout
    terms: Terms
    initial_q: np.ndarray     # full configuration of the initial posture (world frame)
    final_q: np.ndarray       # full configuration of the final posture (guess when free)
    duration: float
    free_time: bool
    duration_bounds: tuple[float, float]
    joint_bounds: tuple[np.ndarray, np.ndarray]
    object: dict | None = None  # the carried rigid object (reference.meta["object"])

    @property
    def robot(self) -> RobotModel:
        return self.setup.robot


def build_problem(config: dict, *, base_dir: Path | None = None,
                  robot: RobotModel | None = None) -> MotionProblem:
    """Resolve robot, contacts, postures, layout and terms of a study point."""
    motion = config["motion"]
    disc = config["discretization"]
    robot = _robot_with_masses(config, base_dir, robot)

    contacts = _motion_contacts(robot, motion)
    joint_of = _joint_lookup(robot)
    q_init, placements = _initial_posture(robot, motion, contacts, joint_of)
    phases = contact_phases(motion)  # None: one set of supports (motion.contacts)
    placements = phase_placements(robot, phases, placements, _level)
    final_spec = option(motion, MOTION, "final_posture")
    q_final = _final_posture(robot, final_spec, contacts, placements, q_init, joint_of)
    fixed = _fixed_joints(robot, motion, q_init, joint_of)
    setup, object_meta = _motion_setup(config, robot, contacts, placements, fixed, q_init, q_final,
                                       final_spec, phases)
    robot = setup.robot  # the robot carrying the study's object, if any

    spline = BSpline(int(option(disc, DISCRETIZATION, "degree")), int(disc["coefficients"]))
    wrench_spline = BSpline(spline.degree, spline.n) if setup.wrench_names else None
    layout = _motion_layout(motion, setup, spline, wrench_spline, q_init, q_final, final_spec, fixed)

    ctx = _Context(robot, setup, bool(option(disc, DISCRETIZATION, "convex_hull_limits")), q_init, q_final, config)
    terms = _terms(config, ctx)
    lo, hi = ctx.joint_bounds
    _check_end_postures(robot, q_init, q_final, final_spec, lo, hi)
    bounds = tuple(float(b) for b in time_bounds(motion) or (0.1, 10.0))  # null: fixed time
    return MotionProblem(config=config, setup=setup, spline=spline, wrench_spline=wrench_spline,
                         layout=layout, terms=terms, initial_q=q_init, final_q=q_final,
                         duration=float(motion["duration"]), free_time=layout.free_time,
                         duration_bounds=bounds, joint_bounds=(lo, hi), object=object_meta)


def _fixed_joints(robot: RobotModel, motion: dict, q_init, joint_of) -> dict:
    """motion.fixed_joints: joint index -> value (`initial`: the initial posture's)."""
    fixed = {}
    for name, value in (motion.get("fixed_joints") or {}).items():
        j = joint_of(name, ("motion", "fixed_joints", name))
        fixed[j] = float(q_init[robot.q_index[j]] if value == "initial" else value)
    return fixed


def _motion_setup(config: dict, robot: RobotModel, contacts: list, placements: dict, fixed: dict,
                  q_init, q_final, final_spec, phases=None) -> tuple:
    """(MotionSetup, the carried object's description or None): the closing legs (never those of
    phased contacts: their joints stay splines), the robot carrying the study's object, the
    closing arms, friction and the wrench scale."""
    motion = config["motion"]
    extra = tuple(contacts[1:] if robot.floating_base else contacts)
    closable = tuple(c for c in extra if phases is None or c not in phases.phased)
    closed_legs = _closed_legs(robot, contacts[0] if contacts else None, closable,
                               option(motion, MOTION, "closure"), fixed)
    object_meta = None
    if motion.get("object"):
        robot, object_meta = _carried_object(robot, motion["object"], q_init)
    closed_arms = _closed_arms(robot, contacts[0] if contacts else None, fixed, closed_legs, q_init)
    if closed_arms and final_spec not in ("initial", "free"):
        _check_final_grasp(robot, q_final)
    friction = config.get("friction")
    setup = MotionSetup(robot=robot, support=contacts[0] if (contacts and robot.floating_base) else None,
                        extra_contacts=extra, closed_legs=closed_legs, closed_arms=closed_arms,
                        support_placement=placements.get(contacts[0]) if contacts else None,
                        contact_placements=placements, friction=bool(option(friction, FRICTION, "enabled")),
                        c_r=float(option(friction, FRICTION, "c_r")),
                        wrench_scale=float(robot.total_mass * 9.81), phases=phases)
    return setup, object_meta


def _motion_layout(motion: dict, setup: MotionSetup, spline: BSpline, wrench_spline, q_init, q_final,
                   final_spec, fixed: dict) -> Layout:
    """The decision layout: end postures fixed, tied or free, rest orders, fixed and driven joints,
    wrench coefficients, free time."""
    robot = setup.robot
    free_initial = bool(option(motion, MOTION, "free_initial"))
    return build_layout(
        spline.n, spline.degree, robot.joint_names,
        initial=None if free_initial else q_init[robot.q_index],
        final=("initial" if final_spec == "initial" else None if final_spec == "free"
               else q_final[robot.q_index]),
        rest_start=bool(option(motion, MOTION, "rest_start")),
        rest_end=bool(option(motion, MOTION, "rest_end")),
        fixed=fixed, wrench_contacts=setup.wrench_names,
        n_wrench_coef=wrench_spline.n if wrench_spline else 0,
        free_time=bool(option(motion, MOTION, "free_time")),
        rest_order=int(option(motion, MOTION, "rest_order")),
        wrench_scale=setup.wrench_scale,
        driven={d: float(q_init[robot.q_index[d]]) for d in setup.driven_dofs},
        wrench_zero=wrench_zero(setup, spline.degree, wrench_spline.n if wrench_spline else 0),
    )


def _terms(config: dict, ctx) -> Terms:
    """The criteria and enabled constraints of the study, then the closure blocks; at least one
    criterion."""
    terms = Terms()
    for k, spec in enumerate(config.get("criteria") or []):
        kind = spec.get("type")
        if kind not in CRITERIA:
            raise FieldError(("criteria", k, "type"), _unknown(kind, CRITERIA, "criterion"))
        CRITERIA[kind](spec, ctx, ("criteria", k), terms)
    for k, spec in enumerate(config.get("constraints") or []):
        kind = spec.get("type")
        if kind not in CONSTRAINTS:
            raise FieldError(("constraints", k, "type"), _unknown(kind, CONSTRAINTS, "constraint"))
        if not term_option(spec, "enabled"):
            continue
        CONSTRAINTS[kind](spec, ctx, ("constraints", k), terms)
    closure_blocks(ctx, terms)
    if not (terms.integrands or terms.endpoints or terms.time_costs):
        raise FieldError(("criteria",), "no criterion: give at least one (e.g. {type: energy})")
    return terms


def _unknown(kind, registry, what) -> str:
    hint = get_close_matches(str(kind), list(registry), n=1)
    extra = f" (did you mean '{hint[0]}'?)" if hint else f"; known: {', '.join(sorted(registry))}"
    return f"unknown {what} type '{kind}'{extra}"
