"""The motion side of the study schema: `motion` (duration, contacts, postures, carried masses
and object), `discretization`, `friction` and the study-level solved `postures`.

What the robot does, apart from what it is judged by (terms.py) and what the stages after the
solve do with it (stages.py).
"""

from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, Field, field_validator, model_validator

from ..optimize.options import POSTURE, POSTURE_TARGET
from ..problem.options import DISCRETIZATION, FRICTION, MOTION, REFINEMENT
from .phases import Phase, phases_problem
from .values import (Bool, FixedValue, FrozenDict, Int, Map, Model, Name, NonNegative, Positive, PostureRef,
                     Vec3, _contacts_once, field_error)

# ---- carried masses and objects -------------------------------------------------------------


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
    free_time: Bool = MOTION["free_time"]
    duration_bounds: Optional[tuple[Positive, Positive]] = None
    contacts: tuple[Name, ...] = ()
    initial_posture: PostureRef
    free_initial: Bool = MOTION["free_initial"]      # optimise the initial posture (initial_posture is then the guess)
    final_posture: PostureRef = MOTION["final_posture"]
    rest_start: Bool = MOTION["rest_start"]
    rest_end: Bool = MOTION["rest_end"]
    rest_order: Annotated[Int, Field(ge=1, le=2)] = MOTION["rest_order"]   # 1: zero velocity; 2: zero velocity and acceleration
    extra_masses: tuple[ExtraMass, ...] = ()
    object: Optional[CarriedObject] = None
    fixed_joints: Map(FixedValue) = Field(default_factory=lambda: FrozenDict())
    # how further contacts stay on the ground: "ik" computes the closing leg's joints in closed
    # form from the base (exact everywhere, no equality rows), "equality" adds closure equalities
    # at the constraint points, "auto" uses ik where the leg's geometry allows it
    closure: Literal["auto", "ik", "equality"] = MOTION["closure"]
    # a contact sequence instead of `contacts` (study.phases): left out of the point hash when
    # unset (schema.LATER_OPTIONS), so single-phase studies keep their identity
    phases: Optional[tuple[Phase, ...]] = None

    @property
    def all_contacts(self) -> tuple:
        """Every contact of the motion: `contacts`, or those of any phase (first appearance)."""
        if not self.phases:
            return self.contacts
        return tuple(dict.fromkeys(c for p in self.phases for c in p.contacts))

    @property
    def always_contacts(self) -> tuple:
        """The contacts on the ground throughout: `contacts`, or those of every phase."""
        if not self.phases:
            return self.contacts
        return tuple(c for c in self.phases[0].contacts if all(c in p.contacts for p in self.phases))

    @model_validator(mode="after")
    def _check(self):
        _contacts_once(self.contacts)
        phases_problem(self)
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
    enabled: Bool = REFINEMENT["enabled"]
    tolerance: Positive = REFINEMENT["tolerance"]
    max_rounds: Annotated[Int, Field(ge=0)] = REFINEMENT["max_rounds"]
    warm_start: Bool = REFINEMENT["warm_start"]   # a round starts from the last one's x and multipliers


class Discretization(Model):
    degree: Annotated[Int, Field(ge=1)] = DISCRETIZATION["degree"]
    coefficients: Annotated[Int, Field(ge=2)] = DISCRETIZATION["coefficients"]
    integration_points: Annotated[Int, Field(ge=2)] = DISCRETIZATION["integration_points"]
    constraint_points: Annotated[Int, Field(ge=2)] = DISCRETIZATION["constraint_points"]
    dense_factor: Annotated[Int, Field(ge=1)] = DISCRETIZATION["dense_factor"]
    convex_hull_limits: Bool = DISCRETIZATION["convex_hull_limits"]
    refinement: Refinement = Refinement()

    @model_validator(mode="after")
    def _check(self):
        if self.coefficients <= self.degree:
            raise field_error(("coefficients",), f"{self.coefficients} coefficients cannot carry a "
                              f"degree-{self.degree} B-spline (expected coefficients > degree)")
        return self


class Friction(Model):
    enabled: Bool = FRICTION["enabled"]
    c_r: Positive = FRICTION["c_r"]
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


# ---- solved postures ------------------------------------------------------------------------


class PostureTarget(Model):
    """Where a body must be in a solved posture: world position (some axes) and/or orientation."""

    frame: Name
    position: Optional[Vec3] = None
    axes: Name = POSTURE_TARGET["axes"]
    orientation: Optional[Vec3] = None  # roll, pitch, yaw [rad]


class SolvedPosture(Model):
    """A statically stable posture found by optimisation (the paper pre-computes the lift's):
    closest to `from` with the centre of pressure inside the supports, torques within limits and
    the targets met. Motions refer to it by name in initial_posture / final_posture."""

    from_: Name = Field(alias="from")
    contacts: Optional[tuple[Name, ...]] = None  # default: motion.contacts
    targets: tuple[PostureTarget, ...] = ()
    fixed_joints: Map(FixedValue) = Field(default_factory=lambda: FrozenDict())
    torque_scale: Positive = POSTURE["torque_scale"]  # static torques within this fraction of u_max
