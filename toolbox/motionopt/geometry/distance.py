"""Signed distances between the robot's collision hulls, with coal: the numeric truth.

Used by the collision model (pairs touching at rest), by the optimizer's linearization (normals
and support vertices at the last iterate), by the dense check and by post-processing (the
minimum signed distance over a sampled motion, its pair and time). Every call makes its own
Pinocchio data: nothing numeric is shared between evaluations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def joint_placements(robot, q_full: np.ndarray) -> list:
    """World placement (pinocchio.SE3) of every joint of `robot.model` at configuration q_full."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.asarray(q_full, float))
    return [data.oMi[j].copy() for j in range(robot.model.njoints)]


def _distance(shape_a, Ma, shape_b, Mb):
    """(signed distance, normal from a to b, nearest point on a, on b), world."""
    import coal

    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()
    d = coal.distance(shape_a, Ma, shape_b, Mb, req, res)
    return float(d), np.array(res.normal), np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())


def shape_pair_distances(robot, geom, hulls, shape_pairs: dict, q_full, below: float = np.inf) -> dict:
    """Body pair -> minimum signed distance over its geometry-object pairs (hulls of each
    shape). With `below`, pairs whose bounding spheres are farther apart than that get the
    spheres' lower bound instead of an exact distance (cheap screening)."""
    oMi = joint_placements(robot, q_full)
    out = {}
    for pair, objs in shape_pairs.items():
        best = np.inf
        for a, b in objs:
            Ma, Mb = oMi[_shape_joint(geom, a)], oMi[_shape_joint(geom, b)]
            if np.isfinite(below):
                ra, ca_ = _sphere(hulls[a])
                rb, cb = _sphere(hulls[b])
                gap = np.linalg.norm(Ma.act(ca_) - Mb.act(cb)) - ra - rb
                if gap > below:
                    best = min(best, gap)
                    continue
            best = min(best, _distance(hulls[a], Ma, hulls[b], Mb)[0])
        out[pair] = best
    return out


_SPHERES: dict = {}


def _sphere(shape):
    """(radius, centre) of a bounding sphere of a coal convex shape (its vertices' box centre)."""
    key = id(shape)
    hit = _SPHERES.get(key)
    if hit is None or hit[0] is not shape:
        V = np.array(shape.points(), float)
        c = 0.5 * (V.min(0) + V.max(0))
        hit = (shape, float(np.max(np.linalg.norm(V - c, axis=1))), c)
        _SPHERES[key] = hit
    return hit[1], hit[2]


@dataclass(frozen=True)
class Witness:
    """Closest points of two body hulls: signed `distance` [m], unit `normal` (world, from body
    a to body b), nearest points `on_a`, `on_b` (world)."""

    distance: float
    normal: np.ndarray
    on_a: np.ndarray
    on_b: np.ndarray
    rotations: tuple = ()   # (R_a, R_b): the bodies' world rotations at that configuration


def body_witnesses(cm, robot, q_full, pairs) -> dict:
    """Body pair -> Witness of the two body hulls at q_full."""
    oMi = joint_placements(robot, q_full)
    out = {}
    for a, b in pairs:
        A, B = cm.bodies[a], cm.bodies[b]
        d, n, pa, pb = _distance(cm.body_hulls[a], oMi[A.joint_id], cm.body_hulls[b], oMi[B.joint_id])
        norm = np.linalg.norm(n)
        if norm < 1e-12:  # coincident closest points: the direction between the hull centres
            n = oMi[B.joint_id].act(B.center) - oMi[A.joint_id].act(A.center)
            norm = max(np.linalg.norm(n), 1e-12)
        out[(a, b)] = Witness(d, n / norm, pa, pb,
                              (oMi[A.joint_id].rotation.copy(), oMi[B.joint_id].rotation.copy()))
    return out


def body_distances(cm, robot, q_full, pairs=None) -> dict:
    """Body pair -> signed distance of the two body hulls, screened by bounding spheres
    (pairs farther than 0.2 m apart get the spheres' lower bound)."""
    oMi = joint_placements(robot, q_full)
    _, _, gap = _sphere_gaps(cm, oMi)
    gaps = dict(zip(cm.pairs, gap))
    out = {}
    for a, b in (cm.pairs if pairs is None else pairs):
        g = float(gaps[(a, b)])
        out[(a, b)] = g if g > 0.2 else _distance(cm.body_hulls[a], oMi[cm.bodies[a].joint_id],
                                                  cm.body_hulls[b], oMi[cm.bodies[b].joint_id])[0]
    return out


@dataclass(frozen=True)
class SelfDistance:
    """The worst self distance of a sampled motion: minimum signed distance [m] over the
    candidate pairs' shapes and the samples, its body pair (names) and time [s]; `per_pair`:
    body pair name -> its minimum; `colliding`: pair names whose minimum is negative."""

    minimum: float
    pair: str | None
    time: float | None
    per_pair: dict
    samples: int

    @property
    def colliding(self) -> list:
        return sorted(k for k, v in self.per_pair.items() if v < 0)

    def as_dict(self) -> dict:
        return {"min_self_distance": self.minimum, "pair": self.pair, "time": self.time,
                "samples": self.samples, "colliding_pairs": self.colliding}


def self_distances(cm, robot, q_full, screen: float = 0.05) -> dict:
    """Body pair -> signed distance [m] at one configuration: the minimum over the pair's
    geometry objects' own hulls where the body hulls are within `screen`, else a lower bound
    (the bounding spheres' or the body hulls' distance, which contain the shapes)."""
    oMi = joint_placements(robot, q_full)
    geom, hulls = cm.geometry, cm.hull_shapes
    a_idx, b_idx, gap = _sphere_gaps(cm, oMi)
    out = {}
    for k, pair in enumerate(cm.pairs):
        d = float(gap[k])
        if d <= screen:
            a, b = pair
            Ma, Mb = oMi[cm.bodies[a].joint_id], oMi[cm.bodies[b].joint_id]
            d = _distance(cm.body_hulls[a], Ma, cm.body_hulls[b], Mb)[0]
            if d <= screen:  # the body hull is close: the shapes' own hulls decide
                d = min(_distance(hulls[i], oMi[_shape_joint(geom, i)],
                                  hulls[j], oMi[_shape_joint(geom, j)])[0]
                        for i, j in cm.shape_pairs[pair])
        out[pair] = float(d)
    return out


def _sphere_gaps(cm, oMi):
    """Bounding-sphere gaps of every candidate pair at once (lower bounds of their distances)."""
    centres = np.array([oMi[b.joint_id].act(b.center) for b in cm.bodies])
    radii = np.array([b.radius for b in cm.bodies])
    a = np.array([p[0] for p in cm.pairs], int)
    b = np.array([p[1] for p in cm.pairs], int)
    return a, b, np.linalg.norm(centres[a] - centres[b], axis=1) - radii[a] - radii[b]


def trajectory_self_distance(cm, robot, configurations: np.ndarray, times: np.ndarray,
                             screen: float = 0.05) -> SelfDistance:
    """Minimum signed distance between the candidate pairs' collision hulls (each geometry
    object's own hull) over the full configurations (N, nq) at `times` (N,)."""
    per_pair = {cm.pair_name(p): np.inf for p in cm.pairs}
    worst, worst_pair, worst_t = np.inf, None, None
    for q, t in zip(np.asarray(configurations, float), np.asarray(times, float)):
        for pair, d in self_distances(cm, robot, q, screen).items():
            name = cm.pair_name(pair)
            per_pair[name] = min(per_pair[name], d)
            if d < worst:
                worst, worst_pair, worst_t = d, name, float(t)
    return SelfDistance(float(worst), worst_pair, worst_t, per_pair, len(times))


def _shape_joint(geom, k) -> int:
    """Joint id of a geometry object (the collision model checks the ids match robot.model)."""
    return int(geom.geometryObjects[k].parentJoint)
