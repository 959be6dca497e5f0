"""`motionopt run | validate | status | compare`: argparse only at import; work inside the handlers."""

from __future__ import annotations

import argparse
import json
import sys


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="solve a study (every point of its sweep) into a result store",
        description="Solve every point of STUDY in parallel into DIR (one folder per point, named by "
                    "its hash). Finished points are skipped, so re-running resumes an interrupted "
                    "sweep. Exit 2 on a study error, 1 if any point failed or timed out.",
        epilog="Example: motionopt run studies/kick.yaml --workers 2 --out runs/kick",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study", metavar="STUDY", help="study YAML file")
    p.add_argument("--out", metavar="DIR", help="result store (default: runs/<study name> here)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="local point processes at once (default: the number of cores)")
    where.add_argument("--scheduler", metavar="ADDR", help="run on an existing Dask cluster, e.g. tcp://host:8786")
    where.add_argument("--dask-local", type=int, metavar="N", help="start a Dask LocalCluster of N workers")
    p.add_argument("--retry-failed", action="store_true", help="solve failed and timed-out points again")
    p.add_argument("--only", metavar="HASH", help="run only the point whose hash starts with HASH")
    p.add_argument("--max-points", type=int, metavar="N",
                   help="accept a sweep of up to N points (default 10000, or $MOTIONOPT_MAX_SWEEP_POINTS)")
    p.add_argument("--runner", metavar="MODULE:FUNCTION",
                   help="point runner (default: motionopt.pipeline:run_point); for tests and custom pipelines")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print the run report as JSON on stdout")
    p.set_defaults(func=run)

    p = subparsers.add_parser(
        "validate", help="check a study file without solving it",
        description="Load STUDY (and the files it extends), validate every field and every sweep "
                    "point, and check joint, frame, contact and posture names against the robot. "
                    "Each problem is one line 'file:line: field: message'; exit 2 if any.",
        epilog="Example: motionopt validate studies/kick.yaml --json")
    p.add_argument("study", metavar="STUDY", help="study YAML file")
    p.add_argument("--build", action="store_true",
                   help="also build each point's optimization problem (no solve), to catch what only "
                        "the optimizer checks")
    p.add_argument("--max-points", type=int, metavar="N",
                   help="accept a sweep of up to N points (default 10000, or $MOTIONOPT_MAX_SWEEP_POINTS)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.set_defaults(func=validate)

    p = subparsers.add_parser(
        "status", help="show the points of a result store and their status",
        description="Count the points of the study stored in DIR by status (converged, infeasible, "
                    "max_iterations, failed, timeout, unfinished, not started) and list failures.",
        epilog="Example: motionopt status runs/kick --json")
    p.add_argument("dir", metavar="DIR", help="result store written by motionopt run")
    p.add_argument("--json", action="store_true", help="print the status as JSON on stdout")
    p.set_defaults(func=status)

    p = subparsers.add_parser(
        "compare", help="tabulate the points of one or more result stores side by side",
        description="Print one row per finished point of each DIR (a result store or a single point "
                    "folder): swept parameters, status, criterion terms, final time, iterations...",
        epilog="Example: motionopt compare runs/kick runs/kick_nofriction --columns hash,status,objective")
    p.add_argument("dirs", metavar="DIR", nargs="+", help="result stores or point folders")
    p.add_argument("--columns", metavar="COLS", action="append",
                   help="comma-separated columns to show (repeatable; default: a useful selection)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON on stdout")
    p.set_defaults(func=compare)


# ---- handlers ---------------------------------------------------------------------------------


def run(args: argparse.Namespace) -> int:
    from ..study.checks import check_linear_solvers, check_robot_names
    from .executor import check_workers
    from ..study.loader import load_study
    from .runner import DEFAULT_RUNNER, run_study

    check_workers(args.workers, "--workers")  # before the study is read: a flag's mistake first
    check_workers(args.dask_local, "--dask-local")
    study = load_study(args.study, max_points=_max_points(args))
    check_robot_names(study)
    check_linear_solvers(study)
    report = run_study(study, args.out, runner=args.runner or DEFAULT_RUNNER, workers=args.workers,
                       scheduler=args.scheduler, dask_local=args.dask_local,
                       retry_failed=args.retry_failed, only=args.only, progress=not args.quiet)
    for digest, problem in report.corrupt.items():
        print(f"motionopt run: point {digest}: was corrupt ({problem}); solved again", file=sys.stderr)
    for point in report.failed:
        record = report.records[point.hash]
        print(f"motionopt run: point {point.hash} ({point.label}): {record['status']}: "
              f"{_point_error(study, point, record)}", file=sys.stderr)
    for digest in report.busy:
        print(f"motionopt run: point {digest}: being solved by another process, not run",
              file=sys.stderr)
    if args.json:
        print(json.dumps(report.to_json(), indent=2))
    elif not args.quiet:
        from .report import final_lines

        lines = final_lines(study.name, report.out, report.selected, report.records, ran=report.ran,
                            skipped=report.skipped)
        print("\n".join(lines), file=sys.stderr)
    return report.exit_code


def _max_points(args) -> int | None:
    from ..core.errors import UserError

    value = getattr(args, "max_points", None)
    if value is not None and value < 1:
        raise UserError(f"must be >= 1, got {value}", field="--max-points")
    return value


def _point_error(study, point, record) -> str:
    from ..core.errors import FieldError

    if record.get("error_path"):
        message = str(record.get("error") or "")
        prefix = _dotted(record["error_path"]) + ": "
        message = message[len(prefix):] if message.startswith(prefix) else message
        return str(study.locate(FieldError(tuple(record["error_path"]), message), point))
    return str(record.get("error") or "no reason recorded (see the point's point.log)")


def _dotted(path) -> str:
    from ..core.errors import dotted_path

    return dotted_path(tuple(path))


def validate(args: argparse.Namespace) -> int:
    from ..core.errors import UserError
    from ..study.checks import check_linear_solvers, check_robot_names
    from ..study.diagnostics import StudyError
    from ..study.loader import load_study

    try:
        study = load_study(args.study, max_points=_max_points(args))
        robots = check_robot_names(study)
        check_linear_solvers(study)
        if getattr(args, "build", False):
            _build_points(study, robots)
    except StudyError as exc:
        problems = [str(p) for p in exc.problems]
    except UserError as exc:
        problems = [str(exc)]
    else:
        problems = []
    if problems:
        if args.json:
            print(json.dumps({"ok": False, "study": args.study, "errors": problems}, indent=2))
        else:
            for line in problems:
                print(f"motionopt validate: error: {line}", file=sys.stderr)
        return 2
    info = {
        "ok": True, "study": str(study.path), "name": study.name, "robot": study.config.robot,
        "files": [str(d.source) for d in study.files],
        "swept": list(study.swept),
        "points": [{"hash": p.hash, "index": p.index, "overrides": dict(p.overrides)} for p in study.points],
        "external_paths": [{"field": e.field, "value": e.value, "resolved": str(e.resolved),
                            "where": e.where} for e in study.external_paths],
    }
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    n = len(study.points)
    print(f"{study.path}: ok: study '{study.name}', robot {study.config.robot}, "
          f"{n} point{'s' if n != 1 else ''}")
    for doc in study.files[1:]:
        print(f"  extends {doc.source}")
    if study.swept:
        print(f"  swept: {', '.join(study.swept)}")
    for ext in study.external_paths:
        print(f"  note: {ext.describe()}")
    return 0


def _build_points(study, robots) -> None:
    """Build every point's problem with the optimizer; its FieldErrors become located problems.

    Postures the study solves for itself (`postures:`) are not solved here: a motion naming one is
    built from that posture's `from` posture instead (same field, same line for errors).
    """
    import copy

    from ..core.errors import FieldError
    from ..problem.build import build_problem
    from ..study.diagnostics import StudyError

    problems, seen = [], set()
    for point in study.points:
        config = copy.deepcopy(point.resolved())
        solved = config.get("postures") or {}
        for key in ("initial_posture", "final_posture"):
            name = config["motion"].get(key)
            if isinstance(name, str) and name in solved:
                config["motion"][key] = solved[name]["from"]
        try:
            build_problem(config, robot=robots[point.config.robot])
        except FieldError as exc:
            err = study.locate(exc, point)
            if str(err) not in seen:
                seen.add(str(err))
                problems.append(err)
    if problems:
        raise StudyError(problems)


def status(args: argparse.Namespace) -> int:
    from .report import store_status

    info = store_status(args.dir)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    counts = ", ".join(f"{n} {s.replace('_', ' ')}" for s, n in info["counts"].items() if n) or "no points"
    running = f"running (pid {info['running_pid']})" if info["running_pid"] else "not running"
    print(f"{info['dir']}: study '{info['study'] or '?'}', {info['total']} points: {counts}; {running}")
    post = ", ".join(f"{n} {k}" for k, n in info["post"].items() if n)
    if post:
        print(f"  post-processing: {post}")
    for item in info["failed"]:
        label = f" ({item['label']})" if item["label"] else ""
        print(f"  {item['hash']}{label}: {item['status']}: {item['error']}")
    for item in info["post_failed"]:
        label = f" ({item['label']})" if item["label"] else ""
        print(f"  {item['hash']}{label}: post {item['post']}")
    for item in info["corrupt"]:
        print(f"  {item['hash']}: corrupt ({item['problem']}); solved again by the next run")
    for digest in info["unfinished"]:
        why = "being solved" if info["running_pid"] else "redone by the next run"
        print(f"  {digest}: unfinished ({why})")
    for item in info["exports_changed"]:
        print(f"  {item['hash']}: exports differ from the run's ({item['problem']}); "
              f"rewrite them with motionopt export")
    for digest in info["other"]:
        print(f"  {digest}: not a point of the study's last run")
    return 0


def compare(args: argparse.Namespace) -> int:
    from .report import compare_rows, format_table

    columns = [c.strip() for group in (args.columns or []) for c in group.split(",") if c.strip()]
    cols, rows = compare_rows(args.dirs, columns or None)
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(format_table(cols, rows))
    return 0
