"""The plant's collision geometry: a ground plane, one sole box per contact (the `robot.yaml`
rectangle) paired with it at the contact's mu, and with collision "meshes" the URDF's collision
meshes too, against the ground and each other, minus the SRDF's disabled pairs."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core.errors import UserError
from .rigid import quat_wxyz

if TYPE_CHECKING:
    from .attach import Attach

# contype / conaffinity bits: robot meshes (self and ground), the carried object (ground only)
MESH_BIT, OBJECT_BIT = 2, 4
FLOOR = "motionopt_floor"


def sole_centre(sole, thickness: float) -> np.ndarray:
    """Centre of a sole box in its contact frame: the box's bottom face is the sole rectangle
    (the spec places the box there; the plant's samples shift back to the contact frame)."""
    return np.array([(sole.x_pos - sole.x_neg) / 2, (sole.y_pos - sole.y_neg) / 2,
                     -sole.z_surf + thickness / 2])


def add_collision_geometry(spec, robot, attach: Attach, options, ground: dict) -> dict:
    """Meshes kept or removed, the floor, the soles and (meshes) the excluded pairs, in the
    spec; returns contact -> sole geom name."""
    _collision_meshes(spec, robot, options.collision)
    _add_floor(spec, ground)
    sole_geoms, foot_bodies = _add_soles(spec, robot, attach, float(options.sole_thickness), ground)
    if options.collision == "meshes":
        for bname in sorted(foot_bodies):  # the sole box is the foot's ground contact
            spec.add_exclude(bodyname1="world", bodyname2=bname)
        for a, b in _disabled_pairs(robot, attach):
            if a != b:
                spec.add_exclude(bodyname1=a, bodyname2=b)
    return sole_geoms


def _collision_meshes(spec, robot, collision: str) -> None:
    """The URDF's collision meshes: kept with their paths resolved ("meshes"), else removed."""
    if collision == "meshes":
        for mesh in spec.meshes:
            path = _resolve_mesh(mesh.file, robot.package_dirs, robot.urdf)
            if path is None:
                raise UserError(f"collision mesh '{mesh.file}' not found (package dirs: "
                                f"{', '.join(robot.package_dirs)})", source=str(robot.urdf))
            mesh.file = str(path)
        for geom in spec.geoms:
            geom.contype, geom.conaffinity = MESH_BIT, MESH_BIT
    else:
        for geom in list(spec.geoms):
            spec.delete(geom)
        for mesh in list(spec.meshes):
            spec.delete(mesh)


def _resolve_mesh(file: str, package_dirs: tuple[str, ...], urdf: Path) -> Path | None:
    if file.startswith("package://"):
        rest = file[len("package://"):]
        for root in package_dirs:
            cand = Path(root) / rest
            if cand.is_file():
                return cand
        return None
    cand = Path(file)
    if not cand.is_absolute():
        cand = urdf.parent / cand
    return cand if cand.is_file() else None


def _add_floor(spec, ground: dict) -> None:
    """The ground plane: touched by meshes and the object; soles touch it through their pairs."""
    import mujoco

    floor = spec.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    size=[0, 0, 1], contype=0, conaffinity=MESH_BIT | OBJECT_BIT,
                                    friction=[1.0, 0.005, 0.0001])
    floor.solref, floor.solimp = ground["solref"], ground["solimp"]


def _add_soles(spec, robot, attach: Attach, h: float, ground: dict):
    """One massless box per contact, its bottom face on the sole rectangle, and its floor pair
    (condim 3, the contact's mu); returns (contact -> geom name, names of the bodies holding them)."""
    import mujoco

    sole_geoms, foot_bodies = {}, set()
    for cname, contact in robot.contacts.items():
        body, R, p = attach.frame(contact.frame)
        s = contact.sole
        centre = sole_centre(s, h)
        name = f"motionopt_sole_{cname}"
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[(s.x_pos + s.x_neg) / 2, (s.y_pos + s.y_neg) / 2, h / 2],
                      pos=p + R @ centre, quat=quat_wxyz(R), contype=0, conaffinity=0, mass=0.0)
        pair = spec.add_pair(name=f"motionopt_pair_{cname}", geomname1=FLOOR, geomname2=name)
        pair.condim = 3
        pair.friction = [contact.mu, contact.mu, 0.0, 0.0, 0.0]
        pair.solref, pair.solimp = ground["solref"], ground["solimp"]
        sole_geoms[cname] = name
        foot_bodies.add(body.name)
    return sole_geoms, foot_bodies


def _disabled_pairs(robot, attach: Attach) -> list[tuple[str, str]]:
    """SRDF <disable_collisions> link pairs, as pairs of MuJoCo body names (after fusion)."""
    import xml.etree.ElementTree as ET

    if robot.srdf is None:
        return []
    pairs = set()
    for el in ET.parse(robot.srdf).getroot().iter("disable_collisions"):
        names = []
        for link in (el.get("link1"), el.get("link2")):
            if not robot.model.existFrame(link):
                break
            frame = robot.model.frames[robot.model.getFrameId(link)]
            names.append(attach.body_of_joint(frame.parentJoint).name)
        if len(names) == 2:
            pairs.add(tuple(sorted(names)))
    return sorted(pairs)
