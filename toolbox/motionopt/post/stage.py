"""The post stage of a point: reference.npz (and the robot the point was optimized for) ->
post.json and the summary's post fields. `motionopt run` (pipeline) and `motionopt post`
(post.commands) both run it."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import StorageError, UserError
from ..core.sections import section


def post_stage(robot, post, ref, out_dir: Path, summary: dict, *, motion, robot_source: str) -> None:
    """post.json and the summary's post fields (a UserError becomes `post_error`). `post`: the
    schema's `Post` section; `motion`: its `Motion` (a payload makes the transition into the start
    posture use the robot without it, loaded from `robot_source`, the study's `robot`). `robot`:
    the problem's (extra masses, carried object), the only thing of the problem the checks need,
    so that `motionopt post` can rerun them from the point folder (problem.robot.saved_robot)."""
    section(post, "post")
    section(motion, "motion")
    try:
        from . import post_process, write_post_report

        options = dict(post.checks)
        if post.retime_factor:
            options["retime_factors"] = [float(post.retime_factor)]
        unloaded = None  # the robot without the study's extra masses, for the transition into the start
        if motion.extra_masses or motion.object:
            from ..model import load_robot

            unloaded = load_robot(robot_source)
        report = post_process(ref, robot, options, robot_without_payload=unloaded)
        write_post_report(out_dir / "post.json", report)
        summary["post_ok"] = bool(report.get("ok"))
        failures = report.get("failures") or []
        summary["post_failure"] = describe_failure(failures[0]) if failures else None
        if report.get("phases"):  # a contact sequence: its figures per phase (post.phases)
            from .phases import summary_of

            summary["post_phases"] = summary_of(report["phases"])
    except StorageError:
        raise  # a full disk is not a post-processing result: the point stays unfinished
    except UserError as exc:
        summary["post_error"] = str(exc)


def describe_failure(entry: dict) -> str:
    """One line for a post.json `failures` entry: 'transition_to_start: torque ratio 1.3 on
    leg_right_5_joint at 0.12 s'."""
    who = entry.get("joint") or entry.get("contact")
    ratio, at = entry.get("worst_ratio"), entry.get("time")
    text = f"{entry.get('verdict')}: {entry.get('quantity')}"
    if ratio is not None:
        text += f" ratio {ratio:.4g}"
    if who:
        text += f" on {who}"
    if at is not None:
        text += f" at {at:.3g} s"
    if entry.get("note"):
        text += f" ({entry['note']})"
    return text
