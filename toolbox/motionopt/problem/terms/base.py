"""The term records (criteria, coefficient bounds, the `Terms` a builder fills; `Block`, the constraint
rows, lives in `motion.rows`), the registries the builders join by their study `type`, and the
readers of a spec's fields they share."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ...core.errors import FieldError
from ...motion.rows import Block  # noqa: F401 (the term modules take it from here)
from ..options import TERMS


INF = np.inf


@dataclass(frozen=True)
class Integrand:
    """Criterion term: weight * integral of expr dt (per_time) or ds."""

    name: str
    expr: Callable  # PointSymbols -> SX scalar
    weight: float
    per_time: bool = True


@dataclass(frozen=True)
class Endpoint:
    """Criterion term evaluated once: weight * expr(PointSymbols at s) (e.g. minus a body speed)."""

    name: str
    s: float
    expr: Callable
    weight: float


@dataclass(frozen=True)
class TimeCost:
    name: str
    weight: float


@dataclass(frozen=True)
class CoefficientBounds:
    """Convex-hull limits on the coefficients of q (order 0) or of its s-derivative (order 1,
    scaled by the final time: |q_s| <= qd_max T)."""

    name: str
    family: str
    order: int
    lower: np.ndarray  # (n_joints,) per joint limits (already including margins)
    upper: np.ndarray


@dataclass
class Terms:
    integrands: list = field(default_factory=list)
    endpoints: list = field(default_factory=list)
    time_costs: list = field(default_factory=list)
    blocks: list = field(default_factory=list)
    coefficient_bounds: list = field(default_factory=list)
    notes: list = field(default_factory=list)  # what a builder left out and why (summary.json)


CRITERIA: dict[str, Callable] = {}


CONSTRAINTS: dict[str, Callable] = {}


def criterion(kind: str):
    def register(fn):
        CRITERIA[kind] = fn
        return fn
    return register


def constraint(kind: str):
    def register(fn):
        CONSTRAINTS[kind] = fn
        return fn
    return register


def _name(spec: dict) -> str:
    return spec.get("name") or spec["type"]


def _vec3(spec: dict, key: str, path: tuple) -> np.ndarray:
    v = np.asarray(spec[key], dtype=float)
    if v.shape != (3,):
        raise FieldError(path + (key,), "expected a list of 3 numbers")
    return v


def _instants(spec: dict, path: tuple) -> tuple[float, ...]:
    """The term's instants: `at`, or its type's default (body_speed: 0.5; the schema requires
    `at` of the others, which a partial mapping may leave at the start)."""
    at = spec.get("at", TERMS.get(spec.get("type"), {}).get("at", 0.0))
    values = tuple(float(a) for a in (at if isinstance(at, (list, tuple)) else [at]))
    for a in values:
        if not 0.0 <= a <= 1.0:
            raise FieldError(path + ("at",), f"instant {a:g} outside [0, 1] (fraction of the duration)")
    return values
