"""The self-collision constraint family: separating planes between body hulls, linearized.

For a pair of bodies (a, b) and a unit direction n fixed in a's frame, the gap

    gap(n) = min_{v in hull(b)} n . (aMb v) - max_{u in hull(a)} n . u

is a lower bound of the hulls' signed distance at every configuration (separating-axis
theorem), and equals it when n is the normal of their closest points. Each solve fixes, per pair
and per point, n and the support h_a = max n . u at the last iterate (coal's closest points).
b's side is its support subset S_b (a few dozen hull vertices, `collision_model.support_subset`)
less its error e_b, a lower bound of min over the whole hull along any direction, so whatever b
turns by, the row

    -1/beta log sum_{v in S_b} exp(-beta n . (aMb(q) v)) - e_b - h_a >= margin

never overestimates the gap (a soft minimum, below the min by at most log|S_b|/beta). aMb is
computed from the root (no support-leg dependency). n and h_a are per-point inputs of the compiled
Functions (`Block.params`): refreshing them never recompiles. The pairs in the block (the active
set) are those within `activation` of each other somewhere along the iterate; pairs the dense
check finds too close are added, which recompiles only this block's own small Functions
(`Block.separate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .collision_model import CollisionModel, collision_model
from .options import collision_option
from .hull_support import _root_placement, body_frames, soft_support  # noqa: F401 (re-exported)
from .trajectory import (DEEP, Linearization, default_linearization, solution_linearization,  # noqa: F401
                         support_configuration)

THROUGH = 0.10          # m: a penetration deeper than this means one body went through the other
PARAMS_PER_PAIR = 4     # n (a's frame) and h_a, per pair and point


def pair_params(cm: CollisionModel, witness, pair) -> np.ndarray:
    """(n_a, h_a) of one pair at one point: the witness normal in a's frame and a's support
    along it (over every vertex of a's hull)."""
    a, _ = pair
    A = cm.bodies[a]
    Ra, _ = witness.rotations
    n_a = Ra.T @ witness.normal
    h_a = float(np.max(A.vertices @ n_a))
    return np.concatenate([n_a, [h_a]])


def pair_gaps(pt, cm: CollisionModel, pairs, frames, pp, beta: float):
    """SX column of the soft-min gaps of `pairs` at a point (pp: their constants)."""
    rows = []
    for k, (a, b) in enumerate(pairs):
        c = pp[k * PARAMS_PER_PAIR:(k + 1) * PARAMS_PER_PAIR]
        n, h = c[0:3], c[3]
        Ra, pa = _root_placement(pt, frames[a])
        Rb, pb = _root_placement(pt, frames[b])
        R = ca.mtimes(Ra.T, Rb)
        p = ca.mtimes(Ra.T, pb - pa)
        nb = ca.mtimes(R.T, n)        # n in b's frame: n . (R v + p) = (R^T n) . v + n . p
        rows.append(soft_support(cm, b, beta)(nb) + ca.dot(n, p) - cm.bodies[b].support_error - h)
    return ca.vertcat(*rows) if rows else ca.SX(0, 1)


def collision_block(spec: dict, ctx, path, linearization: Linearization | None = None,
                    forced=()):
    """The study's self_collision term as a Block (None: nothing to constrain, with why)."""
    from ..motion.rows import Block

    robot = ctx.robot
    cm = collision_model(robot)
    if cm is None or not cm.pairs:
        return None
    margin = float(collision_option(spec, "margin"))
    activation = float(collision_option(spec, "activation"))
    beta = 1.0 / float(collision_option(spec, "smoothing"))
    from .planes import chosen_pairs

    lin = linearization or default_linearization(ctx)
    active = chosen_pairs(cm, lin, margin, activation, forced)
    frames = body_frames(robot, cm)
    labels = tuple(cm.pair_name(p) for p in active)
    params = PairConstants(cm, lin, tuple(active))

    def expr(pt, pp):
        return pair_gaps(pt, cm, active, frames, pp, beta)

    from ..core.cache import content_hash

    block = Block(name=spec.get("name") or "self_collision", family="self_collision", expr=expr,
                  lb=np.full(len(active), margin), ub=np.full(len(active), np.inf),
                  limit=np.full(len(active), max(margin, 0.01)), labels=labels,
                  n_params=PARAMS_PER_PAIR * len(active), params=params, separate=True,
                  curvature=bool(collision_option(spec, "curvature")),
                  key=content_hash(robot.name, *labels, f"{beta:.6g}", str(collision_option(spec, "curvature")),
                                   *(f"{cm.bodies[q].support_error:.9g}" for p in active for q in p),
                                   "support-subset", length=12))
    return block if active else None


@dataclass
class PairConstants:
    """A collision block's `params(s)`: the active pairs' constants at s from `linearization`
    (kept, so the next relinearization can fall back on it)."""

    cm: CollisionModel
    linearization: Linearization
    active: tuple

    def __call__(self, s) -> np.ndarray:
        if not self.active:
            return np.zeros(0)
        w = self.linearization.witnesses(self.cm, s, self.active)
        return np.concatenate([pair_params(self.cm, w[p], p) for p in self.active])


class _Context:
    """What collision_block reads from a problem (its build context is gone by then)."""

    def __init__(self, problem):
        self.robot, self.setup = problem.robot, problem.setup
        self.initial_q, self.final_q = problem.initial_q, problem.final_q


class _ConfigContext:
    """What `_fine_points` reads from a build context."""

    def __init__(self, problem):
        self.config = problem.config


def _collision_specs(problem) -> list:
    return [(k, c) for k, c in enumerate(problem.config.get("constraints") or [])
            if c.get("type") == "self_collision" and c.get("enabled", True)]


def _rebuilt(problem, linearization_for, forced=()):
    """`problem` with each self_collision block rebuilt: `linearization_for(old block or None,
    ctx)` gives its linearization; active pairs grown by those near along it and `forced` (pair
    names); pairs already active stay (rows never disappear between solves)."""
    import dataclasses

    from .planes import block_pairs, plane_block

    specs = _collision_specs(problem)
    if not specs:
        return problem
    ctx = _Context(problem)
    blocks = list(problem.terms.blocks)
    for k, spec in specs:
        name = spec.get("name") or "self_collision"
        old = [i for i, b in enumerate(blocks) if b.name == name]
        if collision_option(spec, "rows") == "planes":  # nothing to relinearize: only new pairs
            keep = tuple(block_pairs(blocks[old[0]])) if old else ()
            if not set(forced) - set(keep):
                continue  # no new pair: the same block (or none, when no pair was near)
            from ..motion.rows import _fine_points

            new = plane_block(spec, ctx, tuple(forced) + keep,
                              points=_fine_points(spec, _ConfigContext(problem),
                                                collision_option(spec, "grid_factor")))
        else:
            keep = tuple(blocks[old[0]].labels) if old else ()
            lin = linearization_for(blocks[old[0]] if old else None, ctx)
            new = collision_block(spec, ctx, ("constraints", k), lin, tuple(forced) + keep)
        if old:
            if new is None:
                blocks.pop(old[0])
            else:
                blocks[old[0]] = new
        elif new is not None:
            blocks.append(new)
    terms = dataclasses.replace(problem.terms, blocks=blocks)
    return dataclasses.replace(problem, terms=terms)


def relinearized(problem, sol, forced=()):
    """`problem` with its self_collision blocks linearized about `sol` (a Solution): per-point
    constants at sol's configurations, active pairs grown by those near along sol and `forced`
    (pair names). Pairs not constrained in the solve of `sol` fall back on the side of the
    previous linearization when they penetrate deeply (`Linearization.witnesses`)."""

    def linearization_for(block, ctx):
        before = getattr(block.params, "linearization", None) if block is not None else None
        constrained = set(getattr(block.params, "active", ())) if block is not None else set()
        lin = solution_linearization(problem, sol, previous=before or default_linearization(ctx))
        cm = collision_model(problem.robot)
        lin.newcomers = frozenset(p for p in (cm.pairs if cm else ()) if p not in constrained)
        return lin

    return _rebuilt(problem, linearization_for, forced)


def run_through(problem, sol) -> list:
    """When `sol` runs a pair that `problem`'s self_collision rows did not constrain more than
    THROUGH into each other (screened along sol), the names of every such pair more than DEEP
    inside: a solve that went through a body before the pair was active (the box lift's first
    stage: the wrists 17 cm into the thighs). Otherwise none: shallower ones are left to the
    next stage, whose rows keep their earlier side (`Linearization.witnesses`): re-solving the kick's first stage for its forearm 5 cm in
    the pelvis led its later rounds into the pelvis (-46 mm at the end, against +6.4 mm without)."""
    if not _collision_specs(problem):
        return []
    cm = collision_model(problem.robot)
    if cm is None:
        return []
    from .planes import block_pairs

    names = {cm.pair_name(p): p for p in cm.pairs}
    constrained = set()
    for b in problem.terms.blocks:
        if b.family == "self_collision":
            constrained |= {names[n] for n in block_pairs(b) if n in names}
    near = solution_linearization(problem, sol).min_distances(cm)
    inside = {p: d for p, d in near.items() if d < -DEEP and p not in constrained}
    if not any(d < -THROUGH for d in inside.values()):
        return []
    return sorted(cm.pair_name(p) for p in inside)


def with_pairs(problem, names):
    """`problem` with the pairs `names` added to its self_collision rows, linearized about the
    same trajectory as the rows already there (to redo a solve with them from its own start)."""
    def same(block, ctx):
        lin = getattr(block.params, "linearization", None) if block is not None else None
        return lin or default_linearization(ctx)

    return _rebuilt(problem, same, names)


def dense_check(problem, block, configurations, s_values, tol: float, s_con=()):
    """The truth for a self_collision block on the dense grid, as a DenseCollision: coal's
    signed distance between the hulls of the geometry objects of every candidate pair (active in
    the block or not), per dense point."""
    from .distance import self_distances

    cm = collision_model(problem.robot)
    margin = float(block.lb[0]) if len(block.lb) else 0.0
    limit = float(block.limit[0]) if len(block.limit) else 0.01
    from .planes import block_pairs

    active = block_pairs(block)
    out = DenseCollision()
    at_points = []  # (s, violated by an active pair)
    for q, s in zip(configurations, s_values):
        v_all = v_active = 0.0
        for pair, dist in self_distances(cm, problem.robot, q, screen=margin + 0.05).items():
            name = cm.pair_name(pair)
            viol = max(margin - dist, 0.0) / limit
            v_all = max(v_all, viol)
            if name in active:
                v_active = max(v_active, viol)
            elif viol > tol:
                out.too_close.add(name)
            if dist < out.minimum[0]:
                out.minimum = (dist, name, float(s))
        out.violations.append((v_all, float(s)))
        at_points.append((float(s), v_active > tol))
    # a violation at the block's own points means its linearization is stale (solve again about
    # this iterate); between points that hold, it is sampling (refinement points there)
    own = np.union1d(s_con, [])
    held = {round(s, 9): not bad for s, bad in at_points if np.any(np.abs(own - s) < 1e-9)}
    out.stale = not all(held.values()) if held else False
    for s, bad in at_points:
        if not bad or round(s, 9) in held:
            continue
        k = np.searchsorted(own, s)
        left, right = own[max(k - 1, 0)], own[min(k, len(own) - 1)]
        if held.get(round(left, 9), True) and held.get(round(right, 9), True):
            out.refine.append(s)
    return out


@dataclass
class DenseCollision:
    """violations: (worst relative violation over every pair, s) per dense point; refine: the
    points where an active pair is violated between points where the block holds (refinement
    points); stale: an active pair is violated where the block holds; too_close: pairs
    not in the block that came below their margin (they join it); minimum: (distance [m],
    pair, s)."""

    violations: list = field(default_factory=list)
    refine: list = field(default_factory=list)
    too_close: set = field(default_factory=set)
    minimum: tuple = (np.inf, None, None)
    stale: bool = False   # an active pair violated at a point where the block holds
