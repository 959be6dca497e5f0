"""Points and their groups: the points of the integration grid, the constraint grid, the `at:`
instants and the refinement points (shared where they coincide to 1e-9), grouped by what is
evaluated at them (`Group`), and what one point of a group evaluates (`_point_outputs`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ...core.cache import content_hash
from ...problem.build import MotionProblem
from ...problem.point import PointSymbols

_KEY = 1e-9


@dataclass
class Group:
    """Points sharing one per-point function. `rows` lists (block, offset, size) within g_k.

    `extra`: sorted names of the per-point blocks evaluated here only because these are refinement
    points of theirs (empty at constraint points, where every per-point block holds).
    `separate`: a group of one `Block.separate` block (kinematic rows in Functions of their own, so
    changing that block recompiles only them); its functions never evaluate the dynamics."""

    s: np.ndarray
    w: np.ndarray
    con: bool
    instant: float | None
    blocks: list
    endpoints: list
    extra: tuple = ()
    separate: bool = False
    n_g: int = 0
    rows: list = field(default_factory=list)
    off: tuple = ()  # names of the per-point blocks left out here: outside their `Block.window`

    @property
    def signature(self) -> tuple:
        """What is evaluated at the group's points: the key of its per-point Functions (a
        block's `key` tells apart two contents of a block of the same name)."""
        keys = tuple(b.key for b in self.blocks if b.key)
        if self.separate:
            return ("separate", self.blocks[0].name, keys)
        off = (("off",) + self.off,) if self.off else ()
        return (self.con, self.instant, self.extra) + ((keys,) if keys else ()) + off

    @property
    def n_params(self) -> int:
        """Per-point constants of the group's blocks (`Block.params`), after (c_r, friction)."""
        return sum(b.n_params for b in self.blocks)

    @property
    def n_aux(self) -> int:
        """Per-point decision variables of the group's own (separate blocks only)."""
        return sum(b.n_aux for b in self.blocks) if self.separate else 0

    def params(self) -> np.ndarray:
        """(n_params, N) the blocks' per-point constants at the group's points."""
        cols = [np.concatenate([np.asarray(b.params(float(s)), float).ravel()
                                for b in self.blocks if b.n_params] or [np.zeros(0)]) for s in self.s]
        return np.array(cols, float).T.reshape(self.n_params, len(self.s))


def trapezoid_weights(n: int) -> np.ndarray:
    w = np.full(n, 1.0 / (n - 1))
    w[0] = w[-1] = 0.5 / (n - 1)
    return w


def _point_key(s) -> float:
    """Points closer than 1e-9 in s are one point."""
    return round(float(s) / _KEY) * _KEY


def _points(problem: MotionProblem, s_int: np.ndarray, s_con: np.ndarray, extra_points: dict | None):
    """{point key: {"s", "w" (integration weight), "con", "inst", "extra" (names of the blocks
    refined there)}} of every grid, instant and refinement point (`make_groups`)."""
    terms = problem.terms
    instants = sorted({a for b in terms.blocks if b.at for a in b.at} | {e.s for e in terms.endpoints})
    w_int = trapezoid_weights(len(s_int))
    points: dict[float, dict] = {}
    key = _point_key

    def point(s):
        return points.setdefault(key(s), {"s": float(s), "w": 0.0, "con": False, "inst": None,
                                          "extra": set()})

    for s, w in zip(s_int, w_int):
        point(s)["w"] += w
    for s in s_con:
        point(s)["con"] = True
    for s in instants:
        point(s)["inst"] = float(s)
    per_point = [b.name for b in terms.blocks if b.at is None]
    extra_points = dict(extra_points or {})
    for b in terms.blocks:  # a block's own fixed grid (`Block.points`), beside refinement points
        if b.points and b.at is None:
            extra_points[b.name] = np.union1d(np.asarray(extra_points.get(b.name, []), float), b.points)
    for name, pts in extra_points.items():
        if name not in per_point:
            raise ValueError(f"refinement points for '{name}': not a constraint term evaluated at "
                             f"every constraint point (those are: {', '.join(per_point) or 'none'})")
        pts = np.atleast_1d(np.asarray(pts, float))
        if pts.size and (pts.min() < -_KEY or pts.max() > 1.0 + _KEY):
            raise ValueError(f"refinement points for '{name}' outside [0, 1]")
        for s in pts:
            point(min(max(float(s), 0.0), 1.0))["extra"].add(name)
    return points


def make_groups(problem: MotionProblem, s_int: np.ndarray, s_con: np.ndarray,
                extra_points: dict | None = None) -> list[Group]:
    """Groups of the points of the integration grid, the constraint grid, the `at:` instants and
    the refinement points. Per-point blocks (`at` None) hold at every constraint point; a block
    named in `extra_points` (block name -> s values) also holds at its own points, without the
    other blocks. A group's signature is (constraint point, instant, extra block names)."""
    terms = problem.terms
    points = _points(problem, s_int, s_con, extra_points)
    key = _point_key
    separate = {b.name: b for b in terms.blocks if b.separate}
    by_sig: dict = {}
    own: dict = {name: [] for name in separate}  # separate block -> its points
    windowed = [b for b in terms.blocks if b.at is None and not b.separate and b.window is not None]
    for p in sorted(points.values(), key=lambda p: p["s"]):
        for name in separate:
            if (p["con"] or name in p["extra"]) and separate[name].holds_at(p["s"]):
                own[name].append(p["s"])
        off = tuple(b.name for b in windowed if (p["con"] or b.name in p["extra"])
                    and not b.holds_at(p["s"]))
        extra = () if p["con"] else tuple(sorted(set(p["extra"]) - set(separate) - set(off)))
        if not (p["con"] or extra or p["inst"] is not None or p["w"]):
            continue  # a refinement point of separate blocks only
        sig = (p["con"], None if p["inst"] is None else key(p["inst"]), extra,
               off if p["con"] else ())
        by_sig.setdefault(sig, []).append(p)
    groups = []
    for (con, inst, extra, off), pts in by_sig.items():
        blocks = [b for b in terms.blocks if not b.separate and b.name not in off and (
                  (b.at is None and (con or b.name in extra))
                  or (inst is not None and b.at and any(abs(a - inst) < _KEY for a in b.at)))]
        endpoints = [e for e in terms.endpoints if inst is not None and abs(e.s - inst) < _KEY]
        groups.append(_with_rows(Group(s=np.array([p["s"] for p in pts]),
                                       w=np.array([p["w"] for p in pts]), con=con, instant=inst,
                                       blocks=blocks, endpoints=endpoints, extra=extra, off=off)))
    for name, pts in own.items():
        if pts:
            groups.append(_with_rows(Group(s=np.array(pts), w=np.zeros(len(pts)), con=False,
                                           instant=None, blocks=[separate[name]], endpoints=[],
                                           separate=True)))
    return groups


def _with_rows(g: Group) -> Group:
    off = 0
    for b in g.blocks:
        g.rows.append((b, off, len(b.lb)))
        off += len(b.lb)
    g.n_g = off
    return g


def _point_outputs(problem: MotionProblem, pt: PointSymbols, group: Group, w, pp, aux=None):
    """(objective contribution, constraint rows) at one point, as SX; `pp`: the group's per-point
    constants (each block with `n_params` reads its slice); `aux`: a separate block's own
    per-point variables (`Block.n_aux`)."""
    terms = problem.terms
    obj = ca.SX(0)
    if not group.separate:
        f_t = sum((it.weight * it.expr(pt) for it in terms.integrands if it.per_time), ca.SX(0))
        f_s = sum((it.weight * it.expr(pt) for it in terms.integrands if not it.per_time), ca.SX(0))
        obj = w * (pt.T * f_t + f_s)
    for e in group.endpoints:
        obj = obj + e.weight * e.expr(pt)
    rows, off = [], 0
    for b in group.blocks:
        if b.n_aux:
            rows.append(ca.vec(b.expr(pt, pp[off:off + b.n_params], aux)))
            off += b.n_params
        elif b.n_params:
            rows.append(ca.vec(b.expr(pt, pp[off:off + b.n_params])))
            off += b.n_params
        else:
            rows.append(ca.vec(b.expr(pt)))
    g = ca.vertcat(*rows) if rows else ca.SX(0, 1)
    return obj, g


def _tag(group: Group) -> str:
    """Stable Function name part of a group signature."""
    if group.separate:  # term names need not be C names: a digest of the signature
        return "sep_" + content_hash(*map(str, group.signature), length=10)
    at = "" if group.instant is None else "_at_" + f"{group.instant:.9f}".rstrip("0").rstrip(".").replace(".", "_")
    # refinement points of some blocks: a digest of their names (term names need not be C names)
    ref = "_ref_" + content_hash(*group.extra, length=10) if group.extra else ""
    keys = tuple(b.key for b in group.blocks if b.key)
    blocks = "_k_" + content_hash(str(keys), length=10) if keys else ""
    # blocks left out outside their windows (contact phases): a digest of their names
    off = "_off_" + content_hash(*group.off, length=10) if group.off else ""
    return ("con" if group.con else "int") + at + ref + blocks + off
