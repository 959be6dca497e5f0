"""The filmstrip of `motionopt report`: a picture that is not blank and whose robot moves from frame
to frame; and a report without one, said in one line, where no offscreen OpenGL works."""

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motionopt.dashboard.examples import friction_comparison, perturbed_motion

REPO = Path(__file__).resolve().parents[1]


def _gl_problem():
    """Why no backend renders here (None when one does), probed in a child process."""
    from motionopt.dashboard.offscreen import RenderUnavailable, choose_backend

    saved = os.environ.get("MUJOCO_GL")
    try:
        choose_backend()
        return None
    except RenderUnavailable as exc:
        return str(exc)
    finally:  # the tests' own process keeps its environment
        if saved is None:
            os.environ.pop("MUJOCO_GL", None)


@pytest.fixture(scope="module")
def gl():
    problem = _gl_problem()
    if problem:
        pytest.skip(f"no filmstrip on this machine: {problem}")


@pytest.fixture(scope="module")
def runs(mini_biped, tmp_path_factory):
    """Two run folders of the swing example (friction on / off, the first also 'simulated')."""
    root = tmp_path_factory.mktemp("runs")
    out = []
    for k, case in enumerate(friction_comparison(mini_biped, support="left_foot", samples=41,
                                                 posture="crouch", amplitude=0.25)):
        folder = root / f"swing_{k}"
        folder.mkdir()
        case.reference.save(folder / "reference.npz")
        if k == 0:
            sim = perturbed_motion(case.reference, oversample=1)  # the report plots its contacts too
            replace(sim, wrenches=case.reference.wrenches).save(folder / "simulated.npz")
        (folder / "summary.json").write_text(json.dumps({"status": "converged"}))
        out.append(folder)
    return out


def _report(runs, out, env=None):
    env = {**os.environ, "PYTHONPATH": str(REPO / "toolbox"), "MPLBACKEND": "Agg", **(env or {})}
    env = {k: v for k, v in env.items() if v is not None}
    return subprocess.run([sys.executable, "-m", "motionopt", "report", *map(str, runs), "--out",
                           str(out)], capture_output=True, text=True, env=env, timeout=600)


def _frames(path, rows, cols):
    import matplotlib.image as mpimg

    from motionopt.dashboard.filmstrip import frame_box

    image = mpimg.imread(path)[..., :3]
    return [[image[slice(*frame_box(r, c)[:2]), slice(*frame_box(r, c)[2:])] for c in range(cols)]
            for r in range(rows)]


def _moves(frames):
    """Fraction of pixels that change from each frame to the next; the robot's shape of each."""
    return [float(np.mean(np.abs(a - b).sum(axis=-1) > 0.1)) for a, b in zip(frames, frames[1:])]


def test_report_writes_a_filmstrip_whose_robot_moves(gl, runs, tmp_path):
    run = _report(runs, tmp_path / "rep")
    assert run.returncode == 0, run.stderr
    strip = tmp_path / "rep" / "filmstrip.png"
    assert strip.is_file() and "filmstrip.png" in run.stdout
    assert "](filmstrip.png)" in (tmp_path / "rep" / "report.md").read_text()
    from motionopt.dashboard.filmstrip import FRAMES, instants

    cols = len(instants(_ref(runs[0]), FRAMES))
    rows = _frames(strip, 2, cols)
    for frames in rows:
        for f in frames:
            assert f.std() > 0.02, "a blank frame"
        moves = _moves(frames)
        assert min(moves[: cols // 2]) > 0.002, moves  # the swing: every step shows a change
    # the ghost row (simulated) differs from the row without one at the same instants
    assert float(np.mean(np.abs(rows[0][-1] - rows[1][-1]))) > 1e-3


def _ref(folder):
    from motionopt.motion.reference import Reference

    return Reference.load(folder / "reference.npz")


def test_filmstrip_of_the_mini_kick_and_its_instants(gl, mini_biped, tmp_path):
    """The mini kick solved for real would take ~20 s: its reference is the swing, with the
    study's body targets; the instants include the targets' (0, 0.5, 1) and stay 6-8."""
    from motionopt.dashboard.filmstrip import FRAMES, instants, write_filmstrip

    case = friction_comparison(mini_biped, support="right_foot", samples=41, posture="crouch",
                               amplitude=0.25)[0]
    targets = [{"name": "kick", "type": "body_velocity", "at": 0.5},
               {"name": "foot_flat", "type": "body_orientation", "at": 0.3}]
    ref = case.reference.with_meta(targets=targets)
    fractions = instants(ref, FRAMES)
    assert 6 <= len(fractions) <= 8 and {0.0, 0.3, 0.5, 1.0} <= set(np.round(fractions, 12))
    path = write_filmstrip([replace(case, reference=ref)], mini_biped, tmp_path / "f.png")
    (frames,) = _frames(path, 1, len(fractions))
    assert max(_moves(frames)) > 0.005


def test_talos_kick_filmstrip(gl, talos, tmp_path):
    """Talos' meshes: a swing of every joint standing on the right foot, frames that differ."""
    from motionopt.dashboard.filmstrip import write_filmstrip

    case = friction_comparison(talos, support="right_foot", samples=21, posture="half_sitting",
                               amplitude=0.1)[0]
    path = write_filmstrip([case], talos, tmp_path / "t.png", frames=6)
    (frames,) = _frames(path, 1, 6)
    assert all(f.std() > 0.02 for f in frames)
    assert max(_moves(frames)) > 0.005


def test_report_without_gl_says_why_in_one_line(runs, tmp_path):
    """glfw needs a display: without one, no filmstrip, one line on stderr, every other file."""
    run = _report(runs, tmp_path / "rep", env={"MUJOCO_GL": "glfw", "DISPLAY": None,
                                                "WAYLAND_DISPLAY": None})
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stderr.splitlines() if "filmstrip" in line]
    assert len(lines) == 1 and lines[0].startswith("no filmstrip.png: "), run.stderr
    out = tmp_path / "rep"
    assert not (out / "filmstrip.png").exists()
    assert (out / "joint_angles.png").is_file() and (out / "tracking_error.png").is_file()
    assert "no filmstrip.png" in (out / "report.md").read_text()


def test_view_azimuth_looks_across_the_movement_from_the_movers_side():
    """A foot swinging along x on the +y side: seen from +y (azimuth -90, looking along -y); along
    y on the -x side: from -x (azimuth 0); a still robot: along +y; a trunk's many slightly moving
    frames do not turn the view away from the foot's movement."""
    from motionopt.dashboard.filmstrip import view_azimuth

    s = np.sin(np.linspace(0, np.pi, 30))
    still = np.zeros((1, 30, 3))
    foot_x = np.stack([0.3 * s, np.full(30, 0.1), 0.05 * s], axis=-1)[None]
    assert view_azimuth(np.concatenate([still, foot_x])) == -90.0
    foot_y = np.stack([np.full(30, -0.1), 0.3 * s, 0 * s], axis=-1)[None]
    assert view_azimuth(np.concatenate([still, foot_y])) == 0.0
    assert view_azimuth(np.concatenate([still, still + 1])) == 90.0
    trunk = np.stack([np.zeros(30), 0.1 * s, np.ones(30)], axis=-1)[None].repeat(50, axis=0)
    assert view_azimuth([np.concatenate([trunk, foot_x])]) == -90.0
    # two cases whose still arms differ: no movement; each case's own swing decides
    assert view_azimuth([np.concatenate([still, foot_x]), np.concatenate([still + [0.3, 0.0, 0.0], foot_x])]) == -90.0


def test_project_finds_what_mujoco_draws(gl):
    """The trace and the close-up's box are drawn where the renderer puts the points: a small red
    sphere's pixels centre on `project`'s pixel, in the frame and in a narrower close-up."""
    from motionopt.dashboard.offscreen import (FRAME_H, FRAME_W, choose_backend, close_up, fit_camera,
                                               project)

    choose_backend()  # before mujoco's import, which reads MUJOCO_GL
    import mujoco

    point = np.array([0.3, -0.2, 0.8])
    model = mujoco.MjModel.from_xml_string(
        f"<mujoco><visual><global offwidth='{FRAME_W}' offheight='{FRAME_H}'/></visual><worldbody>"
        f"<light pos='0 0 3'/><geom type='sphere' size='0.02' pos='{point[0]} {point[1]} {point[2]}' "
        "rgba='1 0 0 1'/></worldbody></mujoco>")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    corners = np.array([[-0.5, -0.5, 0.0], [0.5, 0.5, 1.6]])
    camera = fit_camera(corners, np.full(2, 0.1), azimuth=-60.0)
    cam2, fovy = close_up(point[None], camera, margin=0.1)
    for cam, size, fov in ((camera, (FRAME_W, FRAME_H), 45.0), (cam2, (100, 100), fovy)):
        model.vis.global_.fovy = fov
        with mujoco.Renderer(model, size[1], size[0]) as renderer:
            renderer.update_scene(data, camera=cam)
            img = renderer.render().astype(float)
        red = (img[..., 0] > 60) & (img[..., 1] < 40) & (img[..., 2] < 40)
        rows, cols = np.nonzero(red)
        assert len(rows) > 3
        col, row = project(cam, point[None], size, fov)[0]
        assert abs(cols.mean() + 0.5 - col) < 1.5 and abs(rows.mean() + 0.5 - row) < 1.5, \
            (cols.mean(), rows.mean(), col, row)
