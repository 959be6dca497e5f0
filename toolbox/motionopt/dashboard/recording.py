"""What one case of a comparison logs to a rerun recording: the 3D scene (robot, soles, support
polygon, ZMP, CoM, CoPs, contact forces), the time series, the limits, a simulated overlay.

Entity paths are listed in `paths.py`. Every time series is sent as columns (`send_columns`, one
call per entity), static geometry and styles with `log(static=True)`.
"""

from __future__ import annotations

import numpy as np

from . import paths
from .robot3d import shape_poses
from .series import ENERGY_LABELS, ENERGY_TERMS, RATIO_KINDS, Case, CaseSeries

GREY = (150, 150, 150)
FORCE_LENGTH = 0.5  # [m] drawn length of a contact force equal to the robot's weight


def _lighter(color, amount=0.5):
    return tuple(int(round(c + (255 - c) * amount)) for c in color)


def _tint(rgba01, color, amount=0.45, alpha=None):
    """A visual's URDF colour mixed with the case colour, so each robot shows its case."""
    rgb = np.asarray(rgba01[:3], float) * 255.0
    mixed = (1 - amount) * rgb + amount * np.asarray(color, float)
    return [int(round(c)) for c in mixed] + [int(round(255 * (rgba01[3] if alpha is None else alpha)))]


class Logger:
    def __init__(self, rec, robot):
        import rerun as rr

        self.rr = rr
        self.rec = rec
        self.robot = robot

    def scalars(self, path: str, t: np.ndarray, values: np.ndarray, *, color, name: str,
                width: float = 2.0):
        rr = self.rr
        self.rec.log(path, rr.SeriesLines(colors=[color], names=[name], widths=[width]), static=True)
        self.rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                              columns=rr.Scalars.columns(scalars=np.asarray(values, float)))

    def points(self, path: str, t: np.ndarray, positions: np.ndarray, *, color, radius: float,
               label: str | None = None):
        """One point per sample; samples where the point is undefined (NaN) show nothing."""
        rr = self.rr
        ok = np.all(np.isfinite(positions), axis=1)
        static = {"colors": [color], "radii": [radius]}
        if label:
            static.update(labels=[label], show_labels=False)
        self.rec.log(path, rr.Points3D.from_fields(**static), static=True)
        cols = rr.Points3D.columns(positions=positions[ok]).partition(ok.astype(int))
        self.rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                              columns=cols)

    def poses(self, path: str, t: np.ndarray, pose7: np.ndarray):
        rr = self.rr
        self.rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                              columns=rr.Transform3D.columns(translation=pose7[:, :3],
                                                             quaternion=pose7[:, 3:]))


def _log_robot(log: Logger, root: str, t: np.ndarray, color, visual, poses, *, alpha=None):
    """Every visual of the robot under `root`/robot, posed over time `t`, tinted with `color`."""
    rr, rec = log.rr, log.rec
    for shape, pose in zip(visual.shapes, poses):
        path = f"{root}/robot/{paths.part(shape.name)}"
        rgba = _tint(shape.color, color, alpha=alpha)
        if shape.kind == "mesh":
            arch = rr.Mesh3D(vertex_positions=shape.vertices, triangle_indices=shape.triangles,
                             vertex_normals=shape.normals, albedo_factor=rgba)
        elif shape.kind == "box":
            arch = rr.Boxes3D(half_sizes=[shape.half_sizes], colors=[rgba], fill_mode="solid")
        elif shape.kind == "cylinder":
            arch = rr.Cylinders3D(lengths=[shape.length], radii=[shape.radius], colors=[rgba],
                                  fill_mode="solid")
        elif shape.kind == "capsule":
            arch = rr.Capsules3D(lengths=[shape.length], radii=[shape.radius], colors=[rgba],
                                 translations=[[0.0, 0.0, -0.5 * shape.length]], fill_mode="solid")
        else:  # sphere
            arch = rr.Ellipsoids3D(half_sizes=[[shape.radius] * 3], colors=[rgba], fill_mode="solid")
        rec.log(path, arch, static=True)
        log.poses(path, t, pose)


def log_scene(log: Logger, case: Case, s: CaseSeries, color, visual):
    """3D: robot, soles, support polygon, ZMP, CoM, CoPs and contact forces of one case."""
    rr, rec, robot = log.rr, log.rec, log.robot
    ref = case.reference
    t = s.t
    base = paths.world(s.slug)
    rec.log(base, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if visual is not None:
        _log_robot(log, base, t, color, visual, shape_poses(robot, visual, ref))
    for cname, corners in s.soles.items():
        path = f"{base}/soles/{paths.part(cname)}"
        closed = np.concatenate([corners, corners[:, :1]], axis=1)  # (N, 5, 3) world
        rec.log(path, rr.LineStrips3D.from_fields(colors=[GREY], radii=[0.002]), static=True)
        rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                         columns=rr.LineStrips3D.columns(strips=list(closed)))
    # Support polygon: one closed strip per sample, none while airborne.
    strips = [np.vstack([p, p[:1]]) for p in s.support_polygon if len(p)]
    lengths = np.array([1 if len(p) else 0 for p in s.support_polygon])
    path = f"{base}/support_polygon"
    rec.log(path, rr.LineStrips3D.from_fields(colors=[color], radii=[0.004]), static=True)
    if strips:
        rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                         columns=rr.LineStrips3D.columns(strips=strips).partition(lengths))
    ground = np.array([np.mean(p[:, 2]) if len(p) else np.nan for p in s.support_polygon])
    ground = np.where(np.isfinite(ground), ground, np.nanmin(ground) if np.any(np.isfinite(ground))
                      else 0.0)
    log.points(f"{base}/zmp", t, s.zmp, color=(220, 20, 60), radius=0.012, label="ZMP")
    log.points(f"{base}/com", t, s.com, color=(20, 20, 20), radius=0.015, label="CoM")
    log.points(f"{base}/com_ground", t, np.column_stack([s.com[:, :2], ground]), color=(90, 90, 90),
               radius=0.008, label="CoM on the ground")
    weight = max(robot.total_mass * 9.81, 1e-9)
    for cname, c in s.contacts.items():
        log.points(f"{base}/cop/{paths.part(cname)}", t, c.cop, color=color, radius=0.01,
                   label=f"CoP {cname}")
        ok = np.all(np.isfinite(c.cop), axis=1) & (c.fz > 0)
        path = f"{base}/force/{paths.part(cname)}"
        rec.log(path, rr.Arrows3D.from_fields(colors=[_lighter(color, 0.2)], radii=[0.004]),
                static=True)
        if np.any(ok):
            cols = rr.Arrows3D.columns(origins=c.cop[ok],
                                       vectors=c.force_world[ok] * (FORCE_LENGTH / weight))
            rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                             columns=cols.partition(ok.astype(int)))


def log_series(log: Logger, s: CaseSeries, color):
    t = s.t
    band = _lighter(color, 0.45)
    for j, joint in enumerate(s.joint_names):
        log.scalars(paths.q(s.slug, joint), t, s.q[:, j], color=color, name=s.label)
        log.scalars(paths.tau(s.slug, joint), t, s.tau[:, j], color=color, name=s.label)
        log.scalars(paths.tau_band(s.slug, joint, "low"), t, s.tau_low[:, j], color=band,
                    name=f"{s.label}: torque-speed band", width=1.0)
        log.scalars(paths.tau_band(s.slug, joint, "high"), t, s.tau_high[:, j], color=band,
                    name=f"{s.label}: torque-speed band", width=1.0)
        log.scalars(paths.power(s.slug, joint), t, s.power[:, j], color=color, name=s.label)
    for term in ENERGY_TERMS:
        log.scalars(paths.energy(s.slug, term), t, s.energy[term], color=color,
                    name=f"{s.label}: {ENERGY_LABELS[term]}")
    for cname, c in s.contacts.items():
        log.scalars(paths.contact(s.slug, cname, "fz"), t, c.fz, color=color, name=s.label)
        log.scalars(paths.contact(s.slug, cname, "ft"), t, c.ft, color=color, name=s.label)
        log.scalars(paths.contact(s.slug, cname, "cone_margin"), t, c.margin, color=color,
                    name=s.label)
    if s.contacts:
        log.scalars(paths.zmp_margin(s.slug), t, s.zmp_margin, color=color, name=s.label)
    for kind in RATIO_KINDS:
        log.scalars(paths.ratio(s.slug, kind), t, s.ratios[kind], color=color, name=s.label)


SIMULATED_TINT = 0.55  # the simulated robot and curves: the case colour, lighter by this much
SIMULATED_ALPHA = 0.6  # and the robot see-through, so the reference shows inside it
SIMULATED_3D_SAMPLES = 400  # at most this many poses of the simulated robot (plants step at 1 ms)


def log_simulated(log: Logger, s: CaseSeries, sim, color, visual):
    """The simulated motion of one case over its reference: robot and CoM in the case's 3D view,
    joint positions and applied torques beside the reference's in the joint panels."""
    light = _lighter(color, SIMULATED_TINT)
    name = f"{s.label}: simulated"
    root = paths.simulated_world(s.slug)
    stride = max(1, int(np.ceil(len(sim.t) / SIMULATED_3D_SAMPLES)))
    keep = np.unique(np.r_[np.arange(0, len(sim.t), stride), len(sim.t) - 1])
    if visual is not None:
        poses = shape_poses(log.robot, visual, _samples(sim, keep))
        _log_robot(log, root, sim.t[keep], light, visual, poses, alpha=SIMULATED_ALPHA)
    log.points(f"{root}/com", sim.t, sim.com, color=light, radius=0.015, label="CoM (simulated)")
    for j, joint in enumerate(sim.joint_names):
        log.scalars(paths.simulated_q(s.slug, joint), sim.t, sim.q[:, j], color=light, name=name, width=1.5)
        log.scalars(paths.simulated_tau(s.slug, joint), sim.t, sim.tau[:, j], color=light, name=name,
                    width=1.5)


def _samples(ref, keep: np.ndarray):
    """The reference at the sample indices `keep` (for drawing only)."""
    from dataclasses import fields, replace

    arrays = {f.name: getattr(ref, f.name)[keep] for f in fields(ref)
              if isinstance(getattr(ref, f.name), np.ndarray)}
    return replace(ref, wrenches={c: w[keep] for c, w in ref.wrenches.items()},
                   cop={c: p[keep] for c, p in ref.cop.items()}, **arrays)


def log_limits(log: Logger, series: list[CaseSeries], robot):
    t0 = min(float(s.t[0]) for s in series)
    t1 = max(float(s.t[-1]) for s in series)
    ends = np.array([t0, t1])
    for j, joint in enumerate(robot.joint_names):
        for side, value in (("lower", robot.lower[j]), ("upper", robot.upper[j])):
            if np.isfinite(value) and abs(value) < 1e10:
                log.scalars(paths.q_limit(joint, side), ends, np.full(2, value), color=GREY,
                            name=f"{side} limit", width=1.0)
    log.scalars(paths.RATIO_ONE, ends, np.ones(2), color=GREY, name="limit (ratio 1)", width=1.0)
