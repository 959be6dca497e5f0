"""`motionopt post POINT...`: the post-processing stage again on finished points, alone.

Why: post checks improve with the toolbox more often than motions change, and a lift takes half
an hour to optimize (a study's `post:` options are part of its point hash: changing them is a new
point). The stage reads what the point saved
(config.yaml, reference.npz), writes post.json, and updates the point's result.json and
summary.json (with the checksums it vouches for) and the store's tables, so `status` and
`compare` show the new verdict. argparse only at import.
"""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "post", help="check finished points against the robot's limits again (post.json), without re-solving",
        description="Re-run the post-processing stage (limits between points, toppra, retiming, "
                    "ruckig transitions, geometry) on each POINT folder of a result store, from its "
                    "config.yaml and reference.npz. Writes post.json and updates the point's "
                    "result.json, summary.json and the store's summary tables. Exit 1 if a point's "
                    "checks fail, 2 on an input error.",
        epilog="Example: motionopt post runs/lift/1f52c27d7d13")
    p.add_argument("points", nargs="+", metavar="POINT", help="point folder (runs/<study>/<hash>)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    failed = 0
    for folder in map(Path, args.points):
        summary = repost(folder, progress=sys.stderr)
        if summary.get("post_error"):
            print(f"{folder}: post not run: {summary['post_error']}")
            failed += 1
        elif summary.get("post_ok"):
            print(f"{folder}: post ok: every check passes ({folder / 'post.json'})")
        else:
            print(f"{folder}: post FAILED: {summary.get('post_failure')} ({folder / 'post.json'})")
            failed += 1
    return 1 if failed else 0


POST_FIELDS = ("post_ok", "post_failure", "post_error")


def repost(folder, progress=None) -> dict:
    """Post-process the finished point in `folder` again; returns its post fields."""
    import json
    from pathlib import Path

    from ..core.atomic import write_text_atomic
    from ..core.checksums import folder_checksums, verify_beside
    from ..core.errors import UserError
    from ..core.phases import announce
    from ..runs.store import StudyStore

    folder = Path(folder)
    store, digest = StudyStore(folder.parent), folder.name
    state = store.inspect(digest) if folder.is_dir() else None
    if state is None or state.kind == "unfinished":
        raise UserError("not a finished point folder of a result store (no summary.json: run "
                        "`motionopt run` first)", source=str(folder))
    if not state.finished:
        raise UserError(f"corrupt point ({state.problem})", source=str(folder))
    for name in ("config.yaml", "reference.npz", "result.json"):
        if not (folder / name).is_file():
            raise UserError(f"the point has no {name} (it did not reach the post stage)", source=str(folder))
    with store.point_lock(digest) as got:
        if not got:
            raise UserError("a run is writing this point now; try again when it is done", source=str(folder))
        from ..study.point import saved_point_config

        study = saved_point_config(folder)  # read once into the schema, as run_point does
        from ..problem.robot import saved_robot
        from ..motion.reference import Reference

        verify_beside(folder / "reference.npz")
        ref = Reference.load(folder / "reference.npz")
        announce(progress, "post", f"{folder}: the robot of the point (from config.yaml and reference.npz)")
        # the robot the point was optimized for, from its files alone: no posture solve, no
        # problem built, no IPOPT after the optimizer
        robot = saved_robot(study.resolved_dict(), ref.meta.get("object"))
        from ..core.phases import Phases
        from .stage import post_stage

        fields: dict = {}
        with Phases(progress)("post", f"{folder}: checks against the robot's limits (between the "
                              "points, toppra, retiming, ruckig transitions from and to rest)"):
            post_stage(robot, study.post, ref, folder, fields, motion=study.motion, robot_source=study.robot)
        fields = {k: fields.get(k) for k in POST_FIELDS} | (
            {"post_phases": fields["post_phases"]} if "post_phases" in fields else {})  # a contact sequence
        result = json.loads((folder / "result.json").read_text(encoding="utf-8"))
        result.update(fields)
        write_text_atomic(folder / "result.json", json.dumps(result, indent=2, default=float))
        record = {**state.summary, **fields}
        record["files"] = folder_checksums(folder)
        store.write_summary(digest, record)
        store.write_tables()
    return fields
