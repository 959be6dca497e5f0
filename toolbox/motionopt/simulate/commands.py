"""`motionopt simulate`: argparse only at import; MuJoCo and fmpy are imported inside the handler."""

from __future__ import annotations

import argparse

from .choices import COLLISION_MODES, FRICTION_MODELS, GROUND_PRESETS, SOURCES
from .variants import VARIANTS


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="play a motion on a MuJoCo plant with a PD + feed-forward controller and a balance "
             "stabilizer: stays up or falls",
        description="Co-simulate RESULT (a run folder, an export folder, or a reference .npz): the "
                    "exported FMU (or the reference) feeds a joint PD + feed-forward controller, with a "
                    "balance stabilizer around it (--stabilizer off: the PD alone), that drives a MuJoCo "
                    "plant of the robot. Writes simulate.json (verdict and metrics) and "
                    "simulated.npz (the simulated motion) into RESULT (or --out). Settings come from the "
                    "point's `simulate:` study section; the options below override them.",
        epilog="Example: motionopt simulate runs/mini_kick/<hash> --robustness ground_soft --robustness delay_2ms",
    )
    p.add_argument("result", metavar="RESULT", help="run folder, export folder or reference .npz")
    p.add_argument("--out", metavar="DIR", help="folder for simulate.json and simulated.npz (default: RESULT)")
    p.add_argument("--source", choices=SOURCES,
                   help="reference source: the exported FMU, the reference itself, or auto (FMU if any)")
    p.add_argument("--fmu", metavar="FILE", help="this FMU as the reference source")
    p.add_argument("--ground", choices=tuple(GROUND_PRESETS), help="ground contact preset")
    p.add_argument("--friction", choices=FRICTION_MODELS, help="plant joint friction model")
    p.add_argument("--collision", choices=COLLISION_MODES,
                   help="ground contact of the soles only, or also the URDF collision meshes")
    p.add_argument("--stabilizer", choices=("on", "off"),
                   help="the balance stabilizer around the joint PD (default: on, docs/simulate.md)")
    p.add_argument("--hold", type=float, metavar="S", help="seconds simulated after the motion")
    p.add_argument("--plant-step", type=float, metavar="S", help="plant step (default 0.001 s)")
    p.add_argument("--control-rate", type=float, metavar="HZ", help="controller rate (default 1000 Hz)")
    p.add_argument("--robustness", action="append", choices=sorted(VARIANTS), metavar="VARIANT",
                   help=f"add a plant variant (repeat): {', '.join(VARIANTS)}")
    p.add_argument("--all-variants", action="store_true", help="every robustness variant")
    p.add_argument("--no-robustness", action="store_true", help="the nominal plant only")
    p.set_defaults(func=run)


# the options that override a study setting, checked by the stage's own rules (simulate.run.check_settings)
OPTIONS = {"plant_step": "--plant-step", "control_rate": "--control-rate", "hold": "--hold",
           "robustness": "--robustness"}


def given_options(args: argparse.Namespace) -> set:
    """The settings of OPTIONS the command line sets (--robustness only when no --all-variants or
    --no-robustness replaces it)."""
    given = {key for key in ("plant_step", "control_rate", "hold") if getattr(args, key) is not None}
    if args.robustness and not (args.all_variants or args.no_robustness):
        given.add("robustness")
    return given


def option_names(given: set, section=None) -> dict:
    """How errors name each setting: its option when given on the command line or when no study
    section sets it (`section`: the names the study's section sets; the option is how to change
    it), else the study's field."""
    return {key: option for key, option in OPTIONS.items() if key in given or key not in (section or {})}


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..study.point import saved_section
    from .run import settings_from, simulate_result
    from .stage import simulate_settings

    result = Path(args.result)
    simulate = saved_section(result, "simulate") if result.is_dir() else None  # into the schema
    section = simulate_settings(simulate) if simulate is not None else None
    robustness = None
    if args.all_variants:
        robustness = list(VARIANTS)
    elif args.no_robustness:
        robustness = []
    elif args.robustness:
        robustness = list(dict.fromkeys(args.robustness))
    given = given_options(args)
    settings = settings_from(section, source=args.source, ground=args.ground, friction=args.friction,
                             collision=args.collision, hold=args.hold, plant_step=args.plant_step,
                             control_rate=args.control_rate, robustness=robustness,
                             stabilizer=None if args.stabilizer is None else args.stabilizer == "on")
    report = simulate_result(result, settings, out_dir=args.out, fmu=args.fmu,
                             names=option_names(given, simulate.model_fields_set if simulate else None),
                             given=given)
    out = Path(args.out) if args.out else (result if result.is_dir() else result.parent)
    nominal = report["nominal"]
    print(f"{report['verdict']}: {'passed' if report['passed'] else 'failed'}"
          + ("" if report["passed"] else f" ({'; '.join(report['failures'])})"))
    print(f"  tracking error max {nominal['tracking']['max']:.4g} ({nominal['tracking']['joint']}, "
          f"t = {nominal['tracking']['time']:.3f} s), RMS {nominal['tracking']['rms']:.3g}; "
          f"saturated {100 * nominal['saturation']['fraction_any']:.1f}% of the time")
    for line in phase_lines(nominal.get("phases") or []):
        print(line)
    for r in report["robustness"]:
        print(f"  {r['name']}: {r['verdict']}" + ("" if r["passed"] else f" ({'; '.join(r['failures'])})"))
    print(out / "simulate.json")
    return 0 if report["passed"] else 1


def phase_lines(phases: list) -> list[str]:
    """One line per contact phase (a contact sequence): stays up, tracking max, the lowest sole
    corner of each foot in the air, each landing foot's speed and when it took load."""
    out = []
    for p in phases:
        text = f"  phase {p['name']}: {'stays up' if p['stays_up'] else 'FALLS'}"
        if p["tracking"]:
            text += f", tracking max {p['tracking']['max']:.3g}"
        text += "".join(f", {c} lowest corner {1e3 * a['clearance_min']:.2f} mm" for c, a in p["air"].items()
                        if a["clearance_min"] is not None)
        for c, d in (p.get("touch_down") or {}).items():
            text += f", {c} lands at {d['sole_speed']:.3g} m/s"
            if d["delay"] is not None:
                text += f", loaded {1e3 * d['delay']:+.0f} ms"
        out.append(text)
    return out
