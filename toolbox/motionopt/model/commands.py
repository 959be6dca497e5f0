"""`motionopt check-model`: compare a robot's symbolic dynamics with Pinocchio (argparse only here)."""

from __future__ import annotations

import argparse

_DESCRIPTIONS = {
    "rnea": "inverse dynamics tau(q, v, a)",
    "rnea_fext": "inverse dynamics with contact wrenches",
    "drnea_dq": "d tau / d q (tangent space)",
    "drnea_dv": "d tau / d v",
    "drnea_da": "d tau / d a (mass matrix)",
    "frame_placement": "world placement of every frame",
    "frame_velocity": "frame twists, local and world-aligned",
    "frame_acceleration": "frame spatial accelerations, local",
    "com": "centre of mass",
    "jacobian_transpose": "J_f^T w of a contact frame",
    "support_base": "base held by a contact: frame pose, zero twist and acceleration",
    "support_wrench": "contact wrench balancing the base rows",
}


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "check-model",
        help="compare a robot's symbolic dynamics with Pinocchio at random states",
        description="Load models/<robot>, evaluate the CasADi dynamics (inverse dynamics, its "
                    "derivatives, frames, centre of mass, support base) at seeded random states and "
                    "compare with Pinocchio. Exit 1 if any relative error exceeds 1e-8.",
        epilog="Example: motionopt check-model models/talos --samples 50 --json",
    )
    p.add_argument("robot", help="robot folder, its robot.yaml, or a name under models/")
    p.add_argument("--json", action="store_true", help="print the errors as one JSON object")
    p.add_argument("--samples", type=_positive_int, default=20, metavar="N",
                   help="number of random states (default 20)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.set_defaults(func=run_check_model)


def run_check_model(args) -> int:
    import json

    from ..dynamics.check import TOLERANCE, check_model
    from .loader import load_robot

    robot = load_robot(args.robot)
    result = check_model(robot, samples=args.samples, seed=args.seed)
    errors = {k: v for k, v in result.items() if k.startswith("max_")}
    failed = [k for k, v in errors.items() if not v <= TOLERANCE]
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{robot.name}: nv {result['nv']}, {result['samples']} random states (seed {args.seed}); "
              "relative error max|ours - pinocchio| / max(1, max|pinocchio|)")
        width = max(len(k) - 4 for k in errors)
        for key, value in errors.items():
            name = key[4:]
            flag = "ok" if value <= TOLERANCE else "FAIL"
            print(f"  {name:<{width}}  {value:9.2e}  {flag:4}  {_DESCRIPTIONS.get(name, '')}")
        print(f"{'all' if not failed else len(failed)} quantities "
              f"{'within' if not failed else 'above'} {TOLERANCE:g}")
    return 1 if failed else 0
