"""From a resolved study (plain dict) and its robot to a `MotionProblem`: setup, layout, terms.

Names in the study (joints, frames, contacts, postures) are checked here against the robot and
reported as FieldError with the field's path, which the study layer turns into file:line messages.
"""

from __future__ import annotations

from dataclasses import dataclass
from difflib import get_close_matches
from pathlib import Path

import numpy as np

from ..core.errors import FieldError, did_you_mean
from ..model import load_robot
from ..model.robot import RobotModel
from ..motion.spline import BSpline
from .layout import Layout, build_layout
from .setup import MotionSetup, world_placements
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


class _Context:
    """What term builders may ask: names -> ids with FieldErrors, reference placements."""

    def __init__(self, robot, setup, convex_hull, initial_q, final_q, config=None):
        self.config = config or {}
        self.robot = robot
        self.setup = setup
        self.convex_hull = convex_hull
        self.initial_q = initial_q
        self.final_q = final_q
        self.joint_bounds = (robot.lower.copy(), robot.upper.copy())
        self._data = robot.model.createData()
        self.linearization = None  # geometry.constraint.Linearization: the trajectory to linearize about
        self.forced_pairs = ()     # collision pairs the dense check found too close (always active)

    def frame(self, name, path) -> int:
        if not isinstance(name, str) or not self.robot.model.existFrame(name):
            names = [f.name for f in self.robot.model.frames]
            extra = did_you_mean(str(name), names)
            raise FieldError(path, f"unknown frame '{name}' for robot '{self.robot.name}'{extra}")
        return int(self.robot.model.getFrameId(name))

    def joint(self, name, path) -> int:
        if name not in self.robot.joint_names:
            extra = did_you_mean(str(name), self.robot.joint_names)
            raise FieldError(path, f"unknown joint '{name}' for robot '{self.robot.name}'{extra}")
        return self.robot.joint_names.index(name)

    def posture_joints(self, name, path) -> np.ndarray:
        """Joint values of a named robot posture (or the initial one when name is None)."""
        if name is None:
            return self.initial_q[self.robot.q_index]
        if name not in self.robot.postures:
            known = ", ".join(self.robot.postures) or "none"
            raise FieldError(path, f"robot '{self.robot.name}' has no posture '{name}' (known: {known})")
        return self.robot.postures[name][self.robot.q_index]

    def reference_frame_placement(self, fid: int, which: str):
        import pinocchio as pin

        q = self.initial_q if which == "initial" else self.final_q
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        return self._data.oMf[fid].copy()


def _posture(robot: RobotModel, spec, path, ctx_joint) -> np.ndarray:
    """Full configuration from a posture name or {joints: {...}, base: [...]}, on the neutral base."""
    import pinocchio as pin

    if isinstance(spec, str):
        if spec not in robot.postures:
            known = ", ".join(robot.postures) or "none"
            raise FieldError(path, f"robot '{robot.name}' has no posture '{spec}' (known: {known})")
        return robot.postures[spec].copy()
    if not isinstance(spec, dict):
        raise FieldError(path, "expected a posture name or {joints: {name: value}}")
    base = spec.get("from")
    q = robot.postures[base].copy() if base in robot.postures else pin.neutral(robot.model)
    for name, value in (spec.get("joints") or {}).items():
        q[robot.q_index[ctx_joint(name, path + ("joints", name))]] = float(value)
    pose = spec.get("base") or {}
    if robot.floating_base and pose:
        if pose.get("position") is not None:
            q[:3] = np.asarray(pose["position"], float)
        if pose.get("orientation") is not None:
            R = pin.rpy.rpyToMatrix(*[float(a) for a in pose["orientation"]])
            q[3:7] = pin.Quaternion(R).coeffs()
    return q


def base_from_support(robot: RobotModel, q: np.ndarray, fid: int, oMf) -> np.ndarray:
    """q with the free-flyer placed so that frame `fid` is at oMf: oMb = oMf * bMf(q)^-1."""
    import pinocchio as pin

    q = q.copy()
    q[:7] = pin.SE3ToXYZQUAT(pin.SE3.Identity())
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    q[:7] = pin.SE3ToXYZQUAT(oMf * data.oMf[fid].inverse())
    return q


def _level(placement, z_surf: float):
    """The placement flat on the ground z = 0 (sole surface), keeping its x, y and heading."""
    import pinocchio as pin

    yaw = float(np.arctan2(placement.rotation[1, 0], placement.rotation[0, 0]))
    p = placement.translation.copy()
    p[2] = z_surf
    return pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), p)


def _motion_contacts(robot: RobotModel, motion: dict) -> list:
    """motion.contacts, each a contact of the robot, listed once; at least one for a floating base."""
    contacts = list(motion.get("contacts") or [])
    for k, c in enumerate(contacts):
        if c not in robot.contacts:
            extra = did_you_mean(str(c), list(robot.contacts))
            raise FieldError(("motion", "contacts", k), f"robot '{robot.name}' has no contact '{c}'{extra}")
    if robot.floating_base and not contacts:
        raise FieldError(("motion", "contacts"), "a floating-base robot needs at least one contact")
    if len(set(contacts)) != len(contacts):
        raise FieldError(("motion", "contacts"), "a contact is listed twice")
    return contacts


def _joint_lookup(robot: RobotModel):
    """joint_of(name, path) -> the joint's index, or a FieldError at `path` naming the closest."""

    def joint_of(name, path):
        if name not in robot.joint_names:
            extra = did_you_mean(str(name), robot.joint_names)
            raise FieldError(path, f"unknown joint '{name}' for robot '{robot.name}'{extra}")
        return robot.joint_names.index(name)

    return joint_of


def _initial_posture(robot: RobotModel, motion: dict, contacts: list, joint_of):
    """(q_init, contact placements): the initial posture, a floating base placed so the support
    sole lies flat on the ground z = 0 where the posture puts it (that defines the world)."""
    import pinocchio as pin

    init_spec = motion.get("initial_posture") or (next(iter(robot.postures)) if robot.postures else
                                                  {"joints": {}})
    q_init = _posture(robot, init_spec, ("motion", "initial_posture"), joint_of)
    if robot.floating_base:
        # the world: the support sole flat on the ground z = 0 where the initial posture puts it
        support = robot.contacts[contacts[0]]
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q_init)
        oMs = _level(data.oMf[support.frame_id], support.sole.z_surf)
        q_init = base_from_support(robot, q_init, support.frame_id, oMs)
    return q_init, world_placements(robot, q_init, tuple(contacts))


def _final_posture(robot: RobotModel, final_spec, contacts: list, placements: dict, q_init, joint_of):
    """q_final: the initial posture for 'initial' and 'free' (a guess), else the named or given
    posture with a floating base on the support where it stands."""
    if final_spec == "initial":
        return q_init.copy()
    if final_spec == "free":
        return q_init.copy()
    q_final = _posture(robot, final_spec, ("motion", "final_posture"), joint_of)
    if robot.floating_base:
        q_final = base_from_support(robot, q_final, robot.contacts[contacts[0]].frame_id,
                                     placements[contacts[0]])
    return q_final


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
        if not spec.get("enabled", True):
            continue
        kind = spec.get("type")
        if kind not in CONSTRAINTS:
            raise FieldError(("constraints", k, "type"), _unknown(kind, CONSTRAINTS, "constraint"))
        CONSTRAINTS[kind](spec, ctx, ("constraints", k), terms)
    closure_blocks(ctx, terms)
    if not (terms.integrands or terms.endpoints or terms.time_costs):
        raise FieldError(("criteria",), "no criterion: give at least one (e.g. {type: energy})")
    return terms


def _check_end_postures(robot: RobotModel, q_init, q_final, final_spec, lo, hi) -> None:
    """The initial posture, and a given final one, within the joint bounds (to 1e-6)."""
    for j in range(robot.n_joints):
        for which, q in (("initial", q_init), ("final", q_final)):
            v = q[robot.q_index[j]]
            if not lo[j] - 1e-6 <= v <= hi[j] + 1e-6 and not (which == "final" and final_spec == "free"):
                field = "initial_posture" if which == "initial" else "final_posture"
                raise FieldError(("motion", field), f"joint '{robot.joint_names[j]}' = {v:g} is outside "
                                 f"its limits [{lo[j]:g}, {hi[j]:g}]")


def build_problem(config: dict, *, base_dir: Path | None = None,
                  robot: RobotModel | None = None) -> MotionProblem:
    """Resolve robot, contacts, postures, layout and terms of a study point."""
    motion = config["motion"]
    disc = config["discretization"]
    robot = _robot_with_masses(config, base_dir, robot)

    contacts = _motion_contacts(robot, motion)
    joint_of = _joint_lookup(robot)
    q_init, placements = _initial_posture(robot, motion, contacts, joint_of)
    final_spec = motion.get("final_posture", "initial")
    q_final = _final_posture(robot, final_spec, contacts, placements, q_init, joint_of)

    fixed = {}
    for name, value in (motion.get("fixed_joints") or {}).items():
        j = joint_of(name, ("motion", "fixed_joints", name))
        fixed[j] = float(q_init[robot.q_index[j]] if value == "initial" else value)

    extra = tuple(contacts[1:] if robot.floating_base else contacts)
    closed_legs = _closed_legs(robot, contacts[0] if contacts else None, extra,
                               motion.get("closure", "auto"), fixed)
    object_meta = None
    if motion.get("object"):
        robot, object_meta = _carried_object(robot, motion["object"], q_init)
    closed_arms = _closed_arms(robot, contacts[0] if contacts else None, fixed, closed_legs, q_init)
    if closed_arms and final_spec not in ("initial", "free"):
        _check_final_grasp(robot, q_final)
    friction = config.get("friction") or {}
    setup = MotionSetup(robot=robot, support=contacts[0] if (contacts and robot.floating_base) else None,
                        extra_contacts=extra, closed_legs=closed_legs, closed_arms=closed_arms,
                        support_placement=placements.get(contacts[0]) if contacts else None,
                        contact_placements=placements, friction=bool(friction.get("enabled", True)),
                        c_r=float(friction.get("c_r", 100.0)),
                        wrench_scale=float(robot.total_mass * 9.81))

    spline = BSpline(int(disc.get("degree", 3)), int(disc["coefficients"]))
    wrench_spline = BSpline(spline.degree, spline.n) if setup.wrench_names else None
    free_initial = bool(motion.get("free_initial", False))
    layout = build_layout(
        spline.n, spline.degree, robot.joint_names,
        initial=None if free_initial else q_init[robot.q_index],
        final=("initial" if final_spec == "initial" else None if final_spec == "free"
               else q_final[robot.q_index]),
        rest_start=bool(motion.get("rest_start", True)), rest_end=bool(motion.get("rest_end", True)),
        fixed=fixed, wrench_contacts=setup.wrench_names,
        n_wrench_coef=wrench_spline.n if wrench_spline else 0,
        free_time=bool(motion.get("free_time", False)),
        rest_order=int(motion.get("rest_order", 2)),
        wrench_scale=setup.wrench_scale,
        driven={d: float(q_init[robot.q_index[d]]) for d in setup.driven_dofs},
    )

    ctx = _Context(robot, setup, bool(disc.get("convex_hull_limits", True)), q_init, q_final, config)
    terms = _terms(config, ctx)
    lo, hi = ctx.joint_bounds
    _check_end_postures(robot, q_init, q_final, final_spec, lo, hi)
    bounds = tuple(float(b) for b in motion.get("duration_bounds") or (0.1, 10.0))  # null: fixed time
    return MotionProblem(config=config, setup=setup, spline=spline, wrench_spline=wrench_spline,
                         layout=layout, terms=terms, initial_q=q_init, final_q=q_final,
                         duration=float(motion["duration"]), free_time=layout.free_time,
                         duration_bounds=bounds, joint_bounds=(lo, hi), object=object_meta)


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


OBJECT_REACH = 1.0  # m: an object's centre is at most this far beyond half its box's diagonal from a hand


def check_object_hands(robot: RobotModel, hands) -> None:
    """FieldError for hands that cannot hold an object: an unknown frame, one fixed to the world
    (nothing would carry the weight), or a second hand whose arm cannot follow the first hand
    (`holding_arm`). `motionopt validate` runs it too (study/checks.py)."""
    path = ("motion", "object", "hands")
    for k, h in enumerate(hands):
        if not robot.model.existFrame(h):
            extra = did_you_mean(str(h), [f.name for f in robot.model.frames])
            raise FieldError(path + (k,), f"unknown frame '{h}' for robot '{robot.name}'{extra}")
        if robot.model.frames[robot.model.getFrameId(h)].parentJoint == 0:
            raise FieldError(path + (k,), f"frame '{h}' is fixed to the world (expected a frame on "
                             "a body the robot moves)")
    for h in hands[1:]:
        holding_arm(robot, robot.model.getFrameId(hands[0]), robot.model.getFrameId(h))


def holding_arm(robot: RobotModel, first_id: int, hand_id: int):
    """The ArmChain of the second hand `hand_id` on an object carried by frame `first_id` (its arm
    follows from the first hand), or FieldError at motion.object.hands saying why it cannot."""
    from ..dynamics.arm_ik import arm_chain
    from .point import tree_of

    path = ("motion", "object", "hands")
    tree = tree_of(robot)
    first, hand = robot.model.frames[first_id].name, robot.model.frames[hand_id].name
    try:
        chain = arm_chain(tree, hand_id)
    except ValueError as exc:
        raise FieldError(path, f"the arm of '{hand}' cannot close the grasp: {exc}") from None
    if set(chain.joints) & set(tree.support_path(first_id)):
        raise FieldError(path, f"'{first}' and '{hand}' are on the same arm (expected one hand per "
                         "arm: the second arm follows from the first hand)")
    return chain


def _carried_object(robot: RobotModel, spec: dict, q_init: np.ndarray):
    """The robot carrying the study's rigid object (numeric.with_object) and its description.
    The object's frame: centred at `position` (default: the midpoint of the hands) with the
    world's axes, at the initial posture."""
    import pinocchio as pin

    from ..physics.numeric import object_inertia, with_object

    path = ("motion", "object")
    hands = list(spec.get("hands") or [])
    check_object_hands(robot, hands)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_init)
    at = {h: data.oMf[robot.model.getFrameId(h)].translation for h in hands}
    centre = spec.get("position")
    if centre is None:
        centre = np.mean(list(at.values()), axis=0)
    size = spec.get("size")
    reach = OBJECT_REACH + (0.5 * float(np.linalg.norm(size)) if size is not None else 0.0)
    why = (f"{OBJECT_REACH:g} m beyond half the box's diagonal" if size is not None else
           "a larger object: give its size")
    for h, p in at.items():
        gap = float(np.linalg.norm(np.asarray(centre, float) - p))
        if gap > reach:
            raise FieldError(path + ("position",), f"the centre is {gap:.3g} m from hand '{h}' at the "
                             f"initial posture (expected world coordinates [m] within {reach:.3g} m of "
                             f"the hands; {why})")
    oMo = pin.SE3(np.eye(3), np.asarray(centre, float))
    mass = float(spec["mass"])
    inertia = object_inertia(mass, spec.get("size"), spec.get("inertia"))
    robot, meta = with_object(robot, hands, mass, inertia, oMo, q_init)
    meta["size"] = list(spec["size"]) if spec.get("size") is not None else None
    return robot, meta


def _check_final_grasp(robot: RobotModel, q_final, tol: float = 1e-4):
    """A given final posture must hold the object as the initial one does (each second hand at
    its grasp frame), else no motion can reach it."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_final)
    for grasp in robot.grasps.values():
        err = pin.log6(data.oMf[grasp.object_frame_id].actInv(data.oMf[grasp.frame_id])).vector
        if np.max(np.abs(err)) > tol:
            raise FieldError(("motion", "final_posture"), f"the final posture does not hold the object "
                             f"as the initial one: '{grasp.frame}' is {np.linalg.norm(err[:3]):.3g} m and "
                             f"{np.linalg.norm(err[3:]):.3g} rad from its grasp (expected the same hand "
                             "placements relative to each other)")


def _closed_arms(robot: RobotModel, support, fixed: dict, closed_legs, q_init) -> tuple:
    """(grasp, ArmChain, guess dof) for each second hand on a carried object: its arm's joints
    (but the upper-arm roll) follow from the first hand (closed form, dynamics/arm_ik.py). The
    elbow's Newton guess is the first hand's arm's elbow when that arm has the same shape."""
    if not robot.grasps:
        return ()
    from ..dynamics.arm_ik import arm_chain
    from .point import tree_of

    tree = tree_of(robot)
    path = ("motion", "object", "hands")
    taken = set(d for _, chain in closed_legs for d in chain.dofs)
    if support is not None and robot.floating_base:
        taken |= set(tree.joints[j].dof for j in tree.support_path(robot.contacts[support].frame_id))
    out = []
    for name, grasp in robot.grasps.items():
        first = robot.model.frames[robot.model.getFrameId(grasp.object_frame)]
        chain = holding_arm(robot, int(first.parentFrame), grasp.frame_id)
        clash = [robot.joint_names[d] for d in chain.driven if d in fixed or d in taken]
        if clash:
            raise FieldError(path, f"joint '{clash[0]}' holds the object with '{grasp.frame}' (its "
                             "arm follows from the other hand): do not fix it or close a leg with it")
        try:
            other = arm_chain(tree, int(first.parentFrame))
            guess = other.dofs[3]
        except ValueError:
            guess = chain.dofs[3]
        chain = _with_branch(robot, chain, grasp, q_init)
        out.append((name, chain, guess))
    return tuple(out)


def _with_branch(robot, chain, grasp, q_init):
    """The chain with the elbow branch that reproduces the initial posture (closed form)."""
    import dataclasses

    import casadi as ca
    import pinocchio as pin

    from ..dynamics.arm_ik import arm_angles

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_init)
    oMp, goal = data.oMi[chain.parent], data.oMf[grasp.object_frame_id]
    q = q_init[robot.q_index[list(chain.dofs)]]
    side = -1.0 if q[3] < chain.straight else 1.0
    best = None
    for branch in (-1.0, 1.0):
        c = dataclasses.replace(chain, branch=branch, side=side)
        ang = np.array(arm_angles(c, ca.DM(oMp.rotation), ca.DM(oMp.translation), ca.DM(goal.rotation),
                                  ca.DM(goal.translation), float(q[2]), float(q[3]))).ravel()
        err = float(np.max(np.abs(ang - q))) if np.all(np.isfinite(ang)) else np.inf
        if best is None or err < best[0]:
            best = (err, c)
    return best[1]


def _closed_legs(robot: RobotModel, support: str, extra: tuple[str, ...], mode: str,
                 fixed: dict) -> tuple:
    """(contact, LegChain) for the extra contacts whose leg joints are computed in closed form.

    mode "ik" requires it for every extra contact (FieldError naming the reason otherwise),
    "auto" uses it where the leg geometry allows, "equality" never (closure equalities instead)."""
    if mode == "equality" or not robot.floating_base:
        if mode == "ik" and extra:
            raise FieldError(("motion", "closure"), "closed-form closure needs a floating base")
        return ()
    from ..dynamics.leg_ik import leg_chain
    from .point import tree_of

    tree = tree_of(robot)
    # the base follows from the support's joints: a closing leg must not be among them
    support_joints = set(tree.support_path(robot.contacts[support].frame_id))
    out, used = [], set()
    for c in extra:
        try:
            chain = leg_chain(tree, robot.contacts[c].frame_id)
            if used.intersection(chain.dofs):
                raise ValueError("its leg joints close another contact")
            if support_joints.intersection(chain.joints):
                raise ValueError(f"its leg joints carry the support '{support}'")
        except ValueError as exc:
            if mode == "ik":
                raise FieldError(("motion", "closure"), f"contact '{c}': {exc}") from None
            continue
        clash = [robot.joint_names[d] for d in chain.dofs if d in fixed]
        if clash:
            raise FieldError(("motion", "fixed_joints", clash[0]),
                             f"joint '{clash[0]}' closes contact '{c}' (its leg follows from the "
                             "base); do not fix it, or set motion.closure: equality")
        used.update(chain.dofs)
        out.append((c, chain))
    return tuple(out)


def _unknown(kind, registry, what) -> str:
    hint = get_close_matches(str(kind), list(registry), n=1)
    extra = f" (did you mean '{hint[0]}'?)" if hint else f"; known: {', '.join(sorted(registry))}"
    return f"unknown {what} type '{kind}'{extra}"


def _robot_path(robot: str, base_dir: Path | None):
    from ..model import resolve_robot_dir

    return resolve_robot_dir(robot, base=base_dir)
