"""The summary's geometry fields of a solved point: what the motion's geometry really is."""

from __future__ import annotations

import time


def geometry_summary(problem, sol, ver, progress) -> dict:
    """What the motion's geometry really is (1 kHz, coal and Pinocchio: geometry.report): the
    minimum self distance and ground clearance, and a carried object's grasp drift (from `ver`,
    the dense check)."""
    from ..core.phases import announce
    from .report import RATE, motion_geometry

    started = time.perf_counter()
    out = motion_geometry(problem, sol)
    if problem.object is not None:
        out["object"] = {**problem.object, "drift": ver.object_drift,
                         "drift_rotation": ver.object_drift_rotation}
    parts = []
    if "min_self_distance" in out:
        d = out["self_distance"]
        parts.append(f"min self distance {out['min_self_distance'] * 1000:.1f} mm ({d['pair']}, t={d['time']:.3f} s)")
    if "min_ground_clearance" in out:
        c = out["ground_clearance"]
        parts.append(f"min ground clearance {out['min_ground_clearance'] * 1000:.2f} mm ({c['contact']} "
                     f"{c['corner']}, t={c['time']:.3f} s)")
    if parts:
        announce(progress, "geometry", f"at {RATE:g} Hz (coal, Pinocchio): " + "; ".join(parts)
                 + f" [{time.perf_counter() - started:.1f} s]")
    return out
