"""The payload (`params.payload`): the study's extra masses and the carried object, as values and
as the bodies and welds they add to the plant's spec."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .collision import OBJECT_BIT
from .rigid import quat_wxyz

if TYPE_CHECKING:
    from .attach import Attach


@dataclass(frozen=True)
class ExtraMass:
    """A point mass [kg] at `offset` [m] in a frame (the study's motion.extra_masses)."""

    frame: str
    mass: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class CarriedObject:
    """A rigid object held by one or more hands (reference.meta["object"]).

    mass [kg]; inertia (3, 3) about its centre of mass, in the object frame, whose origin is the
    centre of mass; placements: hand frame -> (4, 4) homogeneous placement of the object frame in
    the hand frame; size: [x, y, z] box [m] or None. The first hand carries it rigidly; every
    other hand holds it through a MuJoCo weld constraint (a closed chain, as with two hands).
    """

    mass: float
    inertia: np.ndarray
    hands: tuple[str, ...]
    placements: dict[str, np.ndarray]
    size: tuple[float, float, float] | None = None


def add_extra_masses(attach: Attach, extra_masses) -> None:
    """One massive, inertia-free child body per extra mass, at its offset in its frame."""
    for k, em in enumerate(extra_masses):
        body, R, p = attach.frame(em.frame)
        body.add_body(name=f"motionopt_mass_{k}", pos=p + R @ np.asarray(em.offset, float),
                      mass=float(em.mass), ipos=[0.0, 0.0, 0.0], iquat=[1.0, 0.0, 0.0, 0.0],
                      inertia=[0.0, 0.0, 0.0], explicitinertial=True)


def add_object(spec, attach: Attach, obj: CarriedObject, ground) -> str:
    """The object as a body of the first hand (with a ground-only box if it has a size), welded
    to every other hand; returns its body name."""
    import mujoco

    first = obj.hands[0]
    body, R, p = attach.frame(first)
    H = np.asarray(obj.placements[first], float)
    R_o, p_o = R @ H[:3, :3], p + R @ H[:3, 3]
    I = np.asarray(obj.inertia, float)
    name = "motionopt_object"
    ob = body.add_body(name=name, pos=p_o, quat=quat_wxyz(R_o), mass=float(obj.mass),
                       ipos=[0.0, 0.0, 0.0], explicitinertial=True,
                       fullinertia=[I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
    if obj.size is not None:
        g = ob.add_geom(name="motionopt_object_box", type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[s / 2 for s in obj.size], contype=OBJECT_BIT, conaffinity=0, mass=0.0)
        g.solref, g.solimp = ground["solref"], ground["solimp"]
    for hand in obj.hands[1:]:
        _weld(spec, attach, obj, hand, name)
    return name


def _weld(spec, attach: Attach, obj: CarriedObject, hand: str, name: str) -> None:
    """The object frame held at placement Hh of this hand's frame, i.e. at (Rh Hh_R, ph + Rh Hh_p)
    in the hand's MuJoCo body."""
    import mujoco

    hbody, Rh, ph = attach.frame(hand)
    Hh = np.asarray(obj.placements[hand], float)
    rel_R, rel_p = Rh @ Hh[:3, :3], ph + Rh @ Hh[:3, 3]
    eq = spec.add_equality(name=f"motionopt_grip_{hand}", type=mujoco.mjtEq.mjEQ_WELD,
                           objtype=mujoco.mjtObj.mjOBJ_BODY, name1=hbody.name, name2=name)
    data = np.zeros(12)     # MuJoCo 4: anchor (3), relpose pos (3) and quat (4), torquescale, spare
    data[3:6] = rel_p        # relpose: body2 (object) in body1 (hand body) frame
    data[6:10] = quat_wxyz(rel_R)
    data[10] = 1.0            # torquescale
    eq.data = data
    eq.solref = (0.002, 1.0)
