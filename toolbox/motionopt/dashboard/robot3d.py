"""The robot's visual geometry and its poses along a motion, by Pinocchio (no rerun here).

Why Pinocchio rather than rerun's URDF data loader: the motionopt model is the *reduced* model
(locked joints at their locked values, e.g. mini_biped's gripper at 0.1) on a free-flyer base, and
the motion's kinematics must be exactly the ones the physics used. Pinocchio's geometry model,
built from the URDF against that reduced model, gives each visual's world pose by the same forward
kinematics; its mesh loader has already applied the URDF mesh scale (including Talos' mirrored
right-side meshes) and resolves `package://` URIs through the robot's package folders. The
dashboard then logs plain triangle meshes and primitives with one transform column per visual,
which 0.41 renders offline without depending on the loader's package lookup or frame naming.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import UserError
from ..model.robot import RobotModel
from ..motion.reference import Reference


@dataclass(frozen=True)
class VisualShape:
    """One visual of the robot, in its own geometry frame.

    kind: "mesh" (vertices (V, 3) float32, triangles (T, 3) uint32, normals (V, 3) float32),
    "box" (half_sizes (3,)), "cylinder" / "capsule" (radius, length along z, centred),
    "sphere" (radius). color: (4,) RGBA in [0, 1] from the URDF material.
    """

    name: str
    link: str
    index: int
    kind: str
    color: tuple[float, float, float, float]
    vertices: np.ndarray | None = None
    triangles: np.ndarray | None = None
    normals: np.ndarray | None = None
    half_sizes: np.ndarray | None = None
    radius: float = 0.0
    length: float = 0.0


@dataclass(frozen=True)
class RobotVisual:
    """The visual shapes of a robot and the Pinocchio geometry model that places them."""

    shapes: tuple[VisualShape, ...]
    skipped: tuple[str, ...]
    geometry_model: object  # pinocchio.GeometryModel


_VISUAL_CACHE: dict[tuple, RobotVisual] = {}


def _package_dirs(robot: RobotModel) -> list[str]:
    # The robot's own package folders first, then every folder above the URDF, so that
    # package://<pkg>/... resolves whichever ancestor holds <pkg> (example-robot-data's URIs name
    # the distribution folder, one level above the ROS package the robot file declares).
    dirs = [str(d) for d in robot.package_dirs]
    dirs += [str(p) for p in robot.urdf.parents if str(p) not in dirs]
    return dirs


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(V, 3) unit vertex normals: area-weighted sum of the adjacent faces' normals."""
    v = np.asarray(vertices, float)
    tri = np.asarray(triangles, int)
    face = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, tri[:, k], face)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return (normals / np.where(norm > 0, norm, 1.0)).astype(np.float32)


def _shape(index: int, obj, link: str) -> VisualShape | None:
    geom = obj.geometry
    color = tuple(float(c) for c in np.asarray(obj.meshColor, float)[:4])
    cls = type(geom).__name__
    common = dict(name=obj.name, link=link, index=index, color=color)
    if hasattr(geom, "num_tris") and hasattr(geom, "vertices"):
        vertices = np.asarray(geom.vertices(), dtype=np.float32)
        n = int(geom.num_tris)
        tris = np.empty((n, 3), dtype=np.uint32)
        for i in range(n):
            tri = geom.tri_indices(i)
            tris[i] = (tri[0], tri[1], tri[2])
        # The loader applied the URDF scale to the vertices; a mirroring scale (odd number of
        # negative factors) reverses the triangles' winding, which we restore.
        if np.prod(np.sign(np.asarray(obj.meshScale, float))) < 0:
            tris = tris[:, [0, 2, 1]]
        return VisualShape(kind="mesh", vertices=vertices, triangles=tris,
                           normals=vertex_normals(vertices, tris), **common)
    if cls == "Box":
        return VisualShape(kind="box", half_sizes=np.asarray(geom.halfSide, float), **common)
    if cls == "Cylinder":
        return VisualShape(kind="cylinder", radius=float(geom.radius),
                           length=2.0 * float(geom.halfLength), **common)
    if cls == "Capsule":
        return VisualShape(kind="capsule", radius=float(geom.radius),
                           length=2.0 * float(geom.halfLength), **common)
    if cls == "Sphere":
        return VisualShape(kind="sphere", radius=float(geom.radius), **common)
    return None


def load_visual(robot: RobotModel) -> RobotVisual:
    """Visual shapes of `robot` from its URDF (cached per URDF and model)."""
    import pinocchio as pin

    key = (str(robot.urdf), robot.name, id(robot.model), robot.package_dirs)
    if key in _VISUAL_CACHE:
        return _VISUAL_CACHE[key]
    try:
        gmodel = pin.buildGeomFromUrdf(robot.model, str(robot.urdf), pin.VISUAL,
                                       package_dirs=_package_dirs(robot))
    except (ValueError, RuntimeError) as exc:
        raise UserError(f"cannot load the robot's visual meshes: {exc}",
                        source=str(robot.urdf)) from None
    shapes, skipped = [], []
    for i, obj in enumerate(gmodel.geometryObjects):
        link = robot.model.frames[obj.parentFrame].name if obj.parentFrame < len(robot.model.frames) \
            else robot.model.names[obj.parentJoint]
        shape = _shape(i, obj, link)
        if shape is None:
            skipped.append(f"{obj.name} ({type(obj.geometry).__name__})")
        else:
            shapes.append(shape)
    visual = RobotVisual(shapes=tuple(shapes), skipped=tuple(skipped), geometry_model=gmodel)
    _VISUAL_CACHE[key] = visual
    return visual


def configurations(robot: RobotModel, ref: Reference) -> np.ndarray:
    """(N, nq) Pinocchio configurations of the reference (base pose from the reference)."""
    return ref.configuration(robot.q_index, robot.nq)


def frame_placements(robot: RobotModel, ref: Reference, frame_ids: list[int]) -> list[np.ndarray]:
    """World placements (N, 4, 4) of the given frames along the reference, one array per frame."""
    import pinocchio as pin

    if not frame_ids:
        return []
    model = robot.model
    data = model.createData()
    qs = configurations(robot, ref)
    out = [np.zeros((len(qs), 4, 4)) for _ in frame_ids]
    for k, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        for arr, fid in zip(out, frame_ids):
            arr[k] = pin.updateFramePlacement(model, data, fid).homogeneous
    return out


def shape_poses(robot: RobotModel, visual: RobotVisual, ref: Reference) -> np.ndarray:
    """(n_shapes, N, 7) world pose (x, y, z, qx, qy, qz, qw) of every visual shape along `ref`."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    gmodel = visual.geometry_model
    gdata = pin.GeometryData(gmodel)
    qs = configurations(robot, ref)
    out = np.zeros((len(visual.shapes), len(qs), 7))
    for k, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        for s, shape in enumerate(visual.shapes):
            out[s, k] = pin.SE3ToXYZQUAT(gdata.oMg[shape.index])
    return out


def body_positions(robot: RobotModel, ref: Reference, samples=(0,)) -> np.ndarray:
    """(len(samples) * n_bodies, 3) world positions of every joint frame at the given samples.

    A cheap outline of where the robot is (used to aim the 3D camera).
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    qs = configurations(robot, ref)
    out = []
    for k in samples:
        pin.forwardKinematics(model, data, qs[k])
        out += [np.array(M.translation) for M in data.oMi]
    return np.array(out)
