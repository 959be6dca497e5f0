"""What a plant needs beyond the URDF, as JSON: the `plant` section of exports and references.

The pipeline stores it in `reference.meta["plant"]`; the CSV sidecar and the FMUs
(`resources/plant.json`) carry it, so `motionopt simulate` can build the plant from an export
folder alone: the robot id (to find its URDF), joint order, locked joints, contact frames with
their sole rectangles and mu, actuator and friction parameters, extra masses, the carried object,
the support contacts and the initial base state. Light module (numpy only): the exports import it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import UserError

PLANT_FORMAT = "motionopt.plant/1"
_ACTUATOR_FIELDS = ("u_v", "u_d", "R", "K_em", "u_max", "qd_max")
DEFAULT_C_R = 100.0


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).ravel()]


def plant_section(robot, reference=None, meta: dict | None = None) -> dict:
    """The plant section of `robot` for a motion: `reference` gives the initial base state and,
    with `meta` (default reference.meta), the supports, friction, extra masses and object."""
    meta = dict(meta if meta is not None else (reference.meta if reference is not None else {}))
    act = robot.actuators
    section = {
        "format": PLANT_FORMAT,
        "robot": robot.name,
        "robot_dir": str(Path(robot.source).resolve()),
        "base": "free-flyer" if robot.floating_base else "fixed",
        "joint_names": list(robot.joint_names),
        "locked_joints": {k: float(v) for k, v in robot.locked_joints.items()},
        "contacts": {
            name: {"frame": c.frame, "mu": float(c.mu),
                   "sole": {"x_neg": c.sole.x_neg, "x_pos": c.sole.x_pos, "y_neg": c.sole.y_neg,
                            "y_pos": c.sole.y_pos, "z_surf": c.sole.z_surf}}
            for name, c in robot.contacts.items()},
        "actuators": {f: _floats(getattr(act, f)) for f in _ACTUATOR_FIELDS},
        "friction": {"model": "eq4", "enabled_in_reference": bool(meta.get("friction", True)),
                     "c_r": float(meta.get("c_r") or meta.get("friction_c_r") or DEFAULT_C_R)},
        "support": meta.get("support"),
        "others": list(meta.get("others") or []),
        "extra_masses": [_extra_mass(m) for m in meta.get("extra_masses") or []],
        "object": _object(meta.get("object")),
    }
    if reference is not None:
        section["initial"] = {"t": float(reference.t[0]),
                              "base_pose": _floats(reference.base_pose[0]),
                              "base_twist": _floats(reference.base_twist[0])}
    return section


def _extra_mass(m) -> dict:
    if isinstance(m, dict):
        return {"frame": str(m["frame"]), "mass": float(m["mass"]),
                "offset": _floats(m.get("offset", (0.0, 0.0, 0.0)))}
    frame, mass, offset = m
    return {"frame": str(frame), "mass": float(mass), "offset": _floats(offset)}


def _object(obj) -> dict | None:
    if not obj:
        return None
    out = {"mass": float(obj["mass"]), "inertia": np.asarray(obj["inertia"], float).tolist(),
           "hands": [str(h) for h in obj["hands"]],
           "placements": {str(h): np.asarray(p, float).tolist() for h, p in obj["placements"].items()},
           "size": None if obj.get("size") is None else _floats(obj["size"])}
    return out


def check_section(section, source: str) -> dict:
    """A plant section read from a file, checked enough to give one clear line when it is not."""
    if not isinstance(section, dict) or section.get("format") != PLANT_FORMAT:
        raise UserError(f"no {PLANT_FORMAT} plant section", source=source, field="plant")
    for key in ("robot", "joint_names", "contacts", "actuators"):
        if key not in section:
            raise UserError(f"plant section lacks '{key}'", source=source, field=f"plant.{key}")
    n = len(section["joint_names"])
    for f in _ACTUATOR_FIELDS:
        values = section["actuators"].get(f)
        if values is None or len(values) != n:
            raise UserError(f"expected {n} values (one per joint)", source=source,
                            field=f"plant.actuators.{f}")
    return section


def robot_for_plant(section: dict, source: str = "plant section"):
    """The RobotModel named by a plant section (its folder if it still exists, else the robot id
    under models/), with the section's actuator, friction and contact numbers."""
    from dataclasses import replace

    from ..model import load_robot
    from ..model.robot import Actuators, Contact, Sole

    section = check_section(section, source)
    where = section.get("robot_dir")
    robot = load_robot(where if where and (Path(where) / "robot.yaml").is_file() else section["robot"])
    if list(robot.joint_names) != list(section["joint_names"]):
        raise UserError(f"robot '{robot.name}' has joints {list(robot.joint_names)}, the export "
                        f"{section['joint_names']}", source=source, field="plant.joint_names")
    actuators = Actuators(**{f: np.asarray(section["actuators"][f], float) for f in _ACTUATOR_FIELDS})
    contacts = {}
    for name, c in section["contacts"].items():
        contacts[name] = Contact(name=name, frame=c["frame"], frame_id=robot.frame_id(c["frame"]),
                                 sole=Sole(**{k: float(v) for k, v in c["sole"].items()}),
                                 mu=float(c["mu"]))
    return replace(robot, actuators=actuators, contacts=contacts)


def payload(section: dict):
    """(extra masses, carried object) of a plant section as `simulate.payload` values."""
    from .payload import CarriedObject, ExtraMass

    masses = tuple(ExtraMass(frame=m["frame"], mass=float(m["mass"]),
                             offset=tuple(float(x) for x in m.get("offset", (0, 0, 0))))
                   for m in section.get("extra_masses") or [])
    obj = section.get("object")
    carried = None
    if obj:
        carried = CarriedObject(mass=float(obj["mass"]), inertia=np.asarray(obj["inertia"], float),
                                hands=tuple(obj["hands"]),
                                placements={h: np.asarray(p, float) for h, p in obj["placements"].items()},
                                size=None if obj.get("size") is None else tuple(obj["size"]))
    return masses, carried
