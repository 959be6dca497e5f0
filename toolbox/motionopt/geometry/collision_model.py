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
from pathlib import Path

import numpy as np

from ..errors import UserError


@dataclass(frozen=True)
class Body:
    """One moving body: `joint` (name and id in the reduced model), the geometry objects it
    carries (`shapes`, GeometryModel indices) and `vertices` (k, 3) of their convex hull in the
    joint's frame; `center`, `radius`: a bounding sphere of the hull in that frame."""

    name: str
    joint: str
    joint_id: int
    shapes: tuple[int, ...]
    vertices: np.ndarray
    center: np.ndarray
    radius: float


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
    # frames a carried object adds to a copy of the model
    key = (str(robot.urdf), tuple(sorted(robot.locked_joints.items())), robot.floating_base,
           robot.model.njoints)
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


def _srdf_path(robot) -> Path | None:
    """The SRDF robot.yaml names (its `srdf` entry, resolved like the loader does)."""
    from ..yamlio import load_yaml
    from .. model.loader import _resolve_source

    doc = load_yaml(Path(robot.source) / "robot.yaml", what="robot file")
    spec = doc.data or {}
    if "srdf" not in spec:
        return None
    return _resolve_source(doc, ("srdf",), spec["srdf"], Path(robot.source))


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
        bodies.append(Body(name=link, joint=jname, joint_id=int(model.getJointId(jname)),
                           shapes=tuple(shapes), vertices=V, center=center,
                           radius=float(np.max(np.linalg.norm(V - center, axis=1)))))

    # geometry-object pairs: all, minus the SRDF's, minus same or adjacent joints
    geom.addAllCollisionPairs()
    srdf = _srdf_path(robot)
    if srdf is not None:
        pin.removeCollisionPairs(reduced, geom, str(srdf))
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
