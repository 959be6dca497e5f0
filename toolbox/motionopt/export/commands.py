"""`motionopt export`: argparse only at import; the work is imported inside the handler."""

from __future__ import annotations

import argparse

from .options import END_BEHAVIOURS, FORMATS, INTERPOLATIONS


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export",
        help="write a motion reference as controller tables or FMI co-simulation FMUs",
        description="Export RESULT (a run folder holding reference.npz, or a .npz file) as CSV + JSON "
                    "sidecar, OpenHRP SequencePlayer pattern files, or FMI 2.0 / 3.0 co-simulation "
                    "FMUs that play the motion.",
        epilog="Example: motionopt export runs/kick --format fmu3 --interpolation hermite --end hold",
    )
    p.add_argument("result", metavar="RESULT", help="run folder containing reference.npz, or a .npz file")
    p.add_argument("--format", dest="formats", action="append", choices=FORMATS, metavar="FORMAT",
                   help=f"one of {', '.join(FORMATS)}; repeat for several (default: csv and fmu2)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: RESULT/export)")
    p.add_argument("--name", default="reference", help="base name of the written files (default: reference)")
    p.add_argument("--rate", type=float, metavar="HZ", help="resample on a uniform grid at HZ before export")
    p.add_argument("--interpolation", choices=INTERPOLATIONS, default="hermite",
                   help="FMU interpolation between samples, also used by --rate (default: hermite)")
    p.add_argument("--end", choices=END_BEHAVIOURS, default="hold",
                   help="FMU behaviour after the last sample (default: hold)")
    p.add_argument("--time-offset", type=float, default=0.0, metavar="S",
                   help="FMU default time offset: outputs play the table at time - S (default: 0)")
    p.add_argument("--source-only", action="store_true",
                   help="FMUs with sources/ only, no compiled binary (no C compiler needed)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..core.errors import UserError
    from ..motion.reference import Reference
    from . import DEFAULT_FORMATS, export_reference

    result = Path(args.result)
    if result.is_dir():
        npz = result / "reference.npz"
        if not npz.is_file():
            raise UserError("no reference.npz in this run folder (has post-processing run?)", source=str(result))
        default_out = result / "export"
    elif result.suffix == ".npz" or result.is_file():
        npz = result
        default_out = result.parent / "export"
    else:
        raise UserError("no such run folder or .npz file", source=str(result))
    reference = Reference.load(npz)
    out = Path(args.out) if args.out else default_out
    written = export_reference(reference, out, args.formats or DEFAULT_FORMATS, name=args.name,
                               rate=args.rate, interpolation=args.interpolation, end=args.end,
                               time_offset=args.time_offset, source_only=args.source_only)
    for path in written:
        print(path)
    return 0
