"""Constraint rows as a value: the `Block` record, the fixed fine grid its kinematic rows hold on,
and the instants a contact is placed.

A `Block` is what the problem stage hands the optimizer (and the dense check) for every constraint
family, and two families' rows are built in geometry (`geometry.planes`, `geometry.constraint`),
which sits below problem in the layers contract. The record and the three small helpers those
builders share therefore live here, in the bottom layer of the values passed between stages: they
import nothing of the package, so problem (the term builders), geometry, verify and optimize all
import them downwards and no import runs back up to `problem.terms`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

# kinematic rows (ground clearance, half planes) also hold on a fixed grid this many times finer
# than the constraint points (1: the constraint points only): between-point dips need no round
GRID_FACTOR = 3


@dataclass(frozen=True)
class Block:
    """Constraint rows lb <= expr(point) <= ub at every constraint point (`at` None) or at instants.

    `limit` is the magnitude used to express violations relative to the limit (dense check).

    `params`: per-point constants, s -> (n_params,) numbers (e.g. a linearization computed from
    the previous iterate); the expression is then `expr(point, params)`, the constants enter the
    per-point Functions as inputs, so new values never recompile. `separate`: kinematic rows (no
    torques or wrenches) in per-point Functions of their own, so a block whose content changes
    between solves (`key`: a digest of that content) recompiles only those. `points`: a finer
    fixed grid (s values) the rows also hold on, so dips between the constraint points need no
    refinement round (`fine_grid`)."""

    name: str
    family: str
    expr: Callable
    lb: np.ndarray
    ub: np.ndarray
    limit: np.ndarray
    at: tuple[float, ...] | None = None
    labels: tuple[str, ...] = ()
    n_params: int = 0
    params: Callable | None = None
    separate: bool = False
    key: str = ""
    curvature: bool = True   # separate blocks: their rows' second derivatives in the Hessian
    points: tuple[float, ...] = ()  # per-point blocks: fixed points (s) where they also hold
    # separate blocks: per-point decision variables of their own (e.g. separating planes), so
    # nothing in the rows depends on the iterate; expr(pt, params, aux), bounds per variable,
    # aux_init(solution, s values) -> (len(s), n_aux) start values from a guess
    n_aux: int = 0
    aux_lb: np.ndarray | None = None
    aux_ub: np.ndarray | None = None
    aux_init: Callable | None = None
    aux_names: tuple = ()  # per-point variable names (keys that survive added pairs), else indices
    # per-point blocks: the closed s intervals where the rows hold (None: everywhere), e.g. a
    # contact's rows in its stance phases only (problem/phases.py)
    window: tuple[tuple[float, float], ...] | None = None

    def holds_at(self, s: float) -> bool:
        """Whether a per-point block's rows hold at s (its `window`)."""
        return self.window is None or any(lo - 1e-9 <= s <= hi + 1e-9 for lo, hi in self.window)


def fine_grid(n_con: int, factor: int) -> tuple:
    """The fixed points where kinematic rows also hold: `factor` times as many intervals as the
    constraint grid of n_con points (factor 1: none beyond it)."""
    if factor <= 1 or n_con < 2:
        return ()
    return tuple(float(s) for s in np.linspace(0.0, 1.0, factor * (n_con - 1) + 1))


def _fine_points(spec, ctx, default: int = GRID_FACTOR) -> tuple:
    """A kinematic term's fixed fine grid: its `grid_factor` on the study's grid."""
    n_con = int((ctx.config.get("discretization") or {}).get("constraint_points", 0) or 0)
    return fine_grid(n_con, int(spec.get("grid_factor", default)))


def placement_instants(config: dict, frame: str, on_ground_start: bool, on_ground_end: bool) -> list:
    """Instants (fractions of T) where a contact frame is placed: the `at` of the study's
    body_position constraints on that frame, plus the start / end where it stands on the ground."""
    out = set()
    for c in config.get("constraints") or []:
        if c.get("type") == "body_position" and c.get("frame") == frame and c.get("enabled", True):
            at = c.get("at", 0.0)
            out.update(float(a) for a in (at if isinstance(at, (list, tuple)) else [at]))
    if on_ground_start:
        out.add(0.0)
    if on_ground_end:
        out.add(1.0)
    return sorted(out)
