"""The robot's self-collision geometry, derived once from its URDF collision shapes.

Every moving body (a joint of the reduced Pinocchio model, locked joints merged into their
parent) gets the convex hull of the vertices of all its collision shapes: meshes as loaded by
Pinocchio / coal (scale applied), boxes by their corners, cylinders and spheres by circumscribed
polygons (so the hull contains the shape). The optimizer's constraint and the numeric checks both
work on these hulls; a hull contains its meshes, so a clear hull means clear meshes.

Candidate pairs are the pairs of bodies that could collide: every pair, minus the same or
adjacent (parent-child) joints, minus the pairs the SRDF's `disable_collisions` lists, minus the
pairs already touching in the rest posture (reported in `excluded`, with their reason).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import UserError


@dataclass(frozen=True)
class Body:
    """One moving body: `joint` (name and id in the reduced model), the geometry objects it
    carries (`shapes`, GeometryModel indices) and `vertices` (k, 3) of their convex hull in the
    joint's frame; `center`, `radius`: a bounding sphere of the hull in that frame;
    `support_set`, `support_error`: the few hull vertices the optimizer's rows use in place of
    all of them, and by how much their support along any direction can exceed the hull's
    (`support_subset`)."""

    name: str
    joint: str
    joint_id: int
    shapes: tuple[int, ...]
    vertices: np.ndarray
    center: np.ndarray
    radius: float
    support_set: np.ndarray = field(default=None, repr=False, compare=False)
    support_error: float = 0.0


@dataclass(frozen=True)
class CollisionModel:
    """Bodies, candidate pairs (body index pairs, with the geometry-object pairs they cover)
    and the pairs left out with why. `geometry` is the reduced pinocchio.GeometryModel whose
    objects carry coal convex hulls (`hull_shapes`, one per geometry object) for the checks."""

    robot: str
    bodies: tuple[Body, ...]
    pairs: tuple[tuple[int, int], ...]
    shape_pairs: dict            # body pair -> tuple of (geometry object a, geometry object b)
    rest_distance: dict          # body pair -> hull distance at the rest posture [m]
    excluded: dict               # reason -> list of (body name, body name)
    rest_posture: str
    geometry: object = field(repr=False, compare=False)
    hull_shapes: tuple = field(repr=False, compare=False)   # per geometry object, joint frame
    body_hulls: tuple = field(repr=False, compare=False)    # per body, joint frame

    def body_index(self, name: str) -> int:
        for k, b in enumerate(self.bodies):
            if name in (b.name, b.joint):
                return k
        raise KeyError(name)

    def pair_name(self, pair) -> str:
        a, b = pair
        return f"{self.bodies[a].name}|{self.bodies[b].name}"


_CACHE: dict = {}


def collision_model(robot) -> CollisionModel | None:
    """The robot's collision model (None when its URDF has no collision shapes), built once per
    robot model object (about 0.5 s for Talos: geometry loading and hulls)."""
    # the geometry depends on the URDF, the locked joints and the rest posture, not on masses or
    # frames a carried object adds to a copy of the model; the SRDF disables pairs
    key = (str(robot.urdf), str(robot.srdf), tuple(sorted(robot.locked_joints.items())),
           robot.floating_base, robot.model.njoints)
    if key not in _CACHE:
        _CACHE[key] = _build(robot)
    return _CACHE[key]


def _reduced_geometry(robot):
    """(reduced pinocchio model, its collision GeometryModel) built from the URDF, with the
    robot's locked joints, so joint names match `robot.model`."""
    import pinocchio as pin

    root = pin.JointModelFreeFlyer() if robot.floating_base else None
    full = pin.buildModelFromUrdf(str(robot.urdf), root) if root is not None else \
        pin.buildModelFromUrdf(str(robot.urdf))
    try:
        geom = pin.buildGeomFromUrdf(full, str(robot.urdf), pin.GeometryType.COLLISION,
                                     package_dirs=[str(p) for p in robot.package_dirs])
    except (RuntimeError, ValueError, OSError) as exc:
        raise UserError(f"cannot load the collision shapes of robot '{robot.name}': {exc}",
                        source=str(robot.urdf)) from None
    if not robot.locked_joints:
        return full, geom
    q = pin.neutral(full)
    ids = []
    for name, value in robot.locked_joints.items():
        jid = full.getJointId(name)
        q[full.joints[jid].idx_q] = value
        ids.append(jid)
    reduced, geoms = pin.buildReducedModel(full, [geom], ids, q)
    return reduced, geoms[0]


def _shape_vertices(obj) -> np.ndarray:
    """(k, 3) points whose convex hull contains the shape, in its parent joint's frame."""
    import coal

    g = obj.geometry
    if isinstance(g, coal.BVHModelBase):
        g.buildConvexRepresentation(False)
        V = np.array(g.convex.points(), float)
    elif isinstance(g, coal.Box):
        h = np.asarray(g.halfSide, float)
        V = np.array([[sx * h[0], sy * h[1], sz * h[2]]
                      for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    elif isinstance(g, (coal.Cylinder, coal.Capsule)):
        n = 24
        ring = _circumscribed_polygon(g.radius, n)
        cap = g.radius if isinstance(g, coal.Capsule) else 0.0
        z = g.halfLength + cap
        V = np.vstack([np.c_[ring, np.full(n, -z)], np.c_[ring, np.full(n, z)]])
    elif isinstance(g, coal.Sphere):
        r = g.radius / np.cos(np.pi / 8) ** 2  # the octahedral-ish polytope of 3 rings contains it
        ring = _circumscribed_polygon(r, 16)
        V = np.vstack([np.c_[ring, np.zeros(16)], [[0, 0, r], [0, 0, -r]],
                       np.c_[0.75 * ring, np.full(16, 0.75 * r)], np.c_[0.75 * ring, np.full(16, -0.75 * r)]])
    else:
        raise UserError(f"collision shape '{obj.name}' ({type(g).__name__}) is not supported "
                        "(meshes, boxes, cylinders, capsules and spheres are)")
    M = obj.placement
    return V @ M.rotation.T + M.translation


def _circumscribed_polygon(radius: float, n: int) -> np.ndarray:
    """(n, 2) vertices of the regular n-gon whose inscribed circle has `radius`."""
    ang = np.arange(n) * 2 * np.pi / n
    r = radius / np.cos(np.pi / n)
    return np.c_[r * np.cos(ang), r * np.sin(ang)]


def hull_vertices(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of `points` (k, 3) (coal's qhull: no scipy import)."""
    points = np.asarray(points, float)
    if len(points) < 5:
        return points
    try:
        return np.array(coal_convex(points).points(), float)
    except Exception:  # degenerate (flat) point sets: keep them all
        return points


def coal_convex(vertices: np.ndarray):
    """A coal convex shape of the hull of `vertices`."""
    import coal

    v = coal.StdVec_Vec3s()
    for p in np.asarray(vertices, float):
        v.append(p)
    return coal.Convex.convexHull(v, False, "")


def _rest_posture(robot) -> tuple[str, np.ndarray]:
    import pinocchio as pin

    if robot.postures:
        name = "half_sitting" if "half_sitting" in robot.postures else next(iter(robot.postures))
        return name, robot.postures[name]
    return "neutral", pin.neutral(robot.model)


def _build(robot) -> CollisionModel | None:
    import pinocchio as pin

    reduced, geom = _reduced_geometry(robot)
    if not len(geom.geometryObjects):
        return None
    model = robot.model
    if list(reduced.names) != list(model.names):
        raise UserError(f"the collision geometry of robot '{robot.name}' was built on joints "
                        f"{list(reduced.names)[:3]}..., not the robot model's", source=str(robot.urdf))
    by_joint: dict[str, list[int]] = {}
    for k, obj in enumerate(geom.geometryObjects):
        by_joint.setdefault(reduced.names[obj.parentJoint], []).append(k)
    bodies = []
    for jname, shapes in by_joint.items():
        if not model.existJointName(jname):
            raise UserError(f"collision shape on joint '{jname}', which robot '{robot.name}' "
                            "does not have", source=str(robot.urdf))
        V = hull_vertices(np.vstack([_shape_vertices(geom.geometryObjects[k]) for k in shapes]))
        center = 0.5 * (V.min(0) + V.max(0))
        link = reduced.frames[geom.geometryObjects[shapes[0]].parentFrame].name
        subset, error = cached_support_subset(V)
        bodies.append(Body(name=link, joint=jname, joint_id=int(model.getJointId(jname)),
                           shapes=tuple(shapes), vertices=V, center=center,
                           radius=float(np.max(np.linalg.norm(V - center, axis=1))),
                           support_set=subset, support_error=error))

    # geometry-object pairs: all, minus the SRDF's, minus same or adjacent joints
    geom.addAllCollisionPairs()
    if robot.srdf is not None:
        pin.removeCollisionPairs(reduced, geom, str(robot.srdf))
    kept_objects = {(cp.first, cp.second) for cp in geom.collisionPairs}

    excluded = {"adjacent": [], "srdf": [], "touching at rest": []}
    shape_pairs: dict = {}
    for a in range(len(bodies)):
        for b in range(a + 1, len(bodies)):
            ja, jb = bodies[a].joint_id, bodies[b].joint_id
            names = (bodies[a].name, bodies[b].name)
            if model.parents[ja] == jb or model.parents[jb] == ja:
                excluded["adjacent"].append(names)
                continue
            objs = tuple(sorted((min(i, j), max(i, j)) for i in bodies[a].shapes for j in bodies[b].shapes
                                if (min(i, j), max(i, j)) in kept_objects))
            if not objs:
                excluded["srdf"].append(names)
                continue
            shape_pairs[(a, b)] = objs

    hulls = tuple(coal_convex(_shape_vertices(obj)) for obj in geom.geometryObjects)
    rest_name, q_rest = _rest_posture(robot)
    from .distance import shape_pair_distances

    rest = shape_pair_distances(robot, geom, hulls, shape_pairs, q_rest)
    pairs, rest_distance = [], {}
    for pair, d in rest.items():
        if d <= 0.0:
            excluded["touching at rest"].append((bodies[pair[0]].name, bodies[pair[1]].name))
            shape_pairs.pop(pair)
            continue
        pairs.append(pair)
        rest_distance[pair] = d
    return CollisionModel(robot=robot.name, bodies=tuple(bodies), pairs=tuple(sorted(pairs)),
                          shape_pairs=shape_pairs, rest_distance=rest_distance, excluded=excluded,
                          rest_posture=rest_name, geometry=geom, hull_shapes=hulls,
                          body_hulls=tuple(coal_convex(b.vertices) for b in bodies))


SUPPORT_TOLERANCE = 0.001   # m: the largest support error a body's vertex subset may keep
SUPPORT_MAX = 64            # vertices at most in a body's subset
SUPPORT_DIRECTIONS = 6000   # directions the subset is chosen and its error measured on
SUPPORT_SAFETY = 1e-4       # m added to the measured error (what a finer search could still find)


def sphere_directions(n: int) -> np.ndarray:
    """n unit vectors spread evenly over the sphere (Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0 ** 0.5) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _lowest(D: np.ndarray, V: np.ndarray) -> np.ndarray:
    """min_v d.v for each row d of D (in chunks: D @ V.T can be large)."""
    return np.concatenate([(D[i:i + 2000] @ V.T).min(axis=1) for i in range(0, len(D), 2000)])


def support_subset(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """A few vertices S of a hull and its error e = max_d (min_S d.v - min_hull d.v) over unit
    directions d, so that min_S d.v - e is a lower bound of the hull's lowest point along any d,
    whatever the body's orientation: a separating-plane row over S less e never overestimates
    the gap (a fixed choice of the vertices nearest along the plane's normal at the
    linearization did, by 12 cm on the friction-off kick's forearm once it had turned).

    Greedy: start from the lowest vertices along the 26 axis and diagonal directions, then add
    the lowest vertex along the lattice direction where S is worst, until the error is below
    SUPPORT_TOLERANCE / 2 or S has SUPPORT_MAX vertices. e: the error's maximum on the lattice,
    climbed from the 64 worst lattice directions by shrinking random searches, plus
    SUPPORT_SAFETY."""
    V = np.asarray(vertices, float)
    D = sphere_directions(SUPPORT_DIRECTIONS)
    truth = _lowest(D, V)
    seeds = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                      if (i, j, k) != (0, 0, 0)], float)
    chosen = list(dict.fromkeys(int(np.argmin(V @ d)) for d in seeds))
    best = (D @ V[chosen].T).min(axis=1)
    while len(chosen) < min(SUPPORT_MAX, len(V)):
        err = best - truth
        worst = int(np.argmax(err))
        if err[worst] <= SUPPORT_TOLERANCE * 0.5:
            break
        k = int(np.argmin(V @ D[worst]))
        chosen.append(k)
        best = np.minimum(best, D @ V[k])
    S = V[chosen].copy()
    err = best - truth

    def error(dirs):
        return (dirs @ S.T).min(axis=1) - (dirs @ V.T).min(axis=1)

    rng = np.random.default_rng(0)
    current = D[np.argsort(err)[-64:]]
    values = err[np.argsort(err)[-64:]]
    radius = 2.0 * np.sqrt(4.0 * np.pi / SUPPORT_DIRECTIONS)
    for _ in range(10):                       # hill climbing with a shrinking radius
        trial = current[:, None, :] + radius * rng.normal(size=(len(current), 24, 3))
        trial = (trial / np.linalg.norm(trial, axis=2, keepdims=True)).reshape(-1, 3)
        tv = error(trial).reshape(len(current), 24)
        k = np.argmax(tv, axis=1)
        better = tv[np.arange(len(current)), k] > values
        current[better] = trial.reshape(len(current), 24, 3)[np.arange(len(current)), k][better]
        values = np.maximum(values, tv[np.arange(len(current)), k])
        radius *= 0.6
    return S, max(float(err.max()), float(values.max()), 0.0) + SUPPORT_SAFETY


def cached_support_subset(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """`support_subset`, kept in the per-user cache by the hull's content (0.1 s per body to
    compute: 3 s for Talos at every process start otherwise)."""
    from ..core.atomic import atomic_path
    from ..core.cache import cache_dir, content_hash

    V = np.ascontiguousarray(vertices, dtype=float)
    key = content_hash(V.tobytes(), f"{SUPPORT_TOLERANCE}|{SUPPORT_MAX}|{SUPPORT_DIRECTIONS}|"
                       f"{SUPPORT_SAFETY}|v1")
    path = cache_dir("geometry") / f"support-{key}.npz"
    try:
        with np.load(path, allow_pickle=False) as z:
            subset, error = z["subset"].copy(), float(z["error"])
        if subset.ndim == 2 and subset.shape[1] == 3 and np.isfinite(error) and error >= 0:
            return subset, error
    except Exception:  # noqa: BLE001 - a missing or damaged entry is computed again
        pass
    subset, error = support_subset(V)
    try:
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, subset=subset, error=np.array(error))
    except (OSError, UserError):
        pass  # a read-only or full cache costs the computation, nothing else
    return subset, error
