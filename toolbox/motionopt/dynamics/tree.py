"""Plain numeric description of a Pinocchio kinematic tree, read once for the symbolic algorithms.

The recursive algorithms of `rnea` never touch `pinocchio.Model`: they read this immutable record of
parents, placements, joint kinds and inertias, whose entries are Python floats so that CasADi folds
the constant zeros and ones of unit axes and identity rotations out of the SX graphs.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.errors import UserError

FREE_FLYER = "free-flyer"
REVOLUTE = "revolute"
PRISMATIC = "prismatic"
UNIVERSE = "universe"

# Pinocchio joint short names -> (kind, aligned axis index or None).
_KINDS = {
    "JointModelFreeFlyer": (FREE_FLYER, None),
    "JointModelRX": (REVOLUTE, 0), "JointModelRY": (REVOLUTE, 1), "JointModelRZ": (REVOLUTE, 2),
    "JointModelRevoluteUnaligned": (REVOLUTE, None),
    "JointModelPX": (PRISMATIC, 0), "JointModelPY": (PRISMATIC, 1), "JointModelPZ": (PRISMATIC, 2),
    "JointModelPrismaticUnaligned": (PRISMATIC, None),
}



def joint_kind(shortname: str) -> str | None:
    """FREE_FLYER, REVOLUTE or PRISMATIC for a Pinocchio joint short name; None if unsupported."""
    return _KINDS.get(shortname, (None, None))[0]


_SNAP = 1e-15  # rotation entries this close to 0 or +-1 are stored exactly (keeps SX graphs lean)


def _snap(x: float) -> float:
    x = float(x)
    for target in (0.0, 1.0, -1.0):
        if abs(x - target) < _SNAP:
            return target
    return x


def _placement(se3, snap_rotation=True):
    R = tuple(tuple((_snap(x) if snap_rotation else float(x)) for x in row)
              for row in se3.rotation.tolist())
    p = tuple(float(x) for x in se3.translation.tolist())
    return R, p


@dataclass(frozen=True)
class Joint:
    """One joint and the body it carries.

    `placement` (R rows, p) is the joint frame in its parent joint frame at q = 0. For 1-dof joints
    `axis` is the unit axis in the joint frame, `axis_index` 0/1/2 when it is +-x/+-y/+-z exactly, and
    `dof` the index into the 1-dof coordinates qj/vj/aj. Inertia: `mass` [kg], `com` (3,) [m] and
    `inertia` (3x3 rows) [kg m^2] about the centre of mass, in the joint frame.
    """

    id: int
    name: str
    parent: int
    kind: str
    placement: tuple
    axis: tuple | None
    axis_index: int | None
    idx_q: int
    idx_v: int
    dof: int
    mass: float
    com: tuple
    inertia: tuple


@dataclass(frozen=True)
class Frame:
    """An operational frame: its parent joint and its placement (R rows, p) in that joint frame."""

    id: int
    name: str
    parent_joint: int
    placement: tuple


@dataclass(frozen=True)
class KinematicTree:
    """Joints (index = Pinocchio joint id, 0 is the universe), frames, sizes and gravity.

    `floating` is True when joint 1 is a free-flyer: then q = [p (3), quat x y z w (4), qj] and
    v = [base twist (6, local), vj]. `dof_joints` lists the 1-dof joints in the order of qj.
    """

    joints: tuple
    frames: tuple
    nq: int
    nv: int
    floating: bool
    dof_joints: tuple
    gravity: tuple
    children: tuple

    @property
    def n_dof(self) -> int:
        return len(self.dof_joints)

    @property
    def njoints(self) -> int:
        return len(self.joints)

    @property
    def total_mass(self) -> float:
        return sum(j.mass for j in self.joints)

    @classmethod
    def from_model(cls, model) -> "KinematicTree":
        """Extract the tree of a `pinocchio.Model` (free-flyer root and 1-dof joints only)."""
        joints = []
        universe = model.inertias[0]
        joints.append(Joint(0, model.names[0], -1, UNIVERSE, _placement(model.jointPlacements[0]),
                            None, None, 0, 0, -1, float(universe.mass),
                            tuple(float(x) for x in universe.lever),
                            tuple(tuple(float(x) for x in r) for r in universe.inertia.tolist())))
        floating = False
        for jid in range(1, model.njoints):
            jm = model.joints[jid]
            short = jm.shortname()
            name = model.names[jid]
            if short not in _KINDS:
                raise UserError(f"joint '{name}' ({short}) is not supported by the symbolic dynamics: "
                                "only a free-flyer root and revolute/prismatic joints")
            kind, axis_index = _KINDS[short]
            axis = None
            if kind == FREE_FLYER:
                if jid != 1 or model.parents[jid] != 0:
                    raise UserError(f"free-flyer joint '{name}' must be the root joint (id 1)")
                floating = True
                dof = -1
            else:
                if axis_index is not None:
                    axis = tuple(1.0 if i == axis_index else 0.0 for i in range(3))
                else:
                    axis = tuple(_snap(x) for x in jm.extract().axis.tolist())
                    nonzero = [i for i in range(3) if axis[i] != 0.0]
                    if len(nonzero) == 1 and abs(axis[nonzero[0]]) == 1.0:  # +-x, +-y or +-z
                        axis_index = nonzero[0]
                dof = jm.idx_v - (6 if floating else 0)
                if jm.idx_q - (7 if floating else 0) != dof:
                    raise UserError(f"joint '{name}': unexpected configuration index {jm.idx_q}")
            inertia = model.inertias[jid]
            joints.append(Joint(
                id=jid, name=name, parent=int(model.parents[jid]), kind=kind,
                placement=_placement(model.jointPlacements[jid]), axis=axis, axis_index=axis_index,
                idx_q=int(jm.idx_q), idx_v=int(jm.idx_v), dof=int(dof), mass=float(inertia.mass),
                com=tuple(float(x) for x in inertia.lever),
                inertia=tuple(tuple(float(x) for x in r) for r in inertia.inertia.tolist())))
        frames = tuple(Frame(i, f.name, int(f.parentJoint), _placement(f.placement))
                       for i, f in enumerate(model.frames))
        children = [[] for _ in joints]
        for j in joints[1:]:
            children[j.parent].append(j.id)
        dof_joints = tuple(j.id for j in joints if j.kind in (REVOLUTE, PRISMATIC))
        if [joints[j].dof for j in dof_joints] != list(range(len(dof_joints))):
            raise UserError("the 1-dof joints are not numbered in Pinocchio's velocity order")
        return cls(joints=tuple(joints), frames=frames, nq=int(model.nq), nv=int(model.nv),
                   floating=floating, dof_joints=dof_joints,
                   gravity=tuple(float(x) for x in model.gravity.linear),
                   children=tuple(tuple(c) for c in children))

    def frame_id(self, name: str) -> int:
        """Frame id of a frame name (first match, as Pinocchio's getFrameId)."""
        for f in self.frames:
            if f.name == name:
                return f.id
        from difflib import get_close_matches

        hint = get_close_matches(name, [f.name for f in self.frames], n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise UserError(f"unknown frame '{name}'{extra}")

    def joint_path(self, joint_id: int) -> list[int]:
        """Joint ids from the root joint (child of the universe) down to `joint_id`, inclusive."""
        path = []
        j = joint_id
        while j > 0:
            path.append(j)
            j = self.joints[j].parent
        return path[::-1]

    def support_path(self, frame_id: int) -> list[int]:
        """Joint ids from the root joint down to the parent joint of frame `frame_id`."""
        return self.joint_path(self.frames[frame_id].parent_joint)
