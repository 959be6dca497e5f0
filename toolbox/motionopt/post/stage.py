"""The post stage of a point: reference.npz (and the robot the point was optimized for) ->
post.json and the summary's post fields. `motionopt run` (pipeline) and `motionopt post`
(post.commands) both run it."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import StorageError, UserError


def post_stage(robot, config, post_cfg, ref, out_dir: Path, summary: dict) -> None:
    """post.json and the summary's post fields (a UserError becomes `post_error`). `robot`: the
    problem's (extra masses, carried object), the only thing of the problem the checks need, so
    that `motionopt post` can rerun them from the point folder (problem.build.saved_robot)."""
    try:
        from . import post_process, write_post_report

        options = dict(post_cfg.get("checks") or {})
        if post_cfg.get("retime_factor"):
            options["retime_factors"] = [float(post_cfg["retime_factor"])]
        unloaded = None  # the robot without the study's extra masses, for the transition into the start
        motion = config.get("motion") or {}
        if motion.get("extra_masses") or motion.get("object"):
            from ..model import load_robot

            unloaded = load_robot(config["robot"])
        report = post_process(ref, robot, options, robot_without_payload=unloaded)
        write_post_report(out_dir / "post.json", report)
        summary["post_ok"] = bool(report.get("ok"))
        failures = report.get("failures") or []
        summary["post_failure"] = describe_failure(failures[0]) if failures else None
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
