"""The terms of the study schema: criteria and constraints, tagged by `type`, named by `name`
(default: the type), and the constraint families every study gets unless it lists them.

`CRITERION_TYPES` / `CONSTRAINT_TYPES` map each type to its model (the loader's and the docs'
lookup); `with_default_constraints` appends the default families to a raw study mapping before
validation, so a sweep can address them by name too.
"""

from typing import Annotated, Literal, Optional, Union

from pydantic import Field, Tag, field_validator, model_validator

from ..geometry.options import SELF_COLLISION
from ..problem.options import CONSTRAINT, CRITERION, TERMS
from .values import (At, Bool, Direction, Fraction, FrozenDict, GridFactor, Map, Model,
                     Name, NonNegative, Number, Positive, Vec3, _choice, _contacts_once, _is_seq,
                     _is_str, field_error)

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
    weight: NonNegative = CRITERION["weight"]


class EnergyCriterion(Criterion):
    type: Literal["energy"]
    power: Literal["signed", "positive"] = TERMS["energy"]["power"]
    positive_smoothing: Positive = TERMS["energy"]["positive_smoothing"]


class TimeCriterion(Criterion):
    type: Literal["time"]


class BodySpeedCriterion(Criterion):
    type: Literal["body_speed"]
    frame: Name
    direction: Direction
    at: Fraction = TERMS["body_speed"]["at"]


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
    enabled: Bool = CONSTRAINT["enabled"]


class JointLimitsConstraint(Constraint):
    type: Literal["joint_limits"]
    margin: NonNegative = TERMS["joint_limits"]["margin"]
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
    scale: Positive = TERMS["speed_limits"]["scale"]


class VoltageLimitsConstraint(Constraint):
    type: Literal["voltage_limits"]
    scale: Positive = TERMS["voltage_limits"]["scale"]


class TorqueLimitsConstraint(Constraint):
    type: Literal["torque_limits"]
    scale: Positive = TERMS["torque_limits"]["scale"]


class ContactStabilityConstraint(Constraint):
    type: Literal["contact_stability"]
    contacts: Optional[tuple[Name, ...]] = None
    fz_min: NonNegative = TERMS["contact_stability"]["fz_min"]
    mu: Optional[Positive] = None
    sole_scale: Annotated[float, Field(strict=True, gt=0, le=1, allow_inf_nan=False)] = TERMS["contact_stability"]["sole_scale"]  # CoP margin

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
    axes: Name = TERMS["body_position"]["axes"]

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
    relative_to: Name = TERMS["half_plane"]["relative_to"]
    grid_factor: GridFactor = TERMS["half_plane"]["grid_factor"]


class BodyVelocityConstraint(Constraint):
    type: Literal["body_velocity"]
    frame: Name
    direction: Direction
    at: Fraction = TERMS["body_velocity"]["at"]
    min: Number


class BodyOrientationConstraint(Constraint):
    type: Literal["body_orientation"]
    frame: Name
    at: At
    orientation: Annotated[
        Union[Annotated[Literal["initial", "final"], Tag("keyword")], Annotated[Vec3, Tag("rpy")]],
        _choice({"keyword": _is_str, "rpy": _is_seq}, "expected 'initial', 'final' or [roll, pitch, yaw]"),
    ] = TERMS["body_orientation"]["orientation"]


class ComOverSupportConstraint(Constraint):
    type: Literal["com_over_support"]


# a distance kept between bodies or above the ground [m]: a metre is more than any robot keeps
# (a margin in millimetres, 5 for 0.005, would make every motion infeasible)
Clearance = Annotated[float, Field(strict=True, ge=0, le=1, allow_inf_nan=False)]


class SelfCollisionConstraint(Constraint):
    """Distances between the robot's own bodies (hulls of its URDF collision shapes) >= margin."""

    type: Literal["self_collision"]
    margin: Clearance = SELF_COLLISION["margin"]          # m
    activation: NonNegative = SELF_COLLISION["activation"]     # m: pairs closer than margin + activation get rows
    # m: soft minimum over support vertices, conservative by up to log(16) smoothing; below a
    # micrometre its curvature (1 / smoothing) swamps the Hessian, above 5 cm it asks for 14 cm more
    smoothing: Annotated[float, Field(strict=True, ge=1e-6, le=0.05, allow_inf_nan=False)] = SELF_COLLISION["smoothing"]
    curvature: Bool = SELF_COLLISION["curvature"]             # the rows' second derivatives in the Hessian (off: IPOPT stalls, docs/performance.md)
    # planes: separating planes as variables, one structure for the whole optimization;
    # linearized: planes fixed per solve about the last iterate (geometry/constraint.py)
    rows: Literal["planes", "linearized"] = SELF_COLLISION["rows"]
    grid_factor: GridFactor = SELF_COLLISION["grid_factor"]        # planes: also hold on a fixed grid this many times finer


class GroundClearanceConstraint(Constraint):
    """The sole corners of swinging contacts stay above the ground between their placements."""

    type: Literal["ground_clearance"]
    contacts: Optional[tuple[Name, ...]] = None   # default: the robot's contacts not in motion.contacts
    margin: Clearance = TERMS["ground_clearance"]["margin"]          # m above the ground
    ramp: Fraction = TERMS["ground_clearance"]["ramp"]               # fraction of T over which the margin grows (cubically) from a placement
    grid_factor: GridFactor = TERMS["ground_clearance"]["grid_factor"]

    @model_validator(mode="after")
    def _check(self):
        _contacts_once(self.contacts)
        return self


class RestContactsConstraint(Constraint):
    """At rest instants: small internal contact forces and a CoP margin for the stabilizer."""

    type: Literal["rest_contacts"]
    tangential_ratio: Fraction = TERMS["rest_contacts"]["tangential_ratio"]   # |f_t| <= ratio f_n at each contact (two or more contacts)
    cop_margin: Annotated[float, Field(strict=True, ge=0, lt=1, allow_inf_nan=False)] = TERMS["rest_contacts"]["cop_margin"]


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
