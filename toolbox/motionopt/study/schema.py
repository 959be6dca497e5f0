"""The study schema: immutable pydantic v2 models of one study file (after `extends` is merged).

Every model forbids unknown keys and is frozen; sequences are tuples and mappings are `FrozenDict`,
so a validated `StudyConfig` is a value that no stage can modify. Numbers are strict (YAML `"3"` is
not a number, `true` is not 1), integers accept no `2.0`. Criteria and constraints are tagged by
`type` and named by `name` (default: the type), so results and reports refer to the same names.

Cross-field rules raise `field_error(subpath, message)`: a pydantic error that carries the path of
the offending sub-field, so the loader can point at its line (see `diagnostics.py`).

`StudyConfig.resolved_dict()` is the fully resolved plain data (defaults included, tuples as lists);
`point_hash(resolved)` is its stable 12-hex identity, used to name result folders.
"""

import dataclasses
import hashlib
import json
import math
import re
from typing import Annotated, Any, Literal, Optional, Union

from pydantic import (BaseModel, ConfigDict, Discriminator, Field, Tag, AfterValidator,
                      field_validator, model_validator)
from pydantic_core import PydanticCustomError

# the choices of the enumerated fields come from the modules that use them (light ones: no casadi,
# no MuJoCo), so a value added there is accepted here
from ..export import FORMATS as EXPORT_FORMATS
from ..ipopt_options import LINEAR_SOLVERS
from ..problem.hessians import HESSIANS
from ..simulate.choices import COLLISION_MODES, FRICTION_MODELS, GROUND_PRESETS, SOURCES

# ---- value types ----------------------------------------------------------------------------


class FrozenDict(dict):
    """A dict that refuses modification (pickles and copies as itself)."""

    def _readonly(self, *args, **kwargs):
        raise TypeError("study configuration mappings are read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _readonly
    __ior__ = _readonly

    def __reduce__(self):
        return (FrozenDict, (dict(self),))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self

    def __hash__(self):
        return hash(tuple(sorted(self.items(), key=lambda kv: str(kv[0]))))


def _freeze(value: dict) -> FrozenDict:
    return FrozenDict(value)


def field_error(subpath: tuple, message: str) -> PydanticCustomError:
    """A validation error about the sub-field `subpath` of the model being validated."""
    return PydanticCustomError("motionopt", "{message}", {"message": message, "subpath": tuple(subpath)})


Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Positive = Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)]
Fraction = Annotated[float, Field(strict=True, ge=0, le=1)]
Int = Annotated[int, Field(strict=True)]
Bool = Annotated[bool, Field(strict=True)]
Name = Annotated[str, Field(strict=True, min_length=1)]
Text = Annotated[str, Field(strict=True)]
Vec3 = tuple[Number, Number, Number]


def _nonzero(v: tuple) -> tuple:
    if math.sqrt(sum(x * x for x in v)) < 1e-12:
        raise field_error((), "must not be the zero vector (expected a direction [x, y, z])")
    return v


Direction = Annotated[Vec3, AfterValidator(_nonzero)]


def Map(value_type):  # noqa: N802 - reads like a type
    """A read-only mapping str -> value_type."""
    return Annotated[dict[Annotated[str, Field(strict=True)], value_type], AfterValidator(_freeze)]


def _choice(tags: dict, expected: str):
    """Discriminator for a union of plain values: `tags` maps a predicate's tag to members."""

    def pick(value):
        for tag, test in tags.items():
            if test(value):
                return tag
        return None

    return Discriminator(pick, custom_error_type="motionopt", custom_error_message=expected,
                         custom_error_context={"message": expected, "subpath": ()})


def _is_str(v):
    return isinstance(v, str)


def _is_map(v):
    return isinstance(v, (dict, BaseModel))  # a model instance when serializing


def _is_seq(v):
    return isinstance(v, (list, tuple))


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _contacts_once(contacts) -> None:
    """A contact named twice in a model's `contacts` list is an error at its second place."""
    seen = set()
    for i, c in enumerate(contacts or ()):
        if c in seen:
            raise field_error(("contacts", i), f"contact '{c}' is named twice")
        seen.add(c)


# ---- shared pieces --------------------------------------------------------------------------


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=False)


class BasePose(Model):
    """Base pose override of a posture (floating-base robots); null fields follow the support contact."""

    position: Optional[Vec3] = None
    orientation: Optional[Vec3] = None  # roll, pitch, yaw [rad]


class PostureSpec(Model):
    """A posture given joint by joint, starting `from` a named posture (default: the neutral one)."""

    from_: Optional[Name] = Field(None, alias="from")
    joints: Map(Number) = Field(default_factory=lambda: FrozenDict())
    base: Optional[BasePose] = None


PostureRef = Annotated[
    Union[Annotated[Name, Tag("name")], Annotated[PostureSpec, Tag("spec")]],
    _choice({"name": _is_str, "spec": _is_map},
            "expected a posture name or a mapping {joints: {joint: value}}"),
]

FixedValue = Annotated[
    Union[Annotated[Number, Tag("value")], Annotated[Literal["initial"], Tag("initial")]],
    _choice({"value": _is_number, "initial": _is_str}, "expected a number or 'initial'"),
]

At = Annotated[
    Union[Annotated[Fraction, Tag("one")],
          Annotated[tuple[Fraction, ...], Field(min_length=1), Tag("list")]],
    _choice({"one": _is_number, "list": _is_seq},
            "expected a fraction of the duration in [0, 1] or a non-empty list of them"),
]

Scalar = Annotated[
    Union[Annotated[Bool, Tag("bool")], Annotated[Int, Tag("int")],
          Annotated[Number, Tag("float")], Annotated[Text, Tag("str")]],
    _choice({"bool": lambda v: isinstance(v, bool), "int": lambda v: isinstance(v, int),
             "float": lambda v: isinstance(v, float), "str": _is_str},
            "expected a string, a number or true/false"),
]


class ExtraMass(Model):
    frame: Name
    mass: NonNegative
    offset: Vec3 = (0.0, 0.0, 0.0)


# Fixed bounds of a carried object (docs/studies.md, "Limits"): far beyond any object a robot
# holds, near enough that its weight, inertia and lever arm stay well-scaled finite numbers (an
# object of 1e300 kg overflows the dynamics instead of making the motion infeasible).
OBJECT_MAX_MASS = 10_000.0     # kg
OBJECT_MAX_SIZE = 10.0         # m per side
OBJECT_MAX_INERTIA = 1.0e6     # kg m2 per principal moment
OBJECT_MAX_POSITION = 100.0    # m from the world origin (where the support sole starts)

ObjectMass = Annotated[float, Field(strict=True, gt=0, le=OBJECT_MAX_MASS, allow_inf_nan=False)]
ObjectSide = Annotated[float, Field(strict=True, gt=0, le=OBJECT_MAX_SIZE, allow_inf_nan=False)]
ObjectMoment = Annotated[float, Field(strict=True, ge=0, le=OBJECT_MAX_INERTIA, allow_inf_nan=False)]
ObjectCoordinate = Annotated[float, Field(strict=True, ge=-OBJECT_MAX_POSITION, le=OBJECT_MAX_POSITION,
                                          allow_inf_nan=False)]


def _one_or_two(hands: tuple) -> tuple:
    if len(hands) > 2:
        raise field_error((), f"{len(hands)} hands (expected one or two frame names: the first "
                          "carries the object, the second holds it)")
    if len(set(hands)) != len(hands):
        raise field_error((), "a hand is listed twice (expected one or two frames)")
    return hands


class CarriedObject(Model):
    """A rigid object held by one or two hands: its weight and inertia act at its centre, and
    with two hands their relative placement stays fixed (a closed chain through the object)."""

    mass: ObjectMass                                                   # kg
    hands: Annotated[tuple[Name, ...], Field(min_length=1), AfterValidator(_one_or_two)]
    size: Optional[tuple[ObjectSide, ObjectSide, ObjectSide]] = None  # box [m]: default inertia, plots, plant
    inertia: Optional[tuple[ObjectMoment, ObjectMoment, ObjectMoment]] = None  # about its centre [kg m2]
    # world centre at the initial posture [m]; default: the hands' midpoint
    position: Optional[tuple[ObjectCoordinate, ObjectCoordinate, ObjectCoordinate]] = None

    @field_validator("inertia", mode="before")
    @classmethod
    def _three_moments(cls, v):
        if isinstance(v, (list, tuple)):
            rows = [r for r in v if isinstance(r, (list, tuple))]
            got = (f"a {len(v)} x {len(rows[0])} matrix" if v and len(rows) == len(v) else
                   f"{len(v)} values" if len(v) != 3 else None)
            if got:
                raise field_error((), f"got {got} (expected the principal moments [Ixx, Iyy, Izz] "
                                  "about the centre, world axes at the initial posture, each >= 0 "
                                  "[kg m^2])")
        return v

    @model_validator(mode="after")
    def _check(self):
        moments = self.inertia or ()
        for i, value in enumerate(moments):  # a rigid body's principal moments: each <= the others' sum
            others = sum(moments) - value
            if value > others * (1 + 1e-9):
                raise field_error(("inertia", i), f"{value:g} is more than the sum {others:g} of the "
                                  "other two moments: no rigid body has these principal moments "
                                  "(expected each moment <= the sum of the other two)")
        return self


# ---- sections -------------------------------------------------------------------------------


class Motion(Model):
    duration: Positive
    free_time: Bool = False
    duration_bounds: Optional[tuple[Positive, Positive]] = None
    contacts: tuple[Name, ...] = ()
    initial_posture: PostureRef
    free_initial: Bool = False      # optimise the initial posture (initial_posture is then the guess)
    final_posture: PostureRef = "free"
    rest_start: Bool = True
    rest_end: Bool = True
    rest_order: Annotated[Int, Field(ge=1, le=2)] = 2   # 1: zero velocity; 2: zero velocity and acceleration
    extra_masses: tuple[ExtraMass, ...] = ()
    object: Optional[CarriedObject] = None
    fixed_joints: Map(FixedValue) = Field(default_factory=lambda: FrozenDict())
    # how further contacts stay on the ground: "ik" computes the closing leg's joints in closed
    # form from the base (exact everywhere, no equality rows), "equality" adds closure equalities
    # at the constraint points, "auto" uses ik where the leg's geometry allows it
    closure: Literal["auto", "ik", "equality"] = "auto"

    @model_validator(mode="after")
    def _check(self):
        _contacts_once(self.contacts)
        if self.duration_bounds is not None:
            lo, hi = self.duration_bounds
            if lo >= hi:
                raise field_error(("duration_bounds",),
                                  f"bounds not ordered: {lo:g} >= {hi:g} (expected [min, max] with min < max)")
        if self.free_time:
            if self.duration_bounds is None:
                raise field_error(("duration_bounds",),
                                  "required when free_time is true (expected [min, max] in s)")
            lo, hi = self.duration_bounds
            if not lo <= self.duration <= hi:
                raise field_error(("duration",), f"initial guess {self.duration:g} s is outside "
                                  f"duration_bounds [{lo:g}, {hi:g}] (expected a value within them)")
        return self


class Refinement(Model):
    enabled: Bool = True
    tolerance: Positive = 0.01
    max_rounds: Annotated[Int, Field(ge=0)] = 3
    warm_start: Bool = True   # a round starts from the last one's x and multipliers


class Discretization(Model):
    degree: Annotated[Int, Field(ge=1)] = 3
    coefficients: Annotated[Int, Field(ge=2)] = 9
    integration_points: Annotated[Int, Field(ge=2)] = 61
    constraint_points: Annotated[Int, Field(ge=2)] = 13
    dense_factor: Annotated[Int, Field(ge=1)] = 10
    convex_hull_limits: Bool = True
    refinement: Refinement = Refinement()

    @model_validator(mode="after")
    def _check(self):
        if self.coefficients <= self.degree:
            raise field_error(("coefficients",), f"{self.coefficients} coefficients cannot carry a "
                              f"degree-{self.degree} B-spline (expected coefficients > degree)")
        return self


class Friction(Model):
    enabled: Bool = True
    c_r: Positive = 100.0
    continuation: tuple[Positive, ...] = ()

    @model_validator(mode="after")
    def _check(self):
        values = self.continuation
        for i in range(1, len(values)):
            if values[i] <= values[i - 1]:
                raise field_error(("continuation", i), f"{values[i]:g} after {values[i - 1]:g} "
                                  "(expected strictly increasing values)")
        if values and values[-1] >= self.c_r:
            raise field_error(("continuation", len(values) - 1), f"{values[-1]:g} is not below "
                              f"c_r = {self.c_r:g} (expected values solved before c_r)")
        return self


# ---- criteria -------------------------------------------------------------------------------


class Term(Model):
    """Common fields of a named study term: `name` defaults to `type`."""

    name: Optional[Name] = None

    @model_validator(mode="before")
    @classmethod
    def _default_name(cls, data):
        if isinstance(data, dict) and data.get("name") is None and isinstance(data.get("type"), str):
            data = {**data, "name": data["type"]}  # a copy: the caller's dict is never written
        return data


class Criterion(Term):
    weight: NonNegative = 1.0


class EnergyCriterion(Criterion):
    type: Literal["energy"]
    power: Literal["signed", "positive"] = "signed"
    positive_smoothing: Positive = 1.0


class TimeCriterion(Criterion):
    type: Literal["time"]


class BodySpeedCriterion(Criterion):
    type: Literal["body_speed"]
    frame: Name
    direction: Direction
    at: Fraction = 0.5


class RegularizationCriterion(Criterion):
    type: Literal["regularization"]


class PostureDeviationCriterion(Criterion):
    """Squared distance of the joints to a posture (the static posture solver's criterion)."""

    type: Literal["posture_deviation"]
    posture: Optional[Name] = None  # default: motion.initial_posture


CriterionSpec = Annotated[
    Union[EnergyCriterion, TimeCriterion, BodySpeedCriterion, RegularizationCriterion,
          PostureDeviationCriterion],
    Field(discriminator="type"),
]

# ---- constraints ----------------------------------------------------------------------------


class Constraint(Term):
    enabled: Bool = True


class JointLimitsConstraint(Constraint):
    type: Literal["joint_limits"]
    margin: NonNegative = 0.0
    overrides: Map(tuple[Optional[Number], Optional[Number]]) = Field(default_factory=lambda: FrozenDict())

    @model_validator(mode="after")
    def _check(self):
        for joint, (lo, hi) in self.overrides.items():
            if lo is not None and hi is not None and lo >= hi:
                raise field_error(("overrides", joint), f"limits not ordered: {lo:g} >= {hi:g} "
                                  "(expected [lower, upper] with lower < upper, null to keep)")
        return self


class SpeedLimitsConstraint(Constraint):
    type: Literal["speed_limits"]
    scale: Positive = 1.0


class VoltageLimitsConstraint(Constraint):
    type: Literal["voltage_limits"]
    scale: Positive = 1.0


class TorqueLimitsConstraint(Constraint):
    type: Literal["torque_limits"]
    scale: Positive = 1.0


class ContactStabilityConstraint(Constraint):
    type: Literal["contact_stability"]
    contacts: Optional[tuple[Name, ...]] = None
    fz_min: NonNegative = 1.0
    mu: Optional[Positive] = None
    sole_scale: Annotated[float, Field(strict=True, gt=0, le=1, allow_inf_nan=False)] = 1.0  # CoP margin

    @model_validator(mode="after")
    def _check(self):
        _contacts_once(self.contacts)
        return self


class BodyPositionConstraint(Constraint):
    type: Literal["body_position"]
    frame: Name
    at: At
    position: Annotated[
        Union[Annotated[Vec3, Tag("vector")], Annotated[Literal["initial", "final"], Tag("keyword")]],
        _choice({"vector": _is_seq, "keyword": _is_str}, "expected [x, y, z], 'initial' or 'final'"),
    ]
    axes: Name = "xyz"

    @field_validator("axes")
    @classmethod
    def _axes(cls, v):
        if not set(v) <= set("xyz") or len(set(v)) != len(v):
            raise field_error((), f"got '{v}' (expected a non-empty subset of 'xyz' such as 'xz')")
        return v


class HalfPlaneConstraint(Constraint):
    type: Literal["half_plane"]
    frame: Name
    normal: Direction
    point: Vec3
    relative_to: Name = "world"


class BodyVelocityConstraint(Constraint):
    type: Literal["body_velocity"]
    frame: Name
    direction: Direction
    at: Fraction = 0.5
    min: Number


class BodyOrientationConstraint(Constraint):
    type: Literal["body_orientation"]
    frame: Name
    at: At
    orientation: Annotated[
        Union[Annotated[Literal["initial", "final"], Tag("keyword")], Annotated[Vec3, Tag("rpy")]],
        _choice({"keyword": _is_str, "rpy": _is_seq}, "expected 'initial', 'final' or [roll, pitch, yaw]"),
    ] = "initial"


class ComOverSupportConstraint(Constraint):
    type: Literal["com_over_support"]


# a distance kept between bodies or above the ground [m]: a metre is more than any robot keeps
# (a margin in millimetres, 5 for 0.005, would make every motion infeasible)
Clearance = Annotated[float, Field(strict=True, ge=0, le=1, allow_inf_nan=False)]


class SelfCollisionConstraint(Constraint):
    """Distances between the robot's own bodies (hulls of its URDF collision shapes) >= margin."""

    type: Literal["self_collision"]
    margin: Clearance = 0.005          # m
    activation: NonNegative = 0.03     # m: pairs closer than margin + activation get rows
    # m: soft minimum over support vertices, conservative by up to log(16) smoothing; below a
    # micrometre its curvature (1 / smoothing) swamps the Hessian, above 5 cm it asks for 14 cm more
    smoothing: Annotated[float, Field(strict=True, ge=1e-6, le=0.05, allow_inf_nan=False)] = 0.001
    curvature: Bool = True             # the rows' second derivatives in the Hessian (off: IPOPT stalls, docs/performance.md)


class GroundClearanceConstraint(Constraint):
    """The sole corners of swinging contacts stay above the ground between their placements."""

    type: Literal["ground_clearance"]
    contacts: Optional[tuple[Name, ...]] = None   # default: the robot's contacts not in motion.contacts
    margin: Clearance = 0.005          # m above the ground
    ramp: Fraction = 0.2               # fraction of T over which the margin grows (cubically) from a placement

    @model_validator(mode="after")
    def _check(self):
        _contacts_once(self.contacts)
        return self


class RestContactsConstraint(Constraint):
    """At rest instants: small internal contact forces and a CoP margin for the stabilizer."""

    type: Literal["rest_contacts"]
    tangential_ratio: Fraction = 0.1   # |f_t| <= ratio f_n at each contact (two or more contacts)
    cop_margin: Annotated[float, Field(strict=True, ge=0, lt=1, allow_inf_nan=False)] = 0.2


# Families every study gets unless it lists them (a user switches one off with enabled: false):
# a motion a robot can execute does not collide with itself, does not drag a swinging foot
# through the floor, and starts and ends in a stance a stabilizer can hold.
DEFAULT_CONSTRAINTS = ("self_collision", "ground_clearance", "rest_contacts")


def _listed_terms(data) -> list | None:
    """The raw constraint mappings of a study mapping (others as {}), None if it has no list."""
    if not isinstance(data, dict) or not isinstance(data.get("constraints", ()), (list, tuple)):
        return None
    return [c if isinstance(c, dict) else {} for c in data.get("constraints") or ()]


def with_default_constraints(data):
    """`data` (a raw study mapping) with the DEFAULT_CONSTRAINTS it does not list appended, so a
    sweep can address them by name too (a copy: never the caller's)."""
    terms = _listed_terms(data)
    if terms is not None:
        listed = [c.get("type") for c in terms]  # raw values: a type may be a list (an error later)
        missing = [{"type": t} for t in DEFAULT_CONSTRAINTS if t not in listed]
        if missing:
            data = {**data, "constraints": list(data.get("constraints") or ()) + missing}
    return data


def default_name_problem(data) -> None:
    """A listed constraint named like a default family the study gets appended: the default would
    clash with it under a name the file never wrote (field_error at the listed one's name)."""
    terms = _listed_terms(data) or []
    listed = [c.get("type") for c in terms]
    for i, c in enumerate(terms):
        name = c.get("name")
        if isinstance(name, str) and name in DEFAULT_CONSTRAINTS and name not in listed:
            raise field_error(("constraints", i, "name"), f"'{name}' is the name of a constraint every "
                              f"study gets (expected another name, or list {{type: {name}}} to set "
                              "its options)")


ConstraintSpec = Annotated[
    Union[JointLimitsConstraint, SpeedLimitsConstraint, VoltageLimitsConstraint,
          TorqueLimitsConstraint, ContactStabilityConstraint, BodyPositionConstraint, HalfPlaneConstraint,
          BodyVelocityConstraint, BodyOrientationConstraint, ComOverSupportConstraint,
          SelfCollisionConstraint, GroundClearanceConstraint, RestContactsConstraint],
    Field(discriminator="type"),
]

CRITERION_TYPES = {m.model_fields["type"].annotation.__args__[0]: m for m in
                   (EnergyCriterion, TimeCriterion, BodySpeedCriterion, RegularizationCriterion,
                    PostureDeviationCriterion)}
CONSTRAINT_TYPES = {m.model_fields["type"].annotation.__args__[0]: m for m in
                    (JointLimitsConstraint, SpeedLimitsConstraint, VoltageLimitsConstraint,
                     TorqueLimitsConstraint, ContactStabilityConstraint, BodyPositionConstraint, HalfPlaneConstraint,
                     BodyVelocityConstraint, BodyOrientationConstraint, ComOverSupportConstraint,
                     SelfCollisionConstraint, GroundClearanceConstraint, RestContactsConstraint)}

# ---- solver, post-processing, outputs -------------------------------------------------------


def _ipopt_options(options):
    """Only the allow-listed IPOPT options (numbers, keywords: nothing naming a file or library)."""
    from ..ipopt_options import check_option

    for name, value in options.items():
        problem = check_option(name, value)
        if problem:
            raise field_error((name,), problem)
    return options


class Solver(Model):
    hessian: Literal[HESSIANS] = "exact"
    tol: Positive = 1.0e-6
    max_iter: Annotated[Int, Field(ge=0, le=2**31 - 1)] = 500  # IPOPT's integer range
    linear_solver: Literal[LINEAR_SOLVERS] = "mumps"
    print_level: Annotated[Int, Field(ge=0, le=12)] = 0
    compile: Bool = True
    time_limit: Positive = 900.0
    warm_start: Name = "nearest"  # 'nearest' | 'none' | path to a finished run folder
    options: Annotated[Map(Scalar), AfterValidator(_ipopt_options)] = Field(default_factory=lambda: FrozenDict())


class Post(Model):
    enabled: Bool = True
    rate: Positive = 200.0
    retime_factor: Optional[Positive] = None
    # options of motionopt.post.post_process (docs/post.md), e.g. accel_limits, jerk_limits,
    # transition_payload; names and values checked here (post/options.py), robot names with the
    # robot (study/checks.py)
    checks: Map(Any) = Field(default_factory=lambda: FrozenDict())

    @model_validator(mode="after")
    def _check_names(self):
        from difflib import get_close_matches

        from ..post.options import PostOptions

        known = sorted(f.name for f in dataclasses.fields(PostOptions)
                       if f.name not in ("retime_factors",))
        for key in self.checks:
            if key not in known:
                hint = get_close_matches(key, known, n=1)
                raise field_error(("checks", key), "unknown post option" + (
                    f" (did you mean '{hint[0]}'?)" if hint else f" (known: {', '.join(known)})"))
        from ..post.options import option_problems

        for subpath, message in option_problems(self.checks)[:1]:  # values too, at load
            raise field_error(("checks", *subpath), message)
        return self


class Exports(Model):
    formats: tuple[Literal[EXPORT_FORMATS], ...] = ("csv",)

    @model_validator(mode="after")
    def _check(self):
        seen = set()
        for i, f in enumerate(self.formats):
            if f in seen:
                raise field_error(("formats", i), f"format '{f}' is listed twice")
            seen.add(f)
        return self


class Dashboard(Model):
    enabled: Bool = False
    compare_with: tuple[Name, ...] = ()


class SimulateTolerances(Model):
    """Where `motionopt simulate` draws the line (docs/simulate.md)."""

    fall_height: Positive = 0.1     # m of base height below the reference: a fall
    fall_tilt: Positive = 0.5       # rad of base tilt from the reference: a fall
    tracking: Positive = 0.1        # rad (or m) of joint tracking error
    slip: Positive = 0.01           # m of support sole drift
    lift: Positive = 0.005          # m of support sole rise
    contact_force: Fraction = 0.05  # of the weight: an unplanned or lost contact
    clearance: NonNegative = 0.005  # m above the ground in the reference: a sole that should not touch


class Simulate(Model):
    """The simulation stage after the exports (docs/simulate.md): the reference played by a joint
    PD + feed-forward controller on a MuJoCo plant, with a robustness set of plant variants."""

    enabled: Bool = False
    source: Literal[SOURCES] = "auto"
    plant_step: Positive = 0.001
    control_rate: Positive = 1000.0
    settle: NonNegative = 0.5         # s standing in the first sample before the motion starts
    hold: NonNegative = 1.0           # s simulated after the motion, holding its last sample
    ground: Literal[tuple(GROUND_PRESETS)] = "default"
    friction: Literal[FRICTION_MODELS] = "eq4"
    collision: Literal[COLLISION_MODES] = "soles"
    gains: Map(Map(NonNegative)) = Field(default_factory=lambda: FrozenDict())  # type or joint -> {kp, kd}
    stabilizer: Bool = True           # the balance stabilizer around the joint PD (simulate/stabilizer.py)
    record_rate: Optional[Positive] = None  # simulated.npz rate (default: the control rate)
    robustness: tuple[Name, ...] = ()
    tolerances: SimulateTolerances = SimulateTolerances()

    @model_validator(mode="after")
    def _check(self):
        from difflib import get_close_matches

        from ..simulate.variants import VARIANTS

        for i, name in enumerate(self.robustness):
            if name not in VARIANTS:
                hint = get_close_matches(name, sorted(VARIANTS), n=1)
                raise field_error(("robustness", i), f"unknown variant '{name}'" + (
                    f" (did you mean '{hint[0]}'?)" if hint else f" (known: {', '.join(VARIANTS)})"))
        for joint, gains in self.gains.items():
            for key in gains:
                if key not in ("kp", "kd"):
                    raise field_error(("gains", joint, key), f"unknown gain '{key}' (expected kp, kd)")
        self._check_whole_plant_steps()
        return self

    def _check_whole_plant_steps(self):
        """The control period and the delay variants' delays are whole numbers of plant steps (the
        simulate stage's own rule, simulate.master.clock_problems): refused here, not by the stage
        after the solve."""
        from ..simulate.master import clock_problems

        for key, message in clock_problems(self.plant_step, self.control_rate, self.robustness)[:1]:
            if key == "control_rate":
                raise field_error(("control_rate" if "control_rate" in self.model_fields_set else "plant_step",),
                                  message)
            raise field_error(("robustness", key), message)


class Sweep(Model):
    grid: Map(Annotated[tuple[Any, ...], Field(min_length=1)]) = Field(default_factory=lambda: FrozenDict())
    zip: Map(Annotated[tuple[Any, ...], Field(min_length=1)]) = Field(default_factory=lambda: FrozenDict())

    @model_validator(mode="after")
    def _check(self):
        if not self.grid and not self.zip:
            raise field_error((), "no swept parameters (expected grid and/or zip with at least one path)")
        lengths = {k: len(v) for k, v in self.zip.items()}
        if lengths:
            first = next(iter(lengths))
            for key, n in lengths.items():
                if n != lengths[first]:
                    raise field_error(("zip", key), f"{n} values but zip '{first}' has "
                                      f"{lengths[first]} (expected zip lists of equal lengths)")
        for key in self.grid:
            if key in self.zip:
                raise field_error(("zip", key), f"'{key}' is swept in both grid and zip")
        return self


# ---- the study ------------------------------------------------------------------------------

_FOLDER_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
MAX_NAME_LENGTH = 100  # the store folder and export files (<name>.fmu, <name>_...) stay < 255 bytes


def _folder_name(v: str) -> str:
    if len(v) > MAX_NAME_LENGTH:
        raise field_error((), f"{len(v)} characters (expected a folder name of at most "
                          f"{MAX_NAME_LENGTH}: it names the result store and the export files)")
    if not _FOLDER_NAME.match(v):
        raise field_error((), f"got {v!r} (expected a folder name: letters, digits, '_', '-' or '.', "
                          "starting with a letter or digit)")
    return v



class PostureTarget(Model):
    """Where a body must be in a solved posture: world position (some axes) and/or orientation."""

    frame: Name
    position: Optional[Vec3] = None
    axes: Name = "xyz"
    orientation: Optional[Vec3] = None  # roll, pitch, yaw [rad]


class SolvedPosture(Model):
    """A statically stable posture found by optimisation (the paper pre-computes the lift's):
    closest to `from` with the centre of pressure inside the supports, torques within limits and
    the targets met. Motions refer to it by name in initial_posture / final_posture."""

    from_: Name = Field(alias="from")
    contacts: Optional[tuple[Name, ...]] = None  # default: motion.contacts
    targets: tuple[PostureTarget, ...] = ()
    fixed_joints: Map(FixedValue) = Field(default_factory=lambda: FrozenDict())
    torque_scale: Positive = 0.8  # static torques within this fraction of u_max


class StudyConfig(Model):
    """One study (its `extends` already merged): a motion problem, or a sweep of them."""

    name: Annotated[Name, AfterValidator(_folder_name)]
    description: Optional[Text] = None
    robot: Name
    motion: Motion
    discretization: Discretization = Discretization()
    friction: Friction = Friction()
    criteria: Annotated[tuple[CriterionSpec, ...], Field(min_length=1)]
    constraints: tuple[ConstraintSpec, ...] = ()
    postures: Map(SolvedPosture) = Field(default_factory=lambda: FrozenDict())
    solver: Solver = Solver()
    post: Post = Post()
    exports: Exports = Exports()
    dashboard: Dashboard = Dashboard()
    simulate: Simulate = Simulate()
    sweep: Optional[Sweep] = None

    @model_validator(mode="before")
    @classmethod
    def _default_constraints(cls, data):
        default_name_problem(data)
        return with_default_constraints(data)

    @model_validator(mode="after")
    def _check(self):
        for kind in ("criteria", "constraints"):
            seen = {}
            for i, term in enumerate(getattr(self, kind)):
                if term.name in seen:
                    raise field_error((kind, i, "name"), f"name '{term.name}' is already used by "
                                      f"{kind}[{seen[term.name]}] (expected unique names; add name: ...)")
                seen[term.name] = i
        for i, term in enumerate(self.criteria):
            if term.type == "time" and not self.motion.free_time:
                raise field_error(("criteria", i, "type"), "a time criterion needs a free final time "
                                  "(expected motion.free_time: true)")
        for i, term in enumerate(self.constraints):
            if term.type == "contact_stability":
                if not self.motion.contacts:
                    raise field_error(("constraints", i, "type"), "contact_stability without "
                                      "contacts (expected motion.contacts to list at least one)")
                for j, c in enumerate(term.contacts or ()):
                    if c not in self.motion.contacts:
                        raise field_error(("constraints", i, "contacts", j), f"contact '{c}' is not "
                                          f"in motion.contacts (expected one of: "
                                          f"{', '.join(self.motion.contacts)})")
            if term.type == "ground_clearance":
                for j, c in enumerate(term.contacts or ()):
                    if c in self.motion.contacts:
                        raise field_error(("constraints", i, "contacts", j), f"contact '{c}' is in "
                                          "motion.contacts (on the ground throughout): "
                                          "ground_clearance is for the contacts that swing")
        return self

    def resolved_dict(self) -> dict:
        """Fully resolved plain data (defaults included; tuples as lists, mappings as dicts)."""
        data = _plain(self.model_dump(mode="json", by_alias=True))
        for kind in ("criteria", "constraints"):  # type and name first: easier to read
            data[kind] = [{"type": t["type"], "name": t["name"], **t} for t in data[kind]]
        return data

    def without_sweep(self) -> "StudyConfig":
        return self.model_copy(update={"sweep": None})


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def canonical_json(data) -> str:
    """JSON with sorted keys and fixed separators: equal data gives equal text."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def point_hash(resolved: dict) -> str:
    """Stable identity of a resolved config: sha256 of its canonical JSON, first 12 hex digits."""
    return hashlib.sha256(canonical_json(resolved).encode("utf-8")).hexdigest()[:12]
