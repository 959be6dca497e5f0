"""`motionopt posture`: solve a study's statically stable postures and print them."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    p = sub.add_parser(
        "posture", help="solve the statically stable postures a study defines",
        description="Solve the `postures:` of a study (closest to `from`, centre of pressure inside "
                    "the supports, static torques within limits, targets met) and print them as "
                    "YAML joint values ready to paste into a study.",
        epilog="Example: motionopt posture studies/lift.yaml --name grasp",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study", help="study YAML file")
    p.add_argument("--name", action="append", help="posture to solve (repeatable; default: all)")
    p.add_argument("--json", action="store_true", help="print JSON instead of YAML")
    p.add_argument("--quiet", action="store_true", help="no IPOPT progress on stderr")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import json
    import sys

    import yaml

    from ..core.errors import FieldError, UserError
    from .posture import solve_posture
    from ..study.loader import load_study

    study = load_study(args.study)
    point = study.points[0]
    config = point.resolved()
    names = args.name or list(config.get("postures") or {})
    if not names:
        raise UserError("the study defines no postures (add a `postures:` section)", source=args.study)
    results, failed = {}, False
    for name in names:
        if name not in (config.get("postures") or {}):
            raise study.error(("postures",), f"no posture '{name}' (defined: "
                              f"{', '.join(config.get('postures') or {}) or 'none'})")
        try:
            spec, summary = solve_posture(config, name, None if args.quiet else sys.stderr)
        except FieldError as exc:
            raise study.locate(exc, point) from None
        results[name] = {"status": summary["status"], "iterations": summary["iterations"],
                         "max_constraint_violation_dense": summary["max_constraint_violation_dense"],
                         "posture": spec}
        failed |= summary["status"] != "converged"
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print(yaml.safe_dump({n: r["posture"] for n, r in results.items()}, sort_keys=False), end="")
        for n, r in results.items():
            print(f"# {n}: {r['status']} in {r['iterations']} iterations, worst dense violation "
                  f"{r['max_constraint_violation_dense']:.2g}", file=sys.stderr)
    return 1 if failed else 0
