"""The value types of the study schema: strict numbers and names, read-only mappings, the tagged
unions of plain values (posture references, fixed values, instants, scalars) and `Model`, the
frozen, extra-forbidding base of every section.

Its own module so the topic modules (motion, terms, stages, sweep) share one set of types and one
`field_error`, and import nothing from each other.
"""

import math
from typing import Annotated, Literal, Optional, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Discriminator, Field, Tag
from pydantic_core import PydanticCustomError

from ..motion.rows import GRID_FACTOR  # noqa: F401 (the topic modules take it from here)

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
GridFactor = Annotated[int, Field(strict=True, ge=1, le=10)]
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
