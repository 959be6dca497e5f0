"""A comparison of motions for rerun: its cases, their series and the blueprint computed once, and
recorded into any open recording stream (a file, a server, a viewer)."""

from __future__ import annotations

import uuid

import numpy as np

from . import paths
from .blueprint import build_blueprint
from .recording import Logger, log_limits, log_scene, log_series, log_simulated
from .robot3d import body_positions, load_visual
from .series import (Case, CaseSeries, as_cases, case_color, compute_all, format_value,
                     joint_tracking_error)
from .text import summary_markdown, table

APPLICATION_ID = "motionopt_dashboard"


def _simulation_markdown(cases: list[Case], series: list[CaseSeries]) -> str:
    """Text panel section: which cases carry a simulated motion and how far it strays."""
    rows = []
    for c, s in zip(cases, series):
        if c.simulated is None:
            continue
        err = np.abs(joint_tracking_error(c.reference, c.simulated))
        i, j = np.unravel_index(int(np.argmax(err)), err.shape) if err.size else (0, 0)
        rows.append([s.label, c.simulated.meta.get("source", "?"), len(c.simulated.t),
                     format_value(float(err[i, j]) if err.size else float("nan")),
                     f"{s.joint_names[j]} at {format_value(float(c.simulated.t[i]))} s" if err.size else ""])
    if not rows:
        return ""
    return ("## Simulated motions\n\nDrawn over the reference in a lighter colour (3D: see-through "
            "robot and CoM; joint angles and torques: thin lighter curves).\n\n"
            + table(["case", "source", "samples", "max joint tracking error [rad or m]", "where"], rows))


def _scene_points(cases: list[Case], series: list[CaseSeries], robot) -> np.ndarray:
    """Points the 3D camera should see: bodies at start and end, CoM, ZMP and soles."""
    pts = [s.com for s in series] + [s.zmp for s in series]
    for c, s in zip(cases, series):
        pts += [sole.reshape(-1, 3) for sole in s.soles.values()]
        pts.append(body_positions(robot, c.reference, samples=(0, len(s.t) - 1)))
        if c.simulated is not None:
            pts.append(body_positions(robot, c.simulated, samples=(0, len(c.simulated.t) - 1)))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


class Comparison:
    """Cases, their series and the blueprint, computed once for any sink."""

    def __init__(self, cases, robot, summaries=None, *, with_robot: bool = True):
        self.cases = as_cases(cases, summaries)
        self.robot = robot
        self.series = compute_all(self.cases, robot)
        self.visual = load_visual(robot) if with_robot else None
        self.blueprint = build_blueprint(self.series, robot,
                                         _scene_points(self.cases, self.series, robot),
                                         simulated=[s.slug for c, s in zip(self.cases, self.series)
                                                    if c.simulated is not None])

    @property
    def name(self) -> str:
        return " vs ".join(c.label for c in self.cases)

    def record(self, rec) -> None:
        """Log the whole comparison into an open RecordingStream (its sink already set)."""
        log = Logger(rec, self.robot)
        rr = log.rr
        text = summary_markdown(self.series, self.robot, [c.source for c in self.cases],
                                title="motionopt dashboard",
                                sections=(_simulation_markdown(self.cases, self.series),))
        if self.visual is not None and self.visual.skipped:
            text += ("\n\nVisuals not drawn (unsupported geometry): "
                     + ", ".join(self.visual.skipped) + "\n")
        rec.log(paths.STUDY, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
        log_limits(log, self.series, self.robot)
        for i, (case, s) in enumerate(zip(self.cases, self.series)):
            color = case_color(i)
            log_scene(log, case, s, color, self.visual)
            log_series(log, s, color)
            if case.simulated is not None:
                log_simulated(log, s, case.simulated, color, self.visual)


def new_recording(name: str):
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
    rec.send_recording_name(name)
    return rec
