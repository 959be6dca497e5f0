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
from .distance import Witness, body_distances, body_witnesses

DEEP = 0.02             # m: a penetration deeper than this keeps an earlier side (Linearization)
THROUGH = 0.10          # m: a penetration deeper than this means one body went through the other
PARAMS_PER_PAIR = 4     # n (a's frame) and h_a, per pair and point


@dataclass
class Linearization:
    """Full configurations of the trajectory the constraint is linearized about, by s in [0, 1]
    (`configuration(s)`), with the per-point constants computed once per s."""

    robot: object
    configuration: object          # s -> full Pinocchio configuration
    samples: int = 41              # points along s where the active set is screened
    previous: "Linearization | None" = None  # the trajectory linearized about before this one
    newcomers: frozenset = frozenset()  # pairs not constrained when `previous` was solved
    _witness: dict = field(default_factory=dict)

    def witnesses(self, cm: CollisionModel, s: float, pairs) -> dict:
        """Pair -> Witness at s. A pair that was not constrained in the solve this trajectory
        comes from (`newcomers`) and penetrates here by more than DEEP keeps the side of the
        latest earlier linearization where it was farther apart: a solve that ran an arm through
        a thigh before the pair was active would otherwise get the penetration's normal, which
        may push the arm on through (measured on the box lift: the wrists 17 cm inside the thighs
        after the first stage, then the next stage diverged). Pairs that were constrained take
        their new witness (falling back for them too let the kick's arm into the pelvis)."""
        key = (round(float(s), 9), tuple(pairs))
        if key not in self._witness:
            found = body_witnesses(cm, self.robot, self.configuration(s), pairs)
            if self.previous is not None:
                deep = [p for p, w in found.items() if w.distance < -DEEP and p in self.newcomers]
                if deep:
                    before = self.previous.witnesses(cm, s, deep)
                    found.update({p: _side_of(before[p], found[p]) for p in deep
                                  if before[p].distance > found[p].distance})
            self._witness[key] = found
        return self._witness[key]

    def min_distances(self, cm: CollisionModel) -> dict:
        """Body pair -> minimum hull distance over `samples` points along s (screened)."""
        out = {p: np.inf for p in cm.pairs}
        for s in np.linspace(0.0, 1.0, self.samples):
            for p, d in body_distances(cm, self.robot, self.configuration(s)).items():
                out[p] = min(out[p], d)
        return out


def _side_of(before: Witness, now: Witness) -> Witness:
    """`now` with the separating direction of `before` (fixed in body a's frame, turned with a to
    its placement now), so the row pushes b back to the side it came from."""
    Ra_then, Ra_now = before.rotations[0], now.rotations[0]
    normal = Ra_now @ (Ra_then.T @ before.normal)
    return Witness(now.distance, normal, now.on_a, now.on_b, now.rotations)


def pair_params(cm: CollisionModel, witness, pair) -> np.ndarray:
    """(n_a, h_a) of one pair at one point: the witness normal in a's frame and a's support
    along it (over every vertex of a's hull)."""
    a, _ = pair
    A = cm.bodies[a]
    Ra, _ = witness.rotations
    n_a = Ra.T @ witness.normal
    h_a = float(np.max(A.vertices @ n_a))
    return np.concatenate([n_a, [h_a]])


def _root_placement(pt, fid):
    """(R, p) of frame `fid` in the root body's frame (the world for a fixed base)."""
    from ..dynamics import rnea as dyn

    if pt.floating:
        return dyn.frame_in_base(pt.tree, fid, pt.q)
    return pt.frame_placement(fid)


_SOFT_SUPPORT: dict = {}


def soft_support(cm: CollisionModel, b: int, beta: float, hull: bool = False) -> ca.Function:
    """c -> soft minimum of c . v over body b's support subset (its frame), as a Function of its
    own that the rows call (never inlined): their derivatives go through its 3 inputs, so a
    row's Hessian costs the kinematics plus one 3x3 block, not 64 vertices times the joints
    (benchmarks/collision_rows.py: 4 kick pairs' rows, Jacobian and Hessian in 30k
    instructions, against 99k inlined)."""
    vertices = cm.bodies[b].vertices if hull else cm.bodies[b].support_set
    key = (cm.robot, b, float(beta), vertices.tobytes())
    if key not in _SOFT_SUPPORT:
        from ..core.cache import content_hash

        c = ca.SX.sym("c", 3)
        x = ca.mtimes(ca.DM(vertices), c)
        m = ca.mmin(x)
        value = m - ca.log(ca.sum1(ca.exp(-beta * (x - m)))) / beta
        name = f"mo_support_{b}_{content_hash(*map(str, key[:3]), key[3], length=8)}"
        _SOFT_SUPPORT[key] = ca.Function(name, [c], [value], {"never_inline": True})
    return _SOFT_SUPPORT[key]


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


def body_frames(robot, cm: CollisionModel) -> dict:
    """Body index -> the Pinocchio frame of its joint (where its hull's vertices are given)."""
    return {k: int(robot.model.getFrameId(b.joint)) for k, b in enumerate(cm.bodies)}


def collision_block(spec: dict, ctx, path, linearization: Linearization | None = None,
                    forced=()):
    """The study's self_collision term as a Block (None: nothing to constrain, with why)."""
    from ..motion.rows import Block

    robot = ctx.robot
    cm = collision_model(robot)
    if cm is None or not cm.pairs:
        return None
    margin = float(spec.get("margin", 0.005))
    activation = float(spec.get("activation", 0.03))
    beta = 1.0 / float(spec.get("smoothing", 0.001))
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
                  curvature=bool(spec.get("curvature", True)),
                  key=content_hash(robot.name, *labels, f"{beta:.6g}", str(spec.get("curvature", True)),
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


def default_linearization(ctx) -> Linearization:
    """The straight line between the initial and final postures (what solve.default_guess
    interpolates), base from the support contact."""
    q0, qf = ctx.initial_q, ctx.final_q
    robot = ctx.robot

    def configuration(s):
        return support_configuration(robot, ctx.setup, (1 - s) * q0[robot.q_index] + s * qf[robot.q_index])

    return Linearization(robot, configuration)


def support_configuration(robot, setup, qj) -> np.ndarray:
    """Full configuration of joint values qj with the base holding the support contact still
    (closing legs solved), or the fixed-base configuration."""
    from ..physics.numeric import close_chains, support_base_state

    qj = np.asarray(qj, float)
    if not robot.floating_base or setup.support is None:
        return robot.configuration(qj)
    zero = np.zeros_like(qj)
    qj, _, _ = close_chains(robot, setup, qj, zero, zero)
    fid = robot.contacts[setup.support].frame_id
    q, _, _ = support_base_state(robot, fid, setup.support_placement, qj, zero, zero)
    return q


def solution_linearization(problem, sol, previous: Linearization | None = None) -> Linearization:
    """The trajectory of a solution (joints by spline, base from the support, legs closed)."""
    robot, setup = problem.robot, problem.setup

    def configuration(s):
        q, _, _ = sol.joints(np.array([float(s) * sol.T]))
        return support_configuration(robot, setup, q[0])

    return Linearization(robot, configuration, previous=previous)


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
        if spec.get("rows", "planes") == "planes":  # nothing to relinearize: only new pairs
            keep = tuple(block_pairs(blocks[old[0]])) if old else ()
            if not set(forced) - set(keep):
                continue  # no new pair: the same block (or none, when no pair was near)
            from ..motion.rows import _fine_points

            new = plane_block(spec, ctx, tuple(forced) + keep,
                              points=_fine_points(spec, _ConfigContext(problem), 1))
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
