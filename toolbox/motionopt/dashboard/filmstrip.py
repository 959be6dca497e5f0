"""Filmstrip: the robot at a few instants of each motion, side by side, as one PNG.

Why: a motion seen at a glance, in the report, the README and the docs, without the rerun viewer.
The shapes and their poses come from `robot3d` (Pinocchio, the optimizer's kinematics), the
pictures from MuJoCo's offscreen renderer (`offscreen.py`, EGL or OSMesa); the frames are put
side by side with matplotlib, the time under each, one row per case.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.atomic import atomic_path
from ..model.robot import RobotModel
from ..motion.reference import Reference
from .offscreen import (ELEVATION, FRAME_H, FRAME_W, RenderUnavailable, Stage, build_scene,
                        camera_axes, choose_backend, close_up, fit_camera, last_line, project,
                        shape_reach)

__all__ = ["FILE", "RenderUnavailable", "frame_box", "instants", "view_azimuth", "write_filmstrip"]

FILE = "filmstrip.png"
FRAMES = 7                      # instants per row (the issue asks for 6-8)
LABEL_H, HEAD_H = 32, 24        # the time under each frame, the case label above each row
BONE_RGBA = (0.30, 0.36, 0.48, 1.0)
TRACE_RGB = (0.85, 0.1, 0.35)   # the path of the frame that moves most, drawn over each frame
SMALL_MOVE = 0.15               # a path under this fraction of the frame's height gets a close-up
INSET = 104                     # pixels of the close-up's side
SNAP = 15.0                     # [deg] a view this near a world axis looks along it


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


def frame_paths(robot: RobotModel, ref: Reference) -> np.ndarray:
    """(n_frames, N, 3) world position of every frame of the robot's model (joints, links, soles,
    grippers) along `ref`."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    qs = ref.configuration(robot.q_index, robot.nq)
    out = np.zeros((model.nframes - 1, len(qs), 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(model, data, q)
        for f in range(1, model.nframes):
            out[f - 1, k] = data.oMf[f].translation
    return out


def view_azimuth(paths) -> float:
    """The camera's azimuth [deg] for bodies following `paths` ((n_bodies, N, 3) of one motion,
    or a list of them, one per case): looking horizontally across the main horizontal direction
    of movement of the bodies that move most (those moving at least 3/4 as far as the farthest,
    about their mean positions in their own motion: two cases' different but still arms are no
    movement; a swaying trunk of many frames does not outweigh a kicking foot), from their side
    of the robot (a kicking leg in front of the support one), along a world axis when within
    `SNAP` of one. Still bodies: looking along +y."""
    paths = [paths] if isinstance(paths, np.ndarray) else list(paths)
    moves, sides = [], []
    for p in paths:
        rel = p - p.mean(axis=1, keepdims=True)
        reach = np.linalg.norm(rel, axis=-1).max(axis=1)
        movers = reach >= 0.75 * reach.max()
        moves.append(rel[movers][..., :2].reshape(-1, 2))
        sides.append(p[movers][..., :2].mean(axis=(0, 1)) - p[..., :2].mean(axis=(0, 1)))
    h = np.concatenate(moves)
    w, v = np.linalg.eigh(h.T @ h)
    if w[-1] < 1e-12:
        return 90.0
    main = v[:, -1]
    normal = np.array([-main[1], main[0]])
    side = float(np.mean(sides, axis=0) @ normal)
    if abs(side) < 1e-3:  # no side stands out: the movement goes left to right on screen
        main = main if main[np.argmax(np.abs(main))] > 0 else -main
        normal = np.array([-main[1], main[0]])
        side = 1.0
    forward = -np.sign(side) * normal  # from the movers' side towards the robot
    azimuth = float(np.degrees(np.arctan2(forward[1], forward[0])))
    axis = 90.0 * round(azimuth / 90.0)  # within SNAP of a world axis: along it (a side view)
    return axis if abs(azimuth - axis) <= SNAP else azimuth


def _nearest(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Indices of the samples of `t` nearest `times` (held at the ends)."""
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    before = np.clip(idx - 1, 0, len(t) - 1)
    return np.where(np.abs(t[before] - times) < np.abs(t[idx] - times), before, idx)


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


GAP = 4  # white pixels between frames


def frame_box(row: int, col: int) -> tuple[int, int, int, int]:
    """(top, bottom, left, right) pixels of frame (row, col) in the filmstrip image."""
    top = row * (HEAD_H + FRAME_H + LABEL_H) + HEAD_H
    left = col * (FRAME_W + GAP)
    return top, top + FRAME_H, left, left + FRAME_W


def _compose(rows, heads, captions, path: Path, overlays=None) -> Path:
    """The frames on a white canvas, a heading above each row, a caption under each frame; over
    each frame of a row, the row's overlays (`_render`): lines, with a dot at the frame's sample
    where the line has indices."""
    from matplotlib.lines import Line2D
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
        for pixels, idx, style in (overlays[r] if overlays else []):
            for c in range(len(rows[r])):
                top, _, left, _ = frame_box(r, c)
                u, v = (left + pixels[:, 0]) / width, 1 - (top + pixels[:, 1]) / height
                fig.add_artist(Line2D(u, v, **style))
                if idx is not None:
                    k = idx[c]
                    fig.add_artist(Line2D([u[k]], [v[k]], marker="o", ms=3.5, color=style["color"]))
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
    paths = [frame_paths(robot, c.reference) for c in cases]
    azimuth = view_azimuth(paths)
    rows_poses, heads, captions, traces = [], [], [], []
    for case, path_ in zip(cases, paths):
        ref = case.reference
        times = ref.t[0] + fractions * ref.duration
        idx = _nearest(ref.t, times)
        poses = _poses(robot, visual, ref, idx, pairs)
        mover = int(np.argmax(np.linalg.norm(path_ - path_.mean(axis=1, keepdims=True), axis=-1).max(axis=1)))
        traces.append((path_[mover], idx))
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
    rows, overlays = _render(robot, shapes, rows_poses, object_size, azimuth, traces)
    return _compose(rows, heads, captions, Path(path), overlays)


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


def _render(robot: RobotModel, shapes, rows_poses, object_size, azimuth: float, traces):
    """(rendered frames (H, W, 3) uint8 per row, their overlays); RenderUnavailable when OpenGL
    fails. `traces`: per row, the (N, 3) path of the frame that moves most and the frames' sample
    indices. The overlays (`_compose` draws them): per row, lines (pixels (N, 2) in the frame,
    the frames' indices into them or None, matplotlib style). When the path is small in the frame
    (`SMALL_MOVE`), each frame holds a close-up of it (same angles), in its emptiest corner."""
    choose_backend()
    points = [p[0][..., :3].reshape(-1, 3) for p, _g in rows_poses]
    reach = [np.repeat([shape_reach(s) for s in shapes], p[0].shape[1]) for p, _g in rows_poses]
    for p, _g in rows_poses:
        for sole in p[1].values():
            points.append(sole[:, :3][np.isfinite(sole[:, 0])])
            reach.append(np.full(len(points[-1]), 0.1))
    ghosts = any(g is not None for _p, g in rows_poses)
    try:
        import mujoco

        model = build_scene(robot, shapes, ghost=ghosts, object_size=object_size)
        camera = fit_camera(np.concatenate(points), np.concatenate(reach), azimuth)
        extent = max(float(np.ptp(project(camera, path), axis=0).max()) for path, _i in traces)
        inset = None
        if extent < SMALL_MOVE * FRAME_H:
            inset = (*close_up(np.concatenate([path for path, _i in traces]), camera), INSET)
        stage = Stage(model, camera, robot.contacts, inset)
    except Exception as exc:  # noqa: BLE001 - a missing or broken GL stack: said in one line
        raise RenderUnavailable(f"offscreen rendering failed (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: "
                                f"{last_line(str(exc))})") from None
    try:
        rows = []
        for (shapes, soles, obj), ghost in rows_poses:
            rows.append([stage.draw(shapes[:, k], {c: v[k] for c, v in soles.items()},
                                    None if obj is None else obj[k],
                                    None if ghost is None else ghost[:, k])
                         for k in range(shapes.shape[1])])
    finally:
        stage.close()
    trace_style = dict(lw=1.0, color=TRACE_RGB, alpha=0.8)
    overlays = [[(project(camera, path), idx, trace_style)] for path, idx in traces]
    if inset is None:
        return rows, overlays
    left, top = _emptiest_corner(project(camera, np.concatenate(points)))
    for frames, lines, (path, idx) in zip(rows, overlays, traces):
        for c, (frame, close) in enumerate(frames):
            frame[top - 1:top + INSET + 1, left - 1:left + INSET + 1] = 90   # a grey border
            frame[top:top + INSET, left:left + INSET] = close
            frames[c] = frame
        lines.append((project(inset[0], path, (INSET, INSET), inset[1]) + (left, top), idx, trace_style))
        half = inset[0].distance * np.tan(np.radians(inset[1]) / 2)
        _forward, right, up = camera_axes(azimuth, ELEVATION)
        corners = [inset[0].lookat + half * (a * right + b * up) for a, b in
                   ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))]
        lines.append((project(camera, np.array(corners)), None, dict(lw=0.8, color="0.35")))
    return rows, overlays


def _emptiest_corner(pixels: np.ndarray) -> tuple[int, int]:
    """(left, top) pixel of the inset in the frame corner holding the fewest of `pixels`
    (the robot's shapes), top right first on a tie."""
    m = 6
    corners = [(FRAME_W - INSET - m, m), (m, m), (FRAME_W - INSET - m, FRAME_H - INSET - m),
               (m, FRAME_H - INSET - m)]

    def inside(corner):
        left, top = corner
        return int(np.sum((pixels[:, 0] > left - m) & (pixels[:, 0] < left + INSET + m)
                          & (pixels[:, 1] > top - m) & (pixels[:, 1] < top + INSET + m)))
    return min(corners, key=inside)
