"""`motionopt dashboard` and `motionopt report`: argparse only here; rerun, matplotlib and
Pinocchio are imported inside the handlers so `motionopt --help` stays instant."""

from __future__ import annotations

import argparse

WEB_PORT = 9090  # rerun's own default for its web viewer
RESULT_HELP = "run folder (with reference.npz, optional summary.json) or reference .npz file"


def _add_inputs(p: argparse.ArgumentParser) -> None:
    p.add_argument("results", nargs="+", metavar="RESULT", help=RESULT_HELP)
    p.add_argument("--labels", nargs="+", metavar="LABEL",
                   help="one label per result (default: the point's swept values, else its study "
                        "name, else the folder name or file stem)")
    p.add_argument("--robot", metavar="ROBOT",
                   help="robot name under models/ or robot folder (default: the references' robot)")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "dashboard", help="compare results in a rerun dashboard (.rrd file, served, web viewer, or sent)",
        description="Compare motions (e.g. friction on vs off) in a rerun dashboard: the robot in "
                    "3D with support polygon and ZMP, joint angles, torques with the torque-speed "
                    "band, power, energy split, contact forces and cone margins.",
        epilog="Example: motionopt dashboard runs/kick_fr runs/kick_nofr --labels 'friction on' "
               "'friction off' --save kick.rrd")
    _add_inputs(p)
    sink = p.add_mutually_exclusive_group()
    sink.add_argument("--save", metavar="FILE.rrd",
                      help="write a .rrd file (open it with `rerun FILE.rrd`); the default when no "
                           "sink is given: reports/<study>.rrd, outside the result store")
    sink.add_argument("--serve", action="store_true",
                      help="serve over gRPC until Ctrl-C (localhost unless --bind says otherwise)")
    sink.add_argument("--web", action="store_true",
                      help="serve the rerun web viewer and the data until Ctrl-C, print the URL to open "
                           "in a browser (localhost unless --bind says otherwise)")
    sink.add_argument("--connect", nargs="?", const="", metavar="ADDR",
                      help="send to a running viewer (default rerun+http://127.0.0.1:9876/proxy; "
                           "ADDR: URL, host:port or port)")
    p.add_argument("--no-robot-3d", dest="with_robot", action="store_false",
                   help="leave out the robot meshes (smaller file; soles, ZMP and CoM stay)")
    p.add_argument("--bind", metavar="ADDR", default=None,
                   help="with --serve or --web: address of the data server, host[:port] "
                        "(default 127.0.0.1:9876)")
    p.add_argument("--web-port", metavar="PORT", type=int, default=None,
                   help="with --web: port of the web viewer on the same host (default 9090)")
    p.set_defaults(func=_dashboard)

    r = subparsers.add_parser(
        "report", help="write PNG plots, a filmstrip and report.md comparing results",
        description="Write a static comparison report: PNG plots (no display needed) of the "
                    "dashboard's series, filmstrip.png (the robot at a few instants, rendered "
                    "offscreen by MuJoCo through EGL or OSMesa) and report.md with the table of "
                    "figures.",
        epilog="Example: motionopt report runs/kick_fr runs/kick_nofr --out reports/kick")
    _add_inputs(r)
    r.add_argument("--out", metavar="DIR",
                   help="output folder (created; default: reports/<study>, outside the result store)")
    r.set_defaults(func=_report)


def _load(args):
    """(cases, robot) from the command line, every mistake as one UserError."""
    from dataclasses import replace

    from ..core.errors import UserError
    from ..model import load_robot
    from .series import load_case

    if args.labels is not None and len(args.labels) != len(args.results):
        raise UserError(f"{len(args.labels)} labels for {len(args.results)} results")
    labels = args.labels or [None] * len(args.results)
    results = _results(args.results)
    if args.labels is not None and len(results) != len(args.results):
        raise UserError("--labels given, but some results are report folders (see above); "
                        "name the point folders only")
    cases = [load_case(path, label) for path, label in zip(results, labels)]
    robots = sorted({c.reference.robot for c in cases})
    if args.robot is None and len(robots) > 1:
        raise UserError(f"results are for different robots ({', '.join(robots)}); "
                        "compare results of one robot")
    robot = load_robot(args.robot or robots[0])
    if args.labels is None:  # label by what each point changed; then make labels distinct
        cases = [replace(c, label=label) for c, label in zip(cases, default_labels(cases))]
        seen: dict[str, int] = {}
        renamed = []
        for c in cases:
            seen[c.label] = seen.get(c.label, 0) + 1
            label = c.label if seen[c.label] == 1 else f"{c.label} ({seen[c.label]})"
            renamed.append(replace(c, label=label))
        cases = renamed
    return cases, robot


def _results(paths: list) -> list:
    """The RESULT arguments without the report folders a glob like `runs/kick/*/` may also match
    (they hold report.md and no reference.npz); each one skipped is said on stderr."""
    import sys
    from pathlib import Path

    kept = []
    for item in paths:
        path = Path(item)
        if path.is_dir() and not (path / "reference.npz").is_file() and (path / "report.md").is_file():
            print(f"skipping {item}: a report folder, not a result", file=sys.stderr)
            continue
        kept.append(item)
    if not kept:
        from ..core.errors import UserError

        raise UserError("no results to compare (only report folders were given)")
    return kept


def default_labels(cases) -> list[str]:
    """Per case: its swept values ('friction.enabled=false'), else its study name, else its
    current label (folder name or file stem); prefixed by the study name when the cases come
    from several studies."""
    from ..study.sweep import point_label

    studies = {c.summary.get("study") for c in cases if c.summary.get("study")}
    labels = []
    for c in cases:
        overrides = c.summary.get("overrides") or {}
        study = c.summary.get("study")
        if overrides:
            label = point_label(overrides)
            if len(studies) > 1 and study:
                label = f"{study}: {label}"
        else:
            label = study or c.label
        labels.append(label)
    return labels


def default_name(cases) -> str:
    """reports/<this>: the cases' common study name, else 'comparison'."""
    studies = {c.summary.get("study") for c in cases}
    return studies.pop() if len(studies) == 1 and None not in studies else "comparison"


def _dashboard(args) -> int:
    from ..core.errors import UserError

    if args.bind is not None and not (args.serve or args.web):
        raise UserError("--bind only goes with --serve or --web")
    if args.web_port is not None and not args.web:
        raise UserError("--web-port only goes with --web")
    cases, robot = _load(args)
    from . import rerun_dashboard as rd

    if not (args.save or args.serve or args.web or args.connect is not None):
        from ..core.paths import reports_dir, shown_path

        args.save = shown_path(reports_dir(default_name(cases)).with_suffix(".rrd"))
    if args.save:
        path = rd.write_dashboard(cases, robot, args.save, with_robot=args.with_robot)
        print(f"wrote {path} ({len(cases)} cases); open it with: rerun {path}")
    elif args.serve:
        rd.serve_dashboard(cases, robot, bind=args.bind, with_robot=args.with_robot)
    elif args.web:
        rd.serve_dashboard(cases, robot, bind=args.bind, with_robot=args.with_robot,
                           web_port=WEB_PORT if args.web_port is None else args.web_port)
    else:
        url = rd.connect_dashboard(cases, robot, args.connect or None, with_robot=args.with_robot)
        print(f"sent {len(cases)} cases to {url}")
    return 0


def _report(args) -> int:
    cases, robot = _load(args)
    from .report import write_report

    if not args.out:
        from ..core.paths import reports_dir, shown_path

        args.out = shown_path(reports_dir(default_name(cases)))
    import sys

    notes: list[str] = []
    paths = write_report(cases, robot, args.out, notes=notes)
    for note in notes:
        print(note, file=sys.stderr)
    strip = any(p.name == "filmstrip.png" for p in paths)
    print(f"wrote {paths[0]}, {len(paths) - 1 - strip} plots" + (" and filmstrip.png" if strip else "")
          + f" in {args.out}")
    return 0
