"""Offscreen MuJoCo drawing of posed shapes, for the filmstrip (`filmstrip.py`).

Why a scene of mocap bodies: the shapes are `robot3d`'s (Pinocchio's visual model of the *reduced*
robot, posed by the optimizer's forward kinematics); the plant's spec (`simulate.spec.build_spec`)
keeps no visual meshes, and posing each shape from Pinocchio needs no second URDF-to-MuJoCo joint
mapping. MuJoCo reads MUJOCO_GL once, at import: `choose_backend` sets it first, and mujoco is only
imported inside the functions (`motionopt --help` stays instant).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from ..model.robot import RobotModel

FRAME_W, FRAME_H = 220, 300     # pixels of one frame
BACKENDS = ("egl", "osmesa")    # headless MUJOCO_GL values, tried in this order
GHOST_GROUP = 3                 # MuJoCo geom group of the simulated robot (hidden without one)
GHOST_RGBA = (0.2, 0.5, 1.0, 0.25)
ROBOT_RGBA = (0.78, 0.80, 0.84, 1.0)  # for shapes the URDF leaves at Pinocchio's default grey
SOLE_RGBA = (0.95, 0.55, 0.1, 1.0)
OBJECT_RGBA = (0.55, 0.35, 0.2, 1.0)
AZIMUTH = 90.0                  # the camera's default heading: along +y (filmstrip.view_azimuth chooses)
ELEVATION = -12.0               # looking a little down: the soles on the ground stay visible
FOVY = 45.0
_PROBE = ("import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/>"
          "</worldbody></mujoco>'); r = mujoco.Renderer(m, 8, 8); d = mujoco.MjData(m); "
          "mujoco.mj_forward(m, d); r.update_scene(d); r.render(); r.close()")
_BACKEND: list = []             # the probe's verdict, once per process: [backend or None, reason]


class RenderUnavailable(RuntimeError):
    """No filmstrip can be drawn here; the message says why in one line."""


def choose_backend() -> str:
    """The MUJOCO_GL backend to render with: the variable when set (or when mujoco is already
    imported: its choice is made), else the first of `BACKENDS` a child process renders with,
    then set in this process's environment. RenderUnavailable when none works."""
    if os.environ.get("MUJOCO_GL") or "mujoco" in sys.modules:
        return os.environ.get("MUJOCO_GL", "")
    if not _BACKEND:
        reasons = []
        for backend in BACKENDS:
            env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
            env["MUJOCO_GL"] = backend
            try:
                run = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                                     text=True, timeout=120)
                problem = None if run.returncode == 0 else last_line(run.stderr)
            except subprocess.TimeoutExpired:
                problem = "no answer in 120 s"
            if problem is None:
                _BACKEND[:] = [backend, ""]
                break
            reasons.append(f"{backend}: {problem}")
        else:
            _BACKEND[:] = [None, "; ".join(reasons)]
    if _BACKEND[0] is None:
        raise RenderUnavailable(f"no offscreen OpenGL ({_BACKEND[1]}; install libegl1 or libosmesa6 "
                                "and PyOpenGL)")
    os.environ["MUJOCO_GL"] = _BACKEND[0]
    return _BACKEND[0]


def last_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:200] if lines else "failed"


def _add_shape(spec, shape, name: str, rgba, group: int):
    """One mocap body carrying one visual shape (geometry in the body's frame, no collisions)."""
    import mujoco

    body = spec.worldbody.add_body(name=name, mocap=True)
    geom = dict(rgba=list(rgba), group=group, contype=0, conaffinity=0)
    if shape.kind == "mesh":
        mesh = spec.add_mesh(name=f"{name}_mesh")
        mesh.uservert = shape.vertices.astype(float).ravel().tolist()
        mesh.userface = shape.triangles.astype(int).ravel().tolist()
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name, **geom)
    elif shape.kind == "box":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(shape.half_sizes), **geom)
    elif shape.kind in ("cylinder", "capsule"):
        kind = mujoco.mjtGeom.mjGEOM_CYLINDER if shape.kind == "cylinder" else mujoco.mjtGeom.mjGEOM_CAPSULE
        body.add_geom(type=kind, size=[shape.radius, 0.5 * shape.length, 0], **geom)
    else:
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[shape.radius, 0, 0], **geom)


def _shape_rgba(shape, default_grey: bool):
    return ROBOT_RGBA if default_grey and shape.index >= 0 else shape.color


def build_scene(robot: RobotModel, shapes, *, ghost: bool, object_size):
    """The compiled MuJoCo model: floor, light, robot (and ghost) shapes, sole plates, object."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.visual.global_.offwidth, spec.visual.global_.offheight = FRAME_W, FRAME_H
    spec.visual.quality.shadowsize = 2048
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, width=64, height=64,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[1, 1, 1], rgb2=[0.88, 0.91, 0.95])
    tex = spec.add_texture(name="floor_grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=64, height=64,
                           rgb1=[1.0, 1.0, 1.0], rgb2=[0.9, 0.91, 0.92])
    spec.add_material(name="floor", textures=["", tex.name], texrepeat=[8, 8], reflectance=0.0,
                      specular=0.0, emission=0.35)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[4, 4, 0.05], material="floor",
                            contype=0, conaffinity=0)
    spec.worldbody.add_light(pos=[1.0, 1.5, 4.0], dir=[-0.25, -0.35, -1.0], diffuse=[0.55] * 3,
                             castshadow=True, type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    grey = all(np.allclose(s.color, (0.9, 0.9, 0.9, 1.0)) for s in shapes if s.index >= 0)
    for k, shape in enumerate(shapes):
        _add_shape(spec, shape, f"ref_{k}", _shape_rgba(shape, grey), 0)
        if ghost:
            _add_shape(spec, shape, f"ghost_{k}", GHOST_RGBA, GHOST_GROUP)
    for cname, contact in robot.contacts.items():
        s = contact.sole
        body = spec.worldbody.add_body(name=f"sole_{cname}", mocap=True)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, rgba=list(SOLE_RGBA), contype=0, conaffinity=0,
                      size=[0.5 * (s.x_pos + s.x_neg) + 0.015, 0.5 * (s.y_pos + s.y_neg) + 0.015, 0.001])
    if object_size is not None:
        body = spec.worldbody.add_body(name="object", mocap=True)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5 * float(x) for x in object_size],
                      rgba=list(OBJECT_RGBA), contype=0, conaffinity=0)
    return spec.compile()


def shape_reach(shape) -> float:
    """How far a shape extends from its frame's origin [m]."""
    if shape.kind == "mesh":
        return float(np.max(np.linalg.norm(shape.vertices, axis=1)))
    if shape.kind == "box":
        return float(np.linalg.norm(shape.half_sizes))
    return shape.radius + 0.5 * shape.length


def camera_axes(azimuth: float, elevation: float):
    """(forward, right, up) unit vectors of a MuJoCo free camera at these angles [deg]."""
    az, el = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return forward, right, np.cross(right, forward)


def project(camera, points: np.ndarray, size=(FRAME_W, FRAME_H), fovy: float = FOVY) -> np.ndarray:
    """(n, 2) pixel (column, row) of world `points` in a frame of `size` (width, height) pixels
    seen by the free `camera` with the vertical field `fovy` [deg]."""
    forward, right, up = camera_axes(camera.azimuth, camera.elevation)
    rel = np.asarray(points, float) - (np.asarray(camera.lookat) - camera.distance * forward)
    depth = np.maximum(rel @ forward, 1e-6)
    tan_v = np.tan(np.radians(fovy) / 2)
    tan_h = tan_v * size[0] / size[1]
    col = 0.5 * size[0] * (1 + (rel @ right) / depth / tan_h)
    row = 0.5 * size[1] * (1 - (rel @ up) / depth / tan_v)
    return np.stack([col, row], axis=-1)


def fit_camera(points: np.ndarray, reach: np.ndarray, azimuth: float = AZIMUTH,
               elevation: float = ELEVATION):
    """A free camera at the fixed angles [deg], aimed at the middle of `points` (every frame's
    shapes and soles, each reaching `reach` around it), far enough for all of them to fit."""
    import mujoco

    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    centre[2] = 0.5 * (min(lo[2], 0.0) + hi[2])
    forward, right, up = camera_axes(azimuth, elevation)
    rel = points - centre
    pad = reach + 0.02 * float(np.max(hi - lo))
    near = -(rel @ forward)  # how much nearer the camera than the centre
    tan_v = np.tan(np.radians(FOVY) / 2)
    tan_h = tan_v * FRAME_W / FRAME_H
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.azimuth, cam.elevation = azimuth, elevation
    cam.distance = float(np.max(near + np.maximum((np.abs(rel @ up) + pad) / tan_v,
                                                  (np.abs(rel @ right) + pad) / tan_h)))
    return cam


def close_up(points: np.ndarray, camera, margin: float = 0.1):
    """(camera, fovy [deg]): a square close-up of `points` (a small movement's path) from where
    `camera` stands (outside every body it sees), a narrower field seeing `margin` [m] around
    them, a little above their middle (the body that follows them, a foot over its sole, a hand
    under its arm, is mostly above)."""
    import mujoco

    forward, _right, _up = camera_axes(camera.azimuth, camera.elevation)
    eye = np.asarray(camera.lookat) - camera.distance * forward
    lo, hi = points.min(axis=0), points.max(axis=0)
    half = 0.5 * float(np.max(hi - lo)) + margin
    lookat = 0.5 * (lo + hi) + [0.0, 0.0, 0.4 * margin]
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.azimuth, cam.elevation = camera.azimuth, camera.elevation
    cam.distance = float((lookat - eye) @ forward)
    return cam, float(2 * np.degrees(np.arctan(half / cam.distance)))


class Stage:
    """The compiled scene, its renderer and camera; `draw` poses every body and renders a frame."""

    def __init__(self, model, camera, contacts, inset=None):
        """`inset`: (camera, fovy, pixels) of a square close-up also rendered by `draw`, or None."""
        import mujoco

        self.model, self.camera, self.contacts = model, camera, tuple(contacts)
        self.data = mujoco.MjData(model)
        self.renderer = mujoco.Renderer(model, FRAME_H, FRAME_W)
        self.inset = inset
        self.inset_renderer = None if inset is None else mujoco.Renderer(model, inset[2], inset[2])
        self.option = mujoco.MjvOption()

    def _mocap(self, name: str) -> int:
        return int(self.model.body(name).mocapid[0])

    def _place(self, name: str, pose) -> None:
        k = self._mocap(name)
        if pose is None or not np.all(np.isfinite(pose)):
            self.data.mocap_pos[k] = (1e3, 1e3, -1e3)  # out of sight
            return
        self.data.mocap_pos[k], self.data.mocap_quat[k] = pose[:3], pose[3:]

    def draw(self, shapes, soles, obj, ghost=None):
        """The frame (H, W, 3) uint8, or (frame, close-up) with an inset."""
        import mujoco

        for i in range(shapes.shape[0]):
            self._place(f"ref_{i}", shapes[i])
            if ghost is not None:
                self._place(f"ghost_{i}", ghost[i])
        for cname in self.contacts:
            self._place(f"sole_{cname}", soles.get(cname))
        if obj is not None:
            self._place("object", obj)
        self.option.geomgroup[GHOST_GROUP] = int(ghost is not None)
        mujoco.mj_kinematics(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera, scene_option=self.option)
        frame = self.renderer.render().copy()
        if self.inset_renderer is None:
            return frame
        fovy = self.model.vis.global_.fovy
        self.model.vis.global_.fovy = self.inset[1]
        try:
            self.inset_renderer.update_scene(self.data, camera=self.inset[0], scene_option=self.option)
        finally:
            self.model.vis.global_.fovy = fovy
        return frame, self.inset_renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()
        if self.inset_renderer is not None:
            self.inset_renderer.close()
