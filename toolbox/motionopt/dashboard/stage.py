"""The dashboard stage of a study: finished point folders (reference.npz, summary.json,
simulated.npz) -> the sweep's comparison `.rrd`, one case per point, written next to the results.

Studies with `dashboard.enabled` (kick_friction, friction_sweep) get `<study dir>/comparison.rrd`
after their points finish (`runs/runner.py` calls `dashboard_stage` with the study's `dashboard`
section); labels say what each point changed ("friction.enabled=false").
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import UserError
from ..core.sections import section
from .options import compare_targets, matches
from .series import load_case


def dashboard_stage(study_dir: Path, points: list, robot, dashboard) -> Path | None:
    """The comparison `.rrd` of a study's finished points, or None when `dashboard` (the schema's
    `Dashboard` section) is off or no point has a reference. `points`: (overrides, folder) of
    every point; `compare_with` selects among them and adds other folders."""
    if not section(dashboard, "dashboard").enabled:
        return None
    selectors, others = compare_targets(dashboard.compare_with)
    if selectors:  # keep the points whose swept values match every selector
        points = [(o, f) for o, f in points if all(matches(o.get(k), v) for k, v in selectors)]
    return write_study_dashboard(study_dir, list(points) + others, robot)


def point_label(overrides: dict) -> str:
    if not overrides:
        return "result"
    return ", ".join(f"{k}={_fmt(v)}" for k, v in overrides.items())


def _fmt(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def write_study_dashboard(study_dir: Path, points: list, robot, *, with_robot: bool = True) -> Path | None:
    """`points`: (overrides dict, point folder) of the points to compare; those without a
    reference (failed before post-processing) are skipped. Returns the .rrd path or None."""
    from . import write_dashboard

    cases, summaries = [], []
    for overrides, folder in points:
        folder = Path(folder)
        if not (folder / "reference.npz").is_file():
            continue
        try:
            case = load_case(folder, point_label(overrides))
        except UserError:  # a corrupt point (status reports it) is left out, the others shown
            continue
        cases.append(case)
        summaries.append(case.summary)
    if not cases:
        return None
    return write_dashboard(cases, robot, Path(study_dir) / "comparison.rrd", summaries=summaries,
                           with_robot=with_robot)
