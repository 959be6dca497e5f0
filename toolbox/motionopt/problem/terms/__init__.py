"""Criteria and constraint families as named terms, looked up by the study's `type` in registries.

Each builder reads its plain-dict spec (the resolved study) and the problem context and returns
declarative pieces: integrands (criteria, integrated by the trapezoidal rule), per-point constraint
blocks evaluated at every constraint point or at given instants, and linear constraints on the
spline coefficients. The result report lists every term under the same name.

One module per family; importing them fills the registries `CRITERIA` and `CONSTRAINTS` (in this
order, the order the builders were always registered in): `base` (records, registries, spec
readers), `criteria`, `limits`, `contacts`, `bodies`, `clearance`, `rest`. `Block` (and the fine
grid, the placement instants) live in `motion.rows`, below geometry, which builds Blocks too.
"""

from __future__ import annotations

from ...motion.rows import Block, fine_grid, placement_instants
from .base import (CONSTRAINTS, CRITERIA, INF, CoefficientBounds, Endpoint, Integrand, Terms, TimeCost,
                   constraint, criterion)
from . import criteria, limits, contacts, bodies, clearance, rest  # noqa: F401 (registers the builders, in order)
from .bodies import rpy_matrix
from .clearance import PLACED, clearance_ramp
from .contacts import closure_blocks
from .limits import KNEE_MARGIN

__all__ = ["Block", "fine_grid", "placement_instants", "CONSTRAINTS", "CRITERIA", "INF", "CoefficientBounds",
           "Endpoint", "Integrand", "Terms", "TimeCost", "constraint", "criterion", "rpy_matrix", "PLACED",
           "clearance_ramp", "closure_blocks", "KNEE_MARGIN"]
