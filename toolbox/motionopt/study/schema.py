"""The study schema: immutable pydantic v2 models of one study file (after `extends` is merged).

Every model forbids unknown keys and is frozen; sequences are tuples and mappings are `FrozenDict`,
so a validated `StudyConfig` is a value that no stage can modify. Numbers are strict (YAML `"3"` is
not a number, `true` is not 1), integers accept no `2.0`. Criteria and constraints are tagged by
`type` and named by `name` (default: the type), so results and reports refer to the same names.

Cross-field rules raise `field_error(subpath, message)`: a pydantic error that carries the path of
the offending sub-field, so the loader can point at its line (see `diagnostics.py`).

`StudyConfig.resolved_dict()` is the fully resolved plain data (defaults included, tuples as lists);
`point_hash(resolved)` is its stable 12-hex identity, used to name result folders.

This module is the entry point (the loader and callers import from it) and holds `StudyConfig`;
the models live by topic: `values` (value types, `Model`, `FrozenDict`, `field_error`), `motion`
(motion, discretization, friction, solved postures), `terms` (criteria, constraints, default
families), `stages` (solver, post, exports, dashboard, simulate), `sweep` (the sweep section, with
its expansion), `identity` (canonical JSON and the point hash). All are re-exported here.
"""

import re
from typing import Annotated, Optional

from pydantic import AfterValidator, Field, model_validator

from ..optimize.options import DEFAULT_GUESS

# re-exported: callers import the models and helpers from motionopt.study.schema
from .identity import _plain, canonical_json, point_hash  # noqa: F401
from .phases import Phase, phase_config_problems  # noqa: F401
from .motion import (OBJECT_MAX_INERTIA, OBJECT_MAX_MASS, OBJECT_MAX_POSITION, OBJECT_MAX_SIZE,  # noqa: F401
                     CarriedObject, Discretization, ExtraMass, Friction, Motion, ObjectCoordinate, ObjectMass,
                     ObjectMoment, ObjectSide, PostureTarget, Refinement, SolvedPosture)
from .stages import Dashboard, Exports, Post, Simulate, SimulateTolerances, Solver  # noqa: F401
from .sweep import Sweep
from .terms import (CONSTRAINT_TYPES, CRITERION_TYPES, DEFAULT_CONSTRAINTS, BodyOrientationConstraint,  # noqa: F401
                    BodyPositionConstraint, BodySpeedCriterion, BodyVelocityConstraint, Clearance,
                    ComOverSupportConstraint, Constraint, ConstraintSpec, ContactStabilityConstraint,
                    Criterion, CriterionSpec, EnergyCriterion, GroundClearanceConstraint, HalfPlaneConstraint,
                    JointLimitsConstraint, PostureDeviationCriterion, RegularizationCriterion,
                    RestContactsConstraint, SelfCollisionConstraint, SpeedLimitsConstraint, Term,
                    TimeCriterion, TorqueLimitsConstraint, VoltageLimitsConstraint, default_name_problem,
                    with_default_constraints)
from .values import (At, BasePose, Bool, Direction, FixedValue, Fraction, FrozenDict, Int, Map,  # noqa: F401
                     Model, Name, NonNegative, Number, Positive, PostureRef, PostureSpec, Scalar, Text, Vec3,
                     field_error)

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


# Options added after result stores existed, whose default reproduces the earlier behaviour: at
# their default they stay out of the resolved config, and so out of the point hash (every stored
# point keeps its identity); set to anything else they are in it. The stages read them with
# that default.
LATER_OPTIONS = {("solver", "guess"): DEFAULT_GUESS, ("motion", "phases"): None}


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
        phase_config_problems(self)
        contacts = self.motion.all_contacts  # motion.contacts, or those of its phases
        for i, term in enumerate(self.constraints):
            if term.type == "contact_stability":
                if not contacts:
                    raise field_error(("constraints", i, "type"), "contact_stability without "
                                      "contacts (expected motion.contacts to list at least one)")
                for j, c in enumerate(term.contacts or ()):
                    if c not in contacts:
                        raise field_error(("constraints", i, "contacts", j), f"contact '{c}' is not "
                                          f"in motion.contacts (expected one of: "
                                          f"{', '.join(contacts)})")
            if term.type == "ground_clearance":
                for j, c in enumerate(term.contacts or ()):
                    if c in self.motion.always_contacts:
                        raise field_error(("constraints", i, "contacts", j), f"contact '{c}' is in "
                                          "motion.contacts (on the ground throughout): "
                                          "ground_clearance is for the contacts that swing")
        return self

    def resolved_dict(self) -> dict:
        """Fully resolved plain data (defaults included; tuples as lists, mappings as dicts),
        except the options of `LATER_OPTIONS` at their defaults."""
        data = _plain(self.model_dump(mode="json", by_alias=True))
        for kind in ("criteria", "constraints"):  # type and name first: easier to read
            data[kind] = [{"type": t["type"], "name": t["name"], **t} for t in data[kind]]
        for (section, key), default in LATER_OPTIONS.items():
            if data.get(section, {}).get(key) == default:
                del data[section][key]
        return data

    def without_sweep(self) -> "StudyConfig":
        return self.model_copy(update={"sweep": None})
