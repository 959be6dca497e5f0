"""The self-collision rows with separating planes as decision variables: one structure for the
whole optimization.

For a pair of bodies (a, b) each constraint point has its own separating direction n (a's
frame, |n| <= 1), three variables of the NLP. The rows

    soft_min_{v in hull b} n . (aMb(q) v) - soft_max_{u in hull a} n . u >= margin
    n . n                                                                <= 1

say that the hulls are at least `margin` apart along n (the soft minimum and maximum over every
hull vertex never overstate the gap, and understate it by at most log(vertices) x
`PLANE_SMOOTHING`, much less where one vertex is extreme; |n| <= 1 makes the gap along n a lower
bound of the distance). The hulls' own vertices, not the support subsets of the linearized
rows: with a variable normal both sides would pay a subset's error (up to 7.8 mm per body), and a
subset's soft extreme costs about as much code as the hull's (one Function of 3 inputs per body).
Nothing in the rows depends on the iterate: no linearization,
no constants refreshed between solves, so a friction stage, the next one and a refinement round
solve the same rows (the linearized rows of `constraint.py` changed between solves and sent the
path elsewhere; docs/performance.md). The plane is free to turn with the bodies, so the rows are
exact at the optimum (n the closest points' normal); for fixed placements the gap is concave in n
(a minimum of linear functions less a maximum of them), so the rows are convex in the variables
they add, without the reverse-convex curvature of distances between sphere centres. (A plane
offset as a fourth variable, with a row per side, left IPOPT a degenerate direction: the first
friction stage of the kick was at 555 J with 0.2 m violations after 60 iterations.)

The pairs are chosen once, before the first solve: those within `margin + activation` somewhere
along the straight-line guess (and pairs a check adds by name). Start values of the planes come
from coal's closest points at the guess (`plane_start`), a start, not a constant of the rows.
"""

from __future__ import annotations

import numpy as np

from .collision_model import collision_model
from .options import collision_option
from .hull_support import _root_placement, body_frames, soft_support
from .trajectory import default_linearization
from .distance import body_witnesses

VARS_PER_PAIR = 3    # n (a's frame), per pair and point
ROWS_PER_PAIR = 2    # the gap along n, |n| <= 1
# m: the soft minimum over a hull's vertices is below the true one by at most log(k) times this,
# k the vertices within a few smoothings of the minimum (one vertex: ~0; a flat face of 50: 4 mm).
# 0.1 mm made the soft extremes nearly piecewise linear in n and the kick's first stage stalled
PLANE_SMOOTHING = 1e-3


def plane_rows(pt, cm, pairs, frames, aux, beta: float):
    """SX column of the pairs' rows at a point, `aux` their planes' normals."""
    import casadi as ca

    rows = []
    for k, (a, b) in enumerate(pairs):
        v = aux[k * VARS_PER_PAIR:(k + 1) * VARS_PER_PAIR]
        n = v[0:3]
        Ra, pa = _root_placement(pt, frames[a])
        Rb, pb = _root_placement(pt, frames[b])
        R = ca.mtimes(Ra.T, Rb)
        p = ca.mtimes(Ra.T, pb - pa)
        lowest_b = soft_support(cm, b, beta, hull=True)(ca.mtimes(R.T, n)) + ca.dot(n, p)
        highest_a = -soft_support(cm, a, beta, hull=True)(-n)
        rows += [lowest_b - highest_a, ca.dot(n, n)]
    return ca.vertcat(*rows) if rows else ca.SX(0, 1)


def plane_start(cm, robot, setup, pairs, solution, s_values) -> np.ndarray:
    """(len(s), 3 per pair) start normals at a solution: coal's closest-point normal in a's
    frame."""
    from .trajectory import support_configuration

    out = np.zeros((len(s_values), VARS_PER_PAIR * len(pairs)))
    for k, s in enumerate(s_values):
        q, _, _ = solution.joints(np.array([float(s) * solution.T]))
        witnesses = body_witnesses(cm, robot, support_configuration(robot, setup, q[0]), pairs)
        for j, pair in enumerate(pairs):
            out[k, VARS_PER_PAIR * j:VARS_PER_PAIR * (j + 1)] = _start_plane(cm, pair, witnesses[pair])
    return out


def _start_plane(cm, pair, w) -> np.ndarray:
    Ra, _ = w.rotations
    n = Ra.T @ w.normal
    return n / max(np.linalg.norm(n), 1e-12)


def chosen_pairs(cm, linearization, margin: float, activation: float, forced=()) -> list:
    """The pairs with rows: within margin + activation along `linearization`'s trajectory, and
    the pairs named in `forced` (a dense check found them too close)."""
    near = linearization.min_distances(cm)
    names = {cm.pair_name(p): p for p in cm.pairs}
    return sorted({p for p, d in near.items() if d < margin + activation}
                  | {names[n] for n in forced if n in names})


def plane_block(spec: dict, ctx, forced=(), points=()):
    """The study's self_collision term with plane variables, as a Block (None: no pair);
    `points`: a fixed finer grid the rows also hold on."""
    from ..core.cache import content_hash
    from ..motion.rows import Block

    robot = ctx.robot
    cm = collision_model(robot)
    if cm is None or not cm.pairs:
        return None
    margin = float(collision_option(spec, "margin"))
    activation = float(collision_option(spec, "activation"))
    beta = 1.0 / PLANE_SMOOTHING
    pairs = chosen_pairs(cm, default_linearization(ctx), margin, activation, forced)
    if not pairs:
        return None
    frames = body_frames(robot, cm)
    names = [cm.pair_name(p) for p in pairs]
    labels = tuple(f"{name}:{side}" for name in names for side in ("gap", "unit"))
    n_rows = ROWS_PER_PAIR * len(pairs)
    lb = np.tile([margin, -np.inf], len(pairs))
    ub = np.tile([np.inf, 1.0], len(pairs))
    limit = np.tile([max(margin, 0.01), 1.0], len(pairs))
    setup = ctx.setup

    def expr(pt, pp, aux):
        return plane_rows(pt, cm, pairs, frames, aux, beta)

    def start(solution, s_values):
        return plane_start(cm, robot, setup, pairs, solution, s_values)

    key = content_hash(robot.name, *names, f"{beta:.6g}", str(collision_option(spec, "curvature")),
                       *(cm.bodies[q].vertices.tobytes() for p in pairs for q in p), "planes-hulls",
                       length=12)
    assert len(lb) == n_rows
    return Block(name=spec.get("name") or "self_collision", family="self_collision", expr=expr,
                 lb=lb, ub=ub, limit=limit, labels=labels, separate=True,
                 curvature=bool(collision_option(spec, "curvature")), key=key,
                 points=tuple(points),
                 n_aux=VARS_PER_PAIR * len(pairs),
                 aux_lb=np.full(VARS_PER_PAIR * len(pairs), -1.0),
                 aux_ub=np.full(VARS_PER_PAIR * len(pairs), 1.0), aux_init=start,
                 aux_names=tuple(f"{name}:n{axis}" for name in names for axis in "xyz"))


def block_pairs(block) -> set:
    """Pair names a self_collision block constrains (plane rows are labelled pair:side)."""
    return {label.rsplit(":", 1)[0] for label in block.labels}
