"""What the plant measures: `PlantSample` (one step, at the state the step started from) and
`Measurement` (the sensors a balance controller reads, `MujocoPlant.measure`), with the ground
contacts they come from. Pinocchio conventions: base pose (x, y, z, qx, qy, qz, qw) in the world,
base twist and acceleration in the base frame (linear, angular)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rigid import cross, rotation_wxyz

_THREE = np.arange(3)


class PlantSample:
    """What the plant measured over one step, at the state the step started from.

    t [s]; q, qd, qdd: (n,) joints; base_pose (7,), base_twist (6,), base_acc (6,) Pinocchio
    conventions; u: (n,) motor torque applied after saturation; friction: (n,) joint friction
    torque opposing the motion (u - friction drives the joint); saturation: (n,) int, 0 none,
    1 torque box, 2 voltage line; wrenches: contact -> (6,) ground-on-robot wrench in the contact
    frame; sole_poses: contact -> (4, 4) world placement of the contact frame; other_force: total
    normal force [N] of ground contacts that are not soles (a knee, a hand, the object);
    com: (3,) centre of mass of everything simulated.

    The step copies MuJoCo's raw arrays only; every derived value is computed on first use (the
    master reads a few per step, the metrics the rest afterwards).
    """

    __slots__ = ("_plant", "t", "_qpos", "_qvel", "_qacc", "u", "friction", "saturation", "_soles",
                 "_contacts", "com", "_cache")

    def __init__(self, plant, t, qpos, qvel, qacc, u, friction, saturation, soles, contacts, com):
        self._plant, self.t = plant, t
        self._qpos, self._qvel, self._qacc = qpos, qvel, qacc
        self.u, self.friction, self.saturation = u, friction, saturation
        self._soles, self._contacts, self.com = soles, contacts, com
        self._cache = {}

    def _get(self, name, make):
        if name not in self._cache:
            self._cache[name] = make()
        return self._cache[name]

    @property
    def q(self) -> np.ndarray:
        return self._qpos[self._plant.qpos_index]

    @property
    def qd(self) -> np.ndarray:
        return self._qvel[self._plant.dof_index]

    @property
    def qdd(self) -> np.ndarray:
        return self._qacc[self._plant.dof_index]

    @property
    def base_pose(self) -> np.ndarray:
        if not self._plant.free:
            return np.array([0, 0, 0, 0, 0, 0, 1.0])
        p = self._qpos
        return np.array([p[0], p[1], p[2], p[4], p[5], p[6], p[3]])

    def _rotation(self) -> np.ndarray:
        return self._get("R", lambda: rotation_wxyz(self._qpos[3:7]))

    @property
    def base_twist(self) -> np.ndarray:
        if not self._plant.free:
            return np.zeros(6)
        return np.concatenate([self._rotation().T @ self._qvel[0:3], self._qvel[3:6]])

    @property
    def base_acc(self) -> np.ndarray:
        """d/dt of the base-frame twist: R^T a_world - w x v_local (linear), dw (angular)."""
        if not self._plant.free:
            return np.zeros(6)
        v = self.base_twist
        return np.concatenate([self._rotation().T @ self._qacc[0:3] - cross(v[3:], v[:3]),
                               self._qacc[3:6]])

    @property
    def sole_poses(self) -> dict:
        return self._get("poses", self._make_poses)

    def _make_poses(self) -> dict:
        poses = {}
        xpos, xmat = self._soles
        for k, (c, offset) in enumerate(self._plant._sole_offset.items()):
            T = np.eye(4)
            T[:3, :3] = xmat[k].reshape(3, 3)
            T[:3, 3] = xpos[k] - T[:3, :3] @ offset
            poses[c] = T
        return poses

    @property
    def wrenches(self) -> dict:
        return self._get("wrenches", self._make_wrenches)[0]

    @property
    def other_force(self) -> float:
        return self._get("wrenches", self._make_wrenches)[1]

    def _make_wrenches(self):
        """Per sole: the ground-on-robot wrench in its contact frame (moment about the frame
        origin); and the total normal force of ground contacts on other bodies."""
        plant = self._plant
        wrenches = {c: np.zeros(6) for c in plant._sole_offset}
        if self._contacts is None:
            return wrenches, 0.0
        robot_geom, pos, f_world, f_normal = self._contacts
        poses = self.sole_poses
        claimed = np.zeros(len(robot_geom), dtype=bool)
        for c, gid in plant._sole_ids.items():
            mine = robot_geom == gid
            if not mine.any():
                continue
            claimed |= mine
            R, o = poses[c][:3, :3], poses[c][:3, 3]
            f = f_world[mine]
            r = pos[mine] - o
            moment = cross(r, f).sum(axis=0)
            wrenches[c] = np.concatenate([R.T @ f.sum(axis=0), R.T @ moment])
        return wrenches, float(np.abs(f_normal[~claimed]).sum())


@dataclass(frozen=True)
class Measurement:
    """The plant's sensors for a controller that needs more than the encoders
    (`MujocoPlant.measure`): t [s]; base_pose (7,) and base_twist (6,), Pinocchio conventions;
    com, com_velocity (3,) world [m, m/s]; `wrenches` (contact -> (6,) ground-on-robot wrench in
    the contact frame) and `sole_poses` (contact -> (4, 4) world placement of the contact frame),
    computed on first use from `contacts` (a PlantSample) or given directly."""

    t: float
    base_pose: np.ndarray
    base_twist: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    contacts: object = None
    given_wrenches: dict | None = None
    given_sole_poses: dict | None = None

    @property
    def wrenches(self) -> dict:
        return self.given_wrenches if self.contacts is None else self.contacts.wrenches

    @property
    def sole_poses(self) -> dict:
        return self.given_sole_poses if self.contacts is None else self.contacts.sole_poses


def ground_contacts(data, floor: int):
    """Ground contacts of this step: (robot geom ids, world points, world forces on the
    robot, normal forces), or None."""
    d = data
    n = d.ncon
    if not n:
        return None
    con = d.contact
    geoms = con.geom[:n]
    ground = (geoms == floor).any(axis=1)
    if not ground.any():
        return None
    idx = np.flatnonzero(ground)
    g1, g2 = geoms[idx, 0], geoms[idx, 1]
    # elliptic cones: a contact's first efc rows are its contact-frame force (normal, t1, t2)
    f_local = d.efc_force[con.efc_address[idx][:, None] + _THREE]
    frames = con.frame[idx].reshape(-1, 3, 3)           # rows: normal, t1, t2 (world)
    f_world = np.einsum("kij,ki->kj", frames, f_local)  # force of geom1 on geom2
    on_first = g1 != floor
    f_world[on_first] *= -1.0
    return np.where(on_first, g1, g2), con.pos[idx], f_world, f_local[:, 0]
