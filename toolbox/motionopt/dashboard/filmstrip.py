"""Filmstrip: the robot at a few instants of each motion, side by side, as one PNG.

Why: a motion seen at a glance, in the report, the README and the docs, without the rerun viewer.
The geometry is `robot3d`'s (Pinocchio's visual model of the *reduced* robot, posed by the same
forward kinematics as the optimizer and the dashboard); MuJoCo only draws it, offscreen
(`mujoco.Renderer` through EGL or OSMesa): one mocap body per visual shape. The plant's spec
(`simulate.plant.build_spec`) keeps no visual meshes, and posing shapes from Pinocchio needs no
second URDF-to-MuJoCo joint mapping. MuJoCo is imported inside the functions (and only after the
OpenGL backend is chosen: mujoco reads MUJOCO_GL once, at import).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..model.robot import RobotModel
from ..reference import Reference

FILE = "filmstrip.png"
FRAMES = 7                      # instants per row (the issue asks for 6-8)
FRAME_W, FRAME_H = 220, 300     # pixels of one frame
LABEL_H, HEAD_H = 32, 24        # the time under each frame, the case label above each row
BACKENDS = ("egl", "osmesa")    # headless MUJOCO_GL values, tried in this order
GHOST_GROUP = 3                 # MuJoCo geom group of the simulated robot (hidden without one)
GHOST_RGBA = (0.2, 0.5, 1.0, 0.25)
ROBOT_RGBA = (0.78, 0.80, 0.84, 1.0)  # for shapes the URDF leaves at Pinocchio's default grey
BONE_RGBA = (0.30, 0.36, 0.48, 1.0)
SOLE_RGBA = (0.95, 0.55, 0.1, 1.0)
OBJECT_RGBA = (0.55, 0.35, 0.2, 1.0)
AZIMUTH, ELEVATION = -105.0, -15.0  # fixed camera: from the left, a little in front and above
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
                problem = None if run.returncode == 0 else _last_line(run.stderr)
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


def _last_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:200] if lines else "failed"


def instants(reference: Reference, n: int = FRAMES) -> np.ndarray:
    """(n,) fractions of the motion in [0, 1] to show: evenly spaced, each body target's instant
    (`meta["targets"]`, `at` in fractions of the duration) replacing the nearest even one."""
    fractions = np.linspace(0.0, 1.0, n)
    fixed = np.zeros(n, bool)
    for at in sorted({float(t["at"]) for t in reference.meta.get("targets") or [] if "at" in t}):
        if not 0.0 <= at <= 1.0:
            continue
        free = np.flatnonzero(~fixed)
        if len(free) == 0:
            break
        k = free[np.argmin(np.abs(fractions[free] - at))]
        fractions[k], fixed[k] = at, True
    return np.unique(fractions)


def _nearest(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Indices of the samples of `t` nearest `times` (held at the ends)."""
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    before = np.clip(idx - 1, 0, len(t) - 1)
    return np.where(np.abs(t[before] - times) < np.abs(t[idx] - times), before, idx)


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


def _scene(robot: RobotModel, shapes, *, ghost: bool, object_size):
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


def _wxyz(xyzw: np.ndarray) -> np.ndarray:
    return np.asarray(xyzw)[..., [3, 0, 1, 2]]


def _quat_of(R: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix (Pinocchio: mujoco is not imported before the backend)."""
    import pinocchio as pin

    return _wxyz(pin.Quaternion(np.asarray(R, float)).coeffs())


def _sole_poses(robot: RobotModel, ref: Reference):
    """contact -> (N, 7) pose (x, y, z, w, x, y, z) of its sole plate on the ground, NaN unloaded."""
    from .robot3d import frame_placements
    from .series import FZ_LOADED

    names = [c for c in robot.contacts if c in ref.wrenches]
    placements = frame_placements(robot, ref, [robot.contacts[c].frame_id for c in names])
    out = {}
    for cname, M in zip(names, placements):
        s = robot.contacts[cname].sole
        centre = np.array([0.5 * (s.x_pos - s.x_neg), 0.5 * (s.y_pos - s.y_neg), -s.z_surf])
        poses = np.full((len(ref.t), 7), np.nan)
        for k in range(len(ref.t)):
            if ref.wrenches[cname][k, 2] > FZ_LOADED:
                p = M[k, :3, :3] @ centre + M[k, :3, 3]
                poses[k, :3] = (p[0], p[1], max(p[2], 0.0) + 0.001)
                poses[k, 3:] = _quat_of(M[k, :3, :3])
        out[cname] = poses
    return out


def _object_poses(robot: RobotModel, ref: Reference):
    """(N, 7) pose of the carried object (reference.meta["object"]) or None."""
    from .robot3d import frame_placements

    obj = ref.meta.get("object")
    if not obj:
        return None
    hand = obj["hands"][0]
    hMo = np.asarray(obj["placements"][hand], float)
    (M,) = frame_placements(robot, ref, [robot.frame_id(hand)])
    poses = np.zeros((len(ref.t), 7))
    for k in range(len(ref.t)):
        oMo = M[k] @ hMo
        poses[k, :3], poses[k, 3:] = oMo[:3, 3], _quat_of(oMo[:3, :3])
    return poses


def _target_names(ref: Reference, fraction: float) -> str:
    names = sorted({t["name"] for t in ref.meta.get("targets") or []
                    if "at" in t and abs(float(t["at"]) - fraction) < 1e-9 and t.get("name")})
    return ", ".join(names)


def _bone_pairs(robot: RobotModel) -> list[tuple[int, int]]:
    """(parent, child) joint ids of the links between two joints of the robot (a stick figure
    for robots drawn with primitives only, whose small boxes alone do not read as a body)."""
    model = robot.model
    return [(int(model.parents[j]), j) for j in range(1, model.njoints) if model.parents[j] > 0]


def _bones(robot: RobotModel, ref: Reference, idx: np.ndarray, pairs) -> np.ndarray:
    """(n_bones, k, 8): centre, quaternion (w, x, y, z) turning z onto the bone, and length."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    qs = ref.configuration(robot.q_index, robot.nq)[idx]
    out = np.zeros((len(pairs), len(idx), 8))
    for k, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        for b, (i, j) in enumerate(pairs):
            a, c = data.oMi[i].translation, data.oMi[j].translation
            d = c - a
            length = float(np.linalg.norm(d))
            rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d / max(length, 1e-12))
            out[b, k, :3], out[b, k, 3:7], out[b, k, 7] = 0.5 * (a + c), _wxyz(rot.coeffs()), length
    return out


def _poses(robot: RobotModel, visual, ref: Reference, idx: np.ndarray, pairs):
    """At the samples `idx`: shape then bone poses (n, k, 7) as MuJoCo wants them (x, y, z, w,
    x, y, z), sole plates (contact -> (k, 7), NaN when unloaded) and the object's (k, 7) or None."""
    from .robot3d import shape_poses

    shapes = shape_poses(robot, visual, ref)[:, idx]
    shapes = np.concatenate([shapes[..., :3], _wxyz(shapes[..., 3:])], axis=-1)
    if pairs:
        shapes = np.concatenate([shapes, _bones(robot, ref, idx, pairs)[..., :7]])
    soles = {c: p[idx] for c, p in _sole_poses(robot, ref).items()}
    obj = _object_poses(robot, ref)
    return shapes, soles, None if obj is None else obj[idx]


def _reach(shape) -> float:
    """How far a shape extends from its frame's origin [m]."""
    if shape.kind == "mesh":
        return float(np.max(np.linalg.norm(shape.vertices, axis=1)))
    if shape.kind == "box":
        return float(np.linalg.norm(shape.half_sizes))
    return shape.radius + 0.5 * shape.length


def _camera(points: np.ndarray, reach: np.ndarray):
    """A free camera at the fixed angle, aimed at the middle of `points` (every frame's shapes and
    soles, each reaching `reach` around it), far enough for all of them to fit in a frame."""
    import mujoco

    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    centre[2] = 0.5 * (min(lo[2], 0.0) + hi[2])
    az, el = np.radians(AZIMUTH), np.radians(ELEVATION)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = points - centre
    pad = reach + 0.02 * float(np.max(hi - lo))
    near = -(rel @ forward)  # how much nearer the camera than the centre
    tan_v = np.tan(np.radians(FOVY) / 2)
    tan_h = tan_v * FRAME_W / FRAME_H
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.azimuth, cam.elevation = AZIMUTH, ELEVATION
    cam.distance = float(np.max(near + np.maximum((np.abs(rel @ up) + pad) / tan_v,
                                                  (np.abs(rel @ right) + pad) / tan_h)))
    return cam


class _Stage:
    """The compiled scene, its renderer and camera; `draw` poses every body and renders a frame."""

    def __init__(self, model, camera, contacts):
        import mujoco

        self.model, self.camera, self.contacts = model, camera, tuple(contacts)
        self.data = mujoco.MjData(model)
        self.renderer = mujoco.Renderer(model, FRAME_H, FRAME_W)
        self.option = mujoco.MjvOption()

    def _mocap(self, name: str) -> int:
        return int(self.model.body(name).mocapid[0])

    def _place(self, name: str, pose) -> None:
        k = self._mocap(name)
        if pose is None or not np.all(np.isfinite(pose)):
            self.data.mocap_pos[k] = (1e3, 1e3, -1e3)  # out of sight
            return
        self.data.mocap_pos[k], self.data.mocap_quat[k] = pose[:3], pose[3:]

    def draw(self, shapes, soles, obj, ghost=None) -> np.ndarray:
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
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


GAP = 4  # white pixels between frames


def frame_box(row: int, col: int) -> tuple[int, int, int, int]:
    """(top, bottom, left, right) pixels of frame (row, col) in the filmstrip image."""
    top = row * (HEAD_H + FRAME_H + LABEL_H) + HEAD_H
    left = col * (FRAME_W + GAP)
    return top, top + FRAME_H, left, left + FRAME_W


def _compose(rows, heads, captions, path: Path) -> Path:
    """The frames on a white canvas, a heading above each row, a caption under each frame."""
    from matplotlib.figure import Figure

    n = max(len(r) for r in rows)
    width = n * (FRAME_W + GAP) - GAP
    height = len(rows) * (HEAD_H + FRAME_H + LABEL_H)
    canvas = np.full((height, width, 3), 255, np.uint8)
    for r, frames in enumerate(rows):
        for c, img in enumerate(frames):
            top, bottom, left, right = frame_box(r, c)
            canvas[top:bottom, left:right] = img
    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    fig.figimage(canvas, 0, 0, origin="upper")
    for r, head in enumerate(heads):
        top = frame_box(r, 0)[0]
        fig.text(4 / width, 1 - (top - HEAD_H / 2) / height, head, ha="left", va="center",
                 fontsize=10, fontweight="bold")
        for c, (time, names) in enumerate(captions[r]):
            _, bottom, left, right = frame_box(r, c)
            x = 0.5 * (left + right) / width
            fig.text(x, 1 - (bottom + 9) / height, time, ha="center", va="center", fontsize=9)
            fig.text(x, 1 - (bottom + 23) / height, names, ha="center", va="center", fontsize=7,
                     color="0.35")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def write_filmstrip(cases, robot: RobotModel, path, *, frames: int = FRAMES) -> Path:
    """Draw `cases` (as for `write_report`) into the PNG `path`: one row per case, the robot at
    the same `frames` fractions of each motion (`instants`, from the first case's targets), the
    support soles, a carried object, and a case's simulated motion as a translucent ghost.
    RenderUnavailable (one line) when this machine cannot render offscreen."""
    from .robot3d import load_visual
    from .series import as_cases

    cases = as_cases(cases)
    visual = load_visual(robot)
    if not visual.shapes:
        raise RenderUnavailable(f"robot '{robot.name}' has no visual geometry in its URDF")
    fractions = instants(cases[0].reference, frames)
    shapes, pairs = _drawn_shapes(robot, visual, cases[0].reference)
    rows_poses, heads, captions = [], [], []
    for case in cases:
        ref = case.reference
        times = ref.t[0] + fractions * ref.duration
        poses = _poses(robot, visual, ref, _nearest(ref.t, times), pairs)
        ghost = None
        if case.simulated is not None:
            sim = case.simulated
            ghost = _poses(robot, visual, sim, _nearest(sim.t, times), pairs)[0]
        rows_poses.append((poses, ghost))
        heads.append(case.label + ("  (blue ghost: the motion played on the simulation plant)"
                                   if ghost is not None else ""))
        captions.append([(f"t = {t:.2f} s", _target_names(ref, f)) for t, f in zip(times, fractions)])
    obj_meta = next((c.reference.meta["object"] for c in cases if c.reference.meta.get("object")), None)
    object_size = None if obj_meta is None else (obj_meta.get("size") or [0.2, 0.2, 0.2])
    rows = _render(robot, shapes, rows_poses, object_size)
    return _compose(rows, heads, captions, Path(path))


def _drawn_shapes(robot: RobotModel, visual, ref: Reference):
    """(shapes, bone pairs): the URDF's visuals, plus a stick figure of capsules between the
    joints when the URDF has no mesh (bone shapes have index -1)."""
    from .robot3d import VisualShape

    if any(s.kind == "mesh" for s in visual.shapes):
        return list(visual.shapes), []
    pairs = _bone_pairs(robot)
    lengths = _bones(robot, ref, np.array([0]), pairs)[:, 0, 7]
    sizes = [float(np.min(s.half_sizes)) for s in visual.shapes if s.kind == "box"]
    radius = 0.5 * float(np.median(sizes)) if sizes else 0.01
    keep = [b for b, length in enumerate(lengths) if length > 2 * radius]
    bones = [VisualShape(name=f"bone_{b}", link="", index=-1, kind="capsule", color=BONE_RGBA,
                         radius=radius, length=float(lengths[b]) - 2 * radius) for b in keep]
    return list(visual.shapes) + bones, [pairs[b] for b in keep]


def _render(robot: RobotModel, shapes, rows_poses, object_size):
    """Rendered frames (H, W, 3) uint8 per row; RenderUnavailable when OpenGL fails."""
    choose_backend()
    points = [p[0][..., :3].reshape(-1, 3) for p, _g in rows_poses]
    reach = [np.repeat([_reach(s) for s in shapes], p[0].shape[1]) for p, _g in rows_poses]
    for p, _g in rows_poses:
        for sole in p[1].values():
            points.append(sole[:, :3][np.isfinite(sole[:, 0])])
            reach.append(np.full(len(points[-1]), 0.1))
    ghosts = any(g is not None for _p, g in rows_poses)
    try:
        import mujoco

        model = _scene(robot, shapes, ghost=ghosts, object_size=object_size)
        stage = _Stage(model, _camera(np.concatenate(points), np.concatenate(reach)), robot.contacts)
    except Exception as exc:  # noqa: BLE001 - a missing or broken GL stack: said in one line
        raise RenderUnavailable(f"offscreen rendering failed (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: "
                                f"{_last_line(str(exc))})") from None
    try:
        rows = []
        for (shapes, soles, obj), ghost in rows_poses:
            rows.append([stage.draw(shapes[:, k], {c: v[k] for c, v in soles.items()},
                                    None if obj is None else obj[k],
                                    None if ghost is None else ghost[:, k])
                         for k in range(shapes.shape[1])])
    finally:
        stage.close()
    return rows
