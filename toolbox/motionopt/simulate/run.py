"""The simulation stage: find a result's inputs, play it on the plant (nominal and robustness
variants), write `simulate.json` and `simulated.npz`.

RESULT is a run folder (reference.npz, config.yaml, export/ with FMUs), an export folder (the CSV
and its sidecar, and/or FMUs with resources/plant.json) or a reference .npz. The plant is built
from the plant section the export carries (`simulate.params`); the reference source is the FMU
when there is one (`source: auto`), else the reference itself.
"""

from __future__ import annotations

import json
import sys
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import UserError
from .phases import describe as describe_phases
from .summary import variant_entry
from .targets import targets_of

SIMULATE_FORMAT = "motionopt.simulate/1"
SETTINGS_DEFAULTS = {
    "source": "auto", "plant_step": 0.001, "control_rate": 1000.0, "settle": 0.5, "hold": 1.0,
    "ground": "default", "friction": "eq4", "collision": "soles", "gains": {},
    "record_rate": None, "robustness": [], "tolerances": {}, "stop_on_fall": True,
    "stabilizer": True,
}
# what the plant leaves out, said in simulate.json
NOT_SIMULATED = {
    "soles": ["self-collision and ground contact of bodies other than the soles (collision: meshes "
              "adds the URDF collision meshes)", "rotor inertia (armature), gear elasticity"],
    "meshes": ["rotor inertia (armature), gear elasticity"],
}


@dataclass
class Inputs:
    """What one RESULT gives the stage."""

    reference: object          # motionopt.motion.reference.Reference (the motion to track)
    plant: dict                # plant section
    fmus: list                 # exported FMUs, FMI 2 first
    config: dict | None        # the point's resolved study config (run folders)
    out_dir: Path
    label: str
    schedule: object = None    # contact phases read from the exported files (simulate.phases)


def check_settings(settings: dict, names: dict | None = None, given=()) -> None:
    """The settings' numbers, variant names and clock (simulate.options.clock_problems) before
    anything is read or built: the study's own values were checked when it loaded, command-line
    overrides were not. `names`: how errors name each setting (the CLI's options; default the
    study's fields); `given`: the settings set on the command line, named first when two clash."""
    import math

    from .choices import VARIANTS
    from .options import STUDY_NAMES, clock_problems

    names = {**STUDY_NAMES, **(names or {})}
    for key in ("plant_step", "control_rate", "settle", "hold"):
        value = settings.get(key)
        positive = key in ("plant_step", "control_rate")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or value < 0 or (value == 0 and positive):
            raise UserError(f"got {value!r} (expected a finite number {'> 0' if positive else '>= 0'})",
                            field=names[key])
    for name in settings["robustness"]:
        if name not in VARIANTS:
            from ..core.errors import did_you_mean

            raise UserError(f"unknown robustness variant '{name}'{did_you_mean(name, VARIANTS)}",
                            field=names["robustness"])
    for key, message in clock_problems(float(settings["plant_step"]), float(settings["control_rate"]),
                                       settings["robustness"], names=names)[:1]:
        other = "control_rate" if key == "control_rate" else "robustness"  # the clash is with the plant step
        key = "plant_step" if "plant_step" in given and other not in given else other
        raise UserError(message, field=names[key])


def check_steps(settings: dict, duration: float, names: dict | None = None, given=()) -> None:
    """The clock over settle + `duration` + hold within its bounds (simulate.options.span_problems)
    before the plant is built: a --plant-step of 1e-12 s or a --control-rate of 1e-6 Hz would never
    end. `names`, `given` as for `check_settings`."""
    from .options import STUDY_NAMES, span_problems

    names = {**STUDY_NAMES, **(names or {})}
    span = float(settings["settle"]) + float(duration) + float(settings["hold"])
    for key, message in span_problems(float(settings["plant_step"]), float(settings["control_rate"]), span,
                                      names=names)[:1]:
        if key not in given:  # a long --hold makes it large
            key = next((k for k in ("hold", "settle") if k in given), key)
        raise UserError(message, field=names[key])


def settings_from(section: dict | None, **overrides) -> dict:
    """Simulation settings: defaults, then a study's `simulate:` section, then overrides (None =
    keep)."""
    out = {**SETTINGS_DEFAULTS, **{k: v for k, v in (section or {}).items() if k != "enabled"}}
    out.update({k: v for k, v in overrides.items() if v is not None})
    return out


# ---- inputs ----------------------------------------------------------------------------------

def _fmu_plant(path: Path) -> dict | None:
    from ..export.fmu.table import PLANT_FILE

    try:
        with zipfile.ZipFile(path) as zf:
            if f"resources/{PLANT_FILE}" in zf.namelist():
                return json.loads(zf.read(f"resources/{PLANT_FILE}").decode())
    except (OSError, zipfile.BadZipFile, ValueError):
        return None
    return None


def _fmus(folder: Path) -> list[Path]:
    return sorted(folder.glob("*_fmi2.fmu")) + sorted(folder.glob("*_fmi3.fmu"))


def find_inputs(result: str | Path) -> Inputs:
    """Locate the reference, plant section, FMUs and config of a RESULT (see the module doc)."""
    import yaml

    from ..motion.reference import Reference

    path = Path(result)
    config = None
    if path.is_dir() and (path / "reference.npz").is_file():
        reference = Reference.load(path / "reference.npz")
        if (path / "config.yaml").is_file():
            config = yaml.safe_load((path / "config.yaml").read_text(encoding="utf-8"))
        fmus = _fmus(path / "export")
        out_dir, label = path, path.name
        sidecars = sorted((path / "export").glob("*.csv.json"))
    elif path.is_dir():
        from ..export.tables import read_csv

        csvs = sorted(path.glob("*.csv"))
        fmus = _fmus(path)
        if not csvs and not fmus:
            raise UserError("neither a run folder (reference.npz) nor an export folder (CSV or FMU)",
                            source=str(path))
        if not csvs:
            raise UserError("this export folder has FMUs but no CSV table: the metrics need the "
                            "reference's base motion (export csv too, or give the run folder)",
                            source=str(path))
        reference = read_csv(csvs[0])
        sidecars = [csvs[0].with_name(csvs[0].name + ".json")]
        out_dir, label = path, path.name
    elif path.is_file() and path.suffix == ".npz":
        reference = Reference.load(path)
        fmus, sidecars = [], []
        out_dir, label = path.parent, path.stem
    else:
        raise UserError("no such run folder, export folder or .npz file", source=str(path))

    plant = reference.meta.get("plant")
    for side in sidecars:
        if plant is None and side.is_file():
            try:
                plant = json.loads(side.read_text(encoding="utf-8")).get("plant")
            except (OSError, ValueError) as exc:
                raise UserError(f"unreadable sidecar ({exc})", source=str(side)) from None
    for fmu in fmus:
        if plant is None:
            plant = _fmu_plant(fmu)
    if plant is None:
        plant = _plant_from_robot(reference, config, str(path))
    from .phases import schedule_of

    schedule = schedule_of(reference, sidecars[0].parent if sidecars else None, str(path))
    return Inputs(reference=reference, plant=plant, fmus=fmus, config=config, out_dir=out_dir,
                  label=label, schedule=schedule)


def _plant_from_robot(reference, config, source: str) -> dict:
    """A plant section for a reference saved without one: from its robot id (and the point's
    extra masses when the config is there)."""
    from ..model import load_robot
    from .params import plant_section

    try:
        robot = load_robot(config["robot"] if config else reference.robot)
    except UserError as exc:
        raise UserError(f"no plant section in the result and its robot cannot be loaded ({exc})",
                        source=source) from None
    meta = dict(reference.meta)
    if config and "extra_masses" not in meta:
        meta["extra_masses"] = (config.get("motion") or {}).get("extra_masses") or []
    if config and "c_r" not in meta:
        meta["c_r"] = (config.get("friction") or {}).get("c_r")
    return plant_section(robot, reference, meta)


# ---- one run ----------------------------------------------------------------------------------

def _source(kind: str, inputs: Inputs, fmu: Path | None):
    from .sources import FmuSource, TableSource

    if kind == "fmu":
        return FmuSource(fmu, inputs.reference.joint_names)
    return TableSource(inputs.reference)


def make_controller(robot, reference, settings: dict, schedule=None):
    """(controller, its joint PD, per-joint origin of the gains): the PD of robot.yaml and
    settings["gains"], inside the stabilizer when settings["stabilizer"] is on and the robot
    stands on contacts with a free base (a fixed arm has nothing to balance); `schedule`: the
    contact phases its supports follow (None: the loaded contacts)."""
    from .controller import controller_gains

    joint_pd, origin = controller_gains(robot, settings.get("gains") or {})
    if settings.get("stabilizer") and robot.floating_base and robot.contacts:
        from .stabilizer import Stabilizer, stabilizer_gains

        return (Stabilizer(joint_pd, robot, reference, stabilizer_gains(robot), schedule=schedule),
                joint_pd, origin)
    return joint_pd, joint_pd, origin


def play(inputs: Inputs, robot, settings: dict, *, variant: str | None = None, fmu: Path | None = None,
         progress=None, controller=None):
    """One co-simulation of `inputs` on the plant (nominal or a robustness variant), with
    `controller` (default: `make_controller`'s). Returns (trace, metrics, plant)."""
    from .master import cosimulate
    from .metrics import FallMonitor, TOLERANCE_DEFAULTS, evaluate
    from .params import payload
    from .options import PlantOptions
    from .plant import MujocoPlant
    from .variants import split

    ref = inputs.reference
    changes, delay = split(variant) if variant else ({}, None)
    friction = inputs.plant.get("friction") or {}
    options = PlantOptions(timestep=float(settings["plant_step"]), ground=settings["ground"],
                           friction=settings["friction"], c_r=float(friction.get("c_r", 100.0)),
                           collision=settings["collision"])
    from dataclasses import replace

    options = replace(options, **changes)
    masses, carried = payload(inputs.plant)
    plant = MujocoPlant(robot, options, extra_masses=masses, carried=carried)
    if controller is None:
        controller = make_controller(robot, ref, settings, inputs.schedule)[0]
    tol = {**TOLERANCE_DEFAULTS, **(settings.get("tolerances") or {})}
    monitor = FallMonitor(ref, tol["fall_height"], tol["fall_tilt"])
    initial = {"q": ref.q[0], "qd": ref.qd[0], "base_pose": ref.base_pose[0],
               "base_twist": ref.base_twist[0], "t0": float(ref.t[0])}
    source = _source("fmu" if fmu is not None else "reference", inputs, fmu)
    trace = cosimulate(source, controller, plant, initial=initial,
                       duration=ref.duration + float(settings["hold"]),
                       control_period=1.0 / float(settings["control_rate"]), delay=delay or 0.0,
                       settle=float(settings["settle"]),
                       stop=monitor if settings.get("stop_on_fall", True) else None,
                       progress=progress, label=f" [{variant}]" if variant else "")
    supports = [c for c in [inputs.plant.get("support"), *(inputs.plant.get("others") or [])] if c]
    weight = plant.total_mass() * float(np.linalg.norm(plant.model.opt.gravity))
    metrics = evaluate(trace, ref, robot, tolerances=tol, targets=targets_of(inputs.config, ref),
                       supports=supports, t_end=float(ref.t[-1]), weight=weight, schedule=inputs.schedule)
    metrics["timing"] = {"wall_seconds": round(trace.wall_seconds, 3),
                         "simulated_seconds": float(trace.t[-1] - trace.t[0]) if len(trace.t) > 1 else 0.0,
                         "plant_steps": trace.plant_steps}
    sim = metrics["timing"]["simulated_seconds"]
    metrics["timing"]["seconds_per_simulated_second"] = round(trace.wall_seconds / sim, 3) if sim else None
    return trace, metrics, plant


def simulate_result(result: str | Path, settings: dict | None = None, *, out_dir: str | Path | None = None,
                    fmu: str | Path | None = None, progress=None, save: bool = True,
                    names: dict | None = None, given=()) -> dict:
    """Play RESULT on the plant (nominal, then each robustness variant); write simulate.json and
    simulated.npz into its folder (or `out_dir`); return simulate.json's content. `names`,
    `given`: how errors in `settings` name them (`check_settings`)."""
    from .params import robot_for_plant

    started = time.perf_counter()
    settings = settings_from(settings)
    check_settings(settings, names, given)
    inputs = find_inputs(result)
    check_steps(settings, inputs.reference.duration, names, given)
    out = Path(out_dir) if out_dir else inputs.out_dir
    robot = robot_for_plant(inputs.plant, source=str(result))
    if list(robot.joint_names) != list(inputs.reference.joint_names):
        raise UserError("the reference's joints are not the robot's", source=str(result))
    chosen = _chosen_fmu(settings["source"], fmu, inputs, result)
    say = progress if progress is not None else sys.stderr
    what = f"FMU {chosen.name}" if chosen else "reference (no FMU)"
    print(f"simulate {inputs.label}: {inputs.reference.duration:.2f} s motion + {settings['hold']:g} s "
          f"hold, source {what}, plant step {settings['plant_step'] * 1e3:g} ms", file=say, flush=True)
    controller, joint_pd, origin = make_controller(robot, inputs.reference, settings, inputs.schedule)
    controller_kind = "joint PD + stabilizer" if controller is not joint_pd else "joint PD"
    print(f"simulate {inputs.label}: controller {controller_kind}", file=say, flush=True)
    trace, nominal, plant = play(inputs, robot, settings, fmu=chosen, progress=say, controller=controller)
    print(f"simulate {inputs.label}: nominal: {nominal['verdict']}"
          + ("" if nominal["passed"] else f" ({'; '.join(nominal['failures'])})"), file=say, flush=True)
    robustness = []
    for name in settings["robustness"]:
        _, m, _ = play(inputs, robot, settings, variant=name, fmu=chosen, progress=say, controller=controller)
        robustness.append(variant_entry(name, m))
        print(f"simulate {inputs.label}: {name}: {m['verdict']}", file=say, flush=True)
    report = {
        "format": SIMULATE_FORMAT,
        "result": str(result),
        "source": {"kind": "fmu" if chosen else "reference",
                   "file": str(chosen) if chosen else None},
        "plant": {"engine": f"mujoco {_mujoco_version()}", "step": plant.dt,
                  "ground": plant.options.ground, "friction": plant.options.friction,
                  "c_r": plant.options.c_r, "collision": plant.options.collision,
                  "total_mass": plant.total_mass(),
                  "not_simulated": NOT_SIMULATED[plant.options.collision]},
        "controller": {"kind": controller_kind,
                       "rate": float(settings["control_rate"]), "hold": float(settings["hold"]),
                       "stabilizer": _stabilizer_report(controller, joint_pd, nominal),
                       "gains": {j: {"kp": float(joint_pd.kp[i]), "kd": float(joint_pd.kd[i]),
                                     "from": origin[j]} for i, j in enumerate(robot.joint_names)}},
        **({"contact_phases": describe_phases(inputs.schedule)} if inputs.schedule else {}),
        "verdict": nominal["verdict"],
        "passed": nominal["passed"],
        "failures": nominal["failures"],
        "nominal": nominal,
        "robustness": robustness,
        "robustness_stays_up": all(r["verdict"] == "stays up" for r in robustness),
        "wall_seconds": round(time.perf_counter() - started, 3),
    }
    if save:
        _save(out, report, trace, robot, settings, result, inputs)
    return report


def _chosen_fmu(kind: str, fmu, inputs, result) -> Path | None:
    """The FMU played as the reference source (`simulate.source`), or None for the reference
    itself: the one given, else the result's first exported FMU ('auto', 'fmu')."""
    chosen = Path(fmu) if fmu else None
    if chosen is None and kind in ("auto", "fmu"):
        chosen = inputs.fmus[0] if inputs.fmus else None
        if kind == "fmu" and chosen is None:
            raise UserError("source: fmu, but the result has no exported FMU (exports.formats: "
                            "[fmu2] or fmu3)", source=str(result))
    if kind == "reference":
        chosen = None
    return chosen


def _save(out: Path, report: dict, trace, robot, settings: dict, result, inputs) -> None:
    """simulated.npz (the nominal trace at `record_rate`) and simulate.json, into `out`."""
    from ..export.tables import write_json
    from .record import simulated_reference

    nominal = report["nominal"]
    rate = settings.get("record_rate")
    every = 1
    if rate:
        every = max(1, int(round(float(settings["control_rate"]) / float(rate))))
    sim = simulated_reference(trace, robot, every=every,
                              meta={"reference": str(result), "verdict": nominal["verdict"],
                                    "passed": nominal["passed"], "plant": report["plant"],
                                    "controller_rate": float(settings["control_rate"]),
                                    "joint_units": inputs.reference.meta.get("joint_units")})
    sim.save(out / "simulated.npz")
    write_json(out / "simulate.json", report)


def _stabilizer_report(controller, joint_pd, nominal: dict) -> dict:
    """simulate.json's `controller.stabilizer`: off, or its law, gains and the largest joint offset
    it commanded over the nominal motion (`nominal.servo.offset_max`)."""
    if controller is joint_pd:
        return {"enabled": False}
    from dataclasses import asdict

    return {"enabled": True, "law": "CoM feedback through the support legs (simulate.stabilizer)",
            "gains": asdict(controller.gains), "offset_max": nominal["servo"]["offset_max"]}


def _mujoco_version() -> str:
    import mujoco

    return mujoco.__version__
