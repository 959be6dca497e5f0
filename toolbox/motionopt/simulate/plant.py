"""The MuJoCo plant: the robot of `robot.yaml` simulated by an independent physics engine.

Built with `mujoco.MjSpec` from the same URDF Pinocchio reads (same inertias; the tests compare
mass, CoM, mass matrix and bias forces with Pinocchio), then edited in Python: a free base, the
locked joints baked into their bodies, one box per contact sole (the `robot.yaml` rectangle) on a
ground plane with the contact's mu, the study's extra masses and carried object, joint friction
and motor saturation. Nothing is parsed or rewritten as XML text.

The plant's interface is three calls (`reset`, `step`, `joint_state`), and `measure` (base,
centre of mass, sole wrenches) for a controller that asks for it: the co-simulation master
(`simulate.master`) never touches MuJoCo, so another plant (an FMU) can take its place.

Conventions at the interface are Pinocchio's: joint vectors in `robot.joint_names` order, base
pose (x, y, z, qx, qy, qz, qw) in the world, base twist and acceleration in the base frame
(linear, angular). MuJoCo's free joint uses (w, x, y, z) and a world-frame linear velocity; the
conversions live here and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import UserError
from .choices import COLLISION_MODES, FRICTION_MODELS, GROUND_PRESETS


# contype / conaffinity bits: robot meshes (self and ground), the carried object (ground only)
_MESH_BIT, _OBJECT_BIT = 2, 4
SATURATION_NONE, SATURATION_TORQUE, SATURATION_VOLTAGE = 0, 1, 2


@dataclass(frozen=True)
class PlantOptions:
    """How the plant differs from the ideal model (the robustness variants change these).

    timestep: plant step [s]. ground: a GROUND_PRESETS name. friction: "eq4" (the optimizer's
    regularised dry + viscous friction, paper eq. 4, applied as a joint torque and integrated
    implicitly through its slope), "coulomb" (MuJoCo's own elements: `frictionloss` = u_d, a true
    dry friction with sticking solved as a constraint, and `damping` = u_v) or "none". c_r: the
    regularisation of eq. 4 [s/rad]. friction_scale multiplies u_d and u_v. mass_scale multiplies
    every link's mass and inertia (not the extra masses or the object). torque_limits /
    voltage_limits: saturate the motor torque on the box |u| <= u_max and on the line
    -u_max <= u + u_max/qd_max qd <= u_max. joint_limits: the URDF joint stops.
    collision: "soles" (the sole boxes only) or "meshes" (also the URDF collision meshes, against
    the ground and each other, minus the SRDF's disabled pairs).
    """

    timestep: float = 0.001
    ground: str = "default"
    friction: str = "eq4"
    c_r: float = 100.0
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    torque_limits: bool = True
    voltage_limits: bool = True
    joint_limits: bool = True
    collision: str = "soles"
    sole_thickness: float = 0.01

    def __post_init__(self):
        if self.ground not in GROUND_PRESETS:
            raise UserError(f"unknown ground preset '{self.ground}' (expected one of "
                            f"{', '.join(GROUND_PRESETS)})", field="ground")
        if self.friction not in FRICTION_MODELS:
            raise UserError(f"unknown friction model '{self.friction}' (expected one of "
                            f"{', '.join(FRICTION_MODELS)})", field="friction")
        if self.collision not in COLLISION_MODES:
            raise UserError(f"unknown collision mode '{self.collision}' (expected one of "
                            f"{', '.join(COLLISION_MODES)})", field="collision")
        if not self.timestep > 0:
            raise UserError(f"plant step must be > 0 s, got {self.timestep}", field="plant_step")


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
        return self._get("R", lambda: _mat(self._qpos[3:7]))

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
        return np.concatenate([self._rotation().T @ self._qacc[0:3] - _cross(v[3:], v[:3]),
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
            moment = _cross(r, f).sum(axis=0)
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


# ---- small rigid-body helpers (numpy, quaternions w-first as MuJoCo) -----------------------------

def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _mat(quat_wxyz: np.ndarray) -> np.ndarray:
    import mujoco

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat_wxyz, dtype=float))
    return R.reshape(3, 3)


def _as_slice(index: np.ndarray):
    """A slice equal to an index array of consecutive integers, else the array itself."""
    if len(index) and np.all(np.diff(index) == 1):
        return slice(int(index[0]), int(index[-1]) + 1)
    return index


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for (3,) or (k, 3) arrays (numpy.cross is slow on small arrays)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


# ---- building the model ----------------------------------------------------------------------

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


class _Attach:
    """Where a Pinocchio frame lives in the MuJoCo spec: the body carrying its parent joint, and
    the frame's placement (R, p) in that body (URDF child-link frame = Pinocchio joint frame)."""

    def __init__(self, robot, spec, root_body):
        self.robot, self.spec, self.root = robot, spec, root_body

    def body_of_joint(self, jid: int):
        model = self.robot.model
        if self.robot.floating_base and jid == 1:   # the free flyer: the URDF root link
            return self.root
        if jid == 0:                                 # the universe: world (root link if fixed)
            return self.spec.worldbody if self.robot.floating_base else self.root
        joint = self.spec.joint(model.names[jid])
        if joint is None:
            raise UserError(f"joint '{model.names[jid]}' of the Pinocchio model is not in the "
                            "MuJoCo model built from the same URDF")
        return joint.parent

    def frame(self, name: str):
        fid = self.robot.frame_id(name)
        frame = self.robot.model.frames[fid]
        return self.body_of_joint(frame.parentJoint), np.array(frame.placement.rotation), \
            np.array(frame.placement.translation)


def build_spec(robot, options: PlantOptions, extra_masses=(), carried: CarriedObject | None = None):
    """The MjSpec of the plant (not compiled). Returns (spec, sole_geoms, object_body_name)."""
    import mujoco

    try:
        spec = mujoco.MjSpec.from_file(str(robot.urdf))
    except Exception as exc:  # MuJoCo's parser raises ValueError with its own text
        raise UserError(f"MuJoCo cannot read the URDF ({exc})", source=str(robot.urdf)) from None
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.discardvisual = True
    spec.compiler.balanceinertia = False
    spec.compiler.fusestatic = True
    spec.option.timestep = float(options.timestep)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.gravity = np.array(robot.model.gravity.linear, dtype=float)
    if not options.joint_limits:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)

    root = spec.worldbody.first_body()
    if robot.floating_base:
        root.add_freejoint(name="motionopt_base")

    # locked joints: the joint's motion at its locked value becomes part of the body placement
    for jname, value in robot.locked_joints.items():
        joint = spec.joint(jname)
        body = joint.parent
        R_b, pos = _mat(body.quat), np.array(body.pos, float)
        p, axis = np.array(joint.pos, float), np.array(joint.axis, float)
        value = float(value) - float(joint.ref)
        if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
            R_j = _axis_rotation(axis, value)
            body.pos = pos + R_b @ (p - R_j @ p)
            body.quat = _quat_wxyz(R_b @ R_j)
        elif joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
            body.pos = pos + R_b @ (axis / np.linalg.norm(axis)) * value
        else:
            raise UserError(f"locked joint '{jname}' is neither revolute nor prismatic in MuJoCo")
        spec.delete(joint)

    for joint in spec.joints:
        if joint.type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            joint.damping = np.zeros_like(np.asarray(joint.damping, float))
            joint.frictionloss = 0.0
            joint.armature = 0.0
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            joint.stiffness = np.zeros_like(np.asarray(joint.stiffness, float))

    if options.mass_scale != 1.0:
        for body in spec.bodies:
            if body.name == "world":
                continue
            body.mass = body.mass * options.mass_scale
            if body.fullinertia is not None and not np.isnan(body.fullinertia[0]):
                body.fullinertia = np.asarray(body.fullinertia) * options.mass_scale
            body.inertia = np.asarray(body.inertia) * options.mass_scale

    attach = _Attach(robot, spec, root)
    ground = GROUND_PRESETS[options.ground]

    # collision meshes of the URDF: kept (paths resolved) or removed
    foot_bodies = set()
    if options.collision == "meshes":
        for mesh in spec.meshes:
            path = _resolve_mesh(mesh.file, robot.package_dirs, robot.urdf)
            if path is None:
                raise UserError(f"collision mesh '{mesh.file}' not found (package dirs: "
                                f"{', '.join(robot.package_dirs)})", source=str(robot.urdf))
            mesh.file = str(path)
        for geom in spec.geoms:
            geom.contype, geom.conaffinity = _MESH_BIT, _MESH_BIT
    else:
        for geom in list(spec.geoms):
            spec.delete(geom)
        for mesh in list(spec.meshes):
            spec.delete(mesh)

    floor = spec.worldbody.add_geom(name="motionopt_floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    size=[0, 0, 1], contype=0, conaffinity=_MESH_BIT | _OBJECT_BIT,
                                    friction=[1.0, 0.005, 0.0001])
    floor.solref, floor.solimp = ground["solref"], ground["solimp"]

    sole_geoms = {}
    h = float(options.sole_thickness)
    for cname, contact in robot.contacts.items():
        body, R, p = attach.frame(contact.frame)
        s = contact.sole
        centre = np.array([(s.x_pos - s.x_neg) / 2, (s.y_pos - s.y_neg) / 2, -s.z_surf + h / 2])
        name = f"motionopt_sole_{cname}"
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[(s.x_pos + s.x_neg) / 2, (s.y_pos + s.y_neg) / 2, h / 2],
                      pos=p + R @ centre, quat=_quat_wxyz(R), contype=0, conaffinity=0, mass=0.0)
        pair = spec.add_pair(name=f"motionopt_pair_{cname}", geomname1="motionopt_floor", geomname2=name)
        pair.condim = 3
        pair.friction = [contact.mu, contact.mu, 0.0, 0.0, 0.0]
        pair.solref, pair.solimp = ground["solref"], ground["solimp"]
        sole_geoms[cname] = name
        foot_bodies.add(body.name)
    if options.collision == "meshes":
        for bname in sorted(foot_bodies):  # the sole box is the foot's ground contact
            spec.add_exclude(bodyname1="world", bodyname2=bname)
        for a, b in _disabled_pairs(robot, attach):
            if a != b:
                spec.add_exclude(bodyname1=a, bodyname2=b)

    for k, em in enumerate(extra_masses):
        body, R, p = attach.frame(em.frame)
        body.add_body(name=f"motionopt_mass_{k}", pos=p + R @ np.asarray(em.offset, float),
                      mass=float(em.mass), ipos=[0.0, 0.0, 0.0], iquat=[1.0, 0.0, 0.0, 0.0],
                      inertia=[0.0, 0.0, 0.0], explicitinertial=True)

    object_body = None
    if carried is not None:
        object_body = _add_object(spec, attach, carried, ground)
    return spec, sole_geoms, object_body


def _add_object(spec, attach: _Attach, obj: CarriedObject, ground) -> str:
    import mujoco

    first = obj.hands[0]
    body, R, p = attach.frame(first)
    H = np.asarray(obj.placements[first], float)
    R_o, p_o = R @ H[:3, :3], p + R @ H[:3, 3]
    I = np.asarray(obj.inertia, float)
    name = "motionopt_object"
    ob = body.add_body(name=name, pos=p_o, quat=_quat_wxyz(R_o), mass=float(obj.mass),
                       ipos=[0.0, 0.0, 0.0], explicitinertial=True,
                       fullinertia=[I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
    if obj.size is not None:
        g = ob.add_geom(name="motionopt_object_box", type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[s / 2 for s in obj.size], contype=_OBJECT_BIT, conaffinity=0, mass=0.0)
        g.solref, g.solimp = ground["solref"], ground["solimp"]
    for hand in obj.hands[1:]:
        hbody, Rh, ph = attach.frame(hand)
        Hh = np.asarray(obj.placements[hand], float)
        # weld: the object frame held at placement Hh of this hand's frame, i.e. at
        # (Rh Hh_R, ph + Rh Hh_p) in the hand's MuJoCo body
        rel_R, rel_p = Rh @ Hh[:3, :3], ph + Rh @ Hh[:3, 3]
        eq = spec.add_equality(name=f"motionopt_grip_{hand}", type=mujoco.mjtEq.mjEQ_WELD,
                               objtype=mujoco.mjtObj.mjOBJ_BODY, name1=hbody.name, name2=name)
        data = np.zeros(12)     # MuJoCo 4: anchor (3), relpose pos (3) and quat (4), torquescale, spare
        data[3:6] = rel_p        # relpose: body2 (object) in body1 (hand body) frame
        data[6:10] = _quat_wxyz(rel_R)
        data[10] = 1.0            # torquescale
        eq.data = data
        eq.solref = (0.002, 1.0)
    return name


def _disabled_pairs(robot, attach: _Attach) -> list[tuple[str, str]]:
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


# ---- the plant -----------------------------------------------------------------------------

class MujocoPlant:
    """The simulated robot. `reset` places it, `step(u_cmd)` advances one plant step with a motor
    torque command (saturated here, as a motor would), `joint_state` is what encoders read."""

    def __init__(self, robot, options: PlantOptions = PlantOptions(), *, extra_masses=(),
                 carried: CarriedObject | None = None):
        import mujoco

        self.robot, self.options = robot, options
        spec, self.sole_geoms, self.object_body = build_spec(robot, options, extra_masses, carried)
        try:
            self.model = spec.compile()
        except Exception as exc:
            raise UserError(f"MuJoCo cannot compile the plant ({exc})", source=str(robot.urdf)) from None
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.joint_names = robot.joint_names
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in robot.joint_names]
        if min(jids) < 0:
            missing = [j for j, i in zip(robot.joint_names, jids) if i < 0]
            raise UserError(f"joints {', '.join(missing)} are not in the MuJoCo plant")
        self.qpos_index = np.array([m.jnt_qposadr[i] for i in jids])
        self.dof_index = np.array([m.jnt_dofadr[i] for i in jids])
        self.free = robot.floating_base
        self._sole_ids = {c: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g)
                          for c, g in self.sole_geoms.items()}
        self._floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "motionopt_floor")
        self._sole_index = np.array(list(self._sole_ids.values()), dtype=int)
        self._three = np.arange(3)
        # contact frame placement in its sole geom: the geom's frame is the contact frame
        # shifted along its normal to the box centre
        self._sole_offset = {}
        for c, contact in robot.contacts.items():
            s = contact.sole
            self._sole_offset[c] = np.array([(s.x_pos - s.x_neg) / 2, (s.y_pos - s.y_neg) / 2,
                                             -s.z_surf + options.sole_thickness / 2])
        act = robot.actuators
        self.u_max = np.array(act.u_max, float)
        self.k_voltage = self.u_max / np.array(act.qd_max, float)
        scale = float(options.friction_scale)
        self.u_d, self.u_v = np.array(act.u_d, float) * scale, np.array(act.u_v, float) * scale
        if options.friction == "coulomb":
            m.dof_frictionloss[self.dof_index] = self.u_d
            m.dof_damping[self.dof_index] = self.u_v
        self._dry, self._c_r = 2.0 * self.u_d / np.pi, float(options.c_r)
        # joints as slices when MuJoCo keeps Pinocchio's order (views, no fancy-index copies)
        self._qpos, self._dofs = _as_slice(self.qpos_index), _as_slice(self.dof_index)
        d = self.data
        d.ctrl[:] = 0.0
        d.qfrc_applied[:] = 0.0  # only the joints' entries are written from here on
        self._friction_rows = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
        self.time = 0.0

    # ---- state -------------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    def reset(self, q, qd, base_pose=None, base_twist=None, t0: float = 0.0) -> None:
        """Place the robot: joints (n,), base pose (7,) and twist (6,) in Pinocchio conventions."""
        self._write_state(self.data, q, qd, base_pose, base_twist, t0)
        self.time = t0

    def _write_state(self, d, q, qd, base_pose, base_twist, t0: float = 0.0) -> None:
        import mujoco

        mujoco.mj_resetData(self.model, d)
        d.qpos[self.qpos_index] = q
        d.qvel[self.dof_index] = qd
        if self.free:
            pose = np.asarray(base_pose, float)
            d.qpos[0:3] = pose[:3]
            d.qpos[3:7] = [pose[6], pose[3], pose[4], pose[5]]
            twist = np.zeros(6) if base_twist is None else np.asarray(base_twist, float)
            R = _mat(d.qpos[3:7])
            d.qvel[0:3] = R @ twist[:3]
            d.qvel[3:6] = twist[3:]
        d.time = t0
        mujoco.mj_forward(self.model, d)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.qpos[self.qpos_index].copy(), d.qvel[self.dof_index].copy()

    def measure(self) -> "Measurement":
        """What a humanoid's sensors give a balance controller now: the base pose and twist
        (IMU and odometry), the centre of mass and its velocity (a kinematic estimator) and each
        sole's ground wrench (foot force/torque sensors). The positions and contact forces are
        those MuJoCo computed at the last step's start (one plant step old, as a sensor sample);
        the base pose and twist are current."""
        import mujoco

        m, d = self.model, self.data
        mujoco.mj_subtreeVel(m, d)
        root = 1 if self.free else 0
        sample = PlantSample(self, float(d.time), d.qpos.copy(), d.qvel.copy(), d.qacc, None, None,
                             None, (d.geom_xpos[self._sole_index].copy(),
                                    d.geom_xmat[self._sole_index].copy()),
                             self._ground_contacts(), d.subtree_com[root].copy())
        return Measurement(t=sample.t, base_pose=sample.base_pose, base_twist=sample.base_twist,
                           com=sample.com, com_velocity=d.subtree_linvel[root].copy(), contacts=sample)

    def saturate(self, u_cmd: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor torque after the voltage line and the torque box, and which limit acted
        (SATURATION_NONE, SATURATION_VOLTAGE, SATURATION_TORQUE per joint; the box wins)."""
        u = np.asarray(u_cmd, float)
        voltage = torque = None
        if self.options.voltage_limits:
            back_emf = self.k_voltage * qd
            v = np.clip(u, -self.u_max - back_emf, self.u_max - back_emf)
            voltage, u = v != u, v
        if self.options.torque_limits:
            b = np.clip(u, -self.u_max, self.u_max)
            torque, u = b != u, b
        code = np.zeros(len(u), dtype=np.int8)
        if voltage is not None:
            code[voltage] = SATURATION_VOLTAGE
        if torque is not None:
            code[torque] = SATURATION_TORQUE
        return u, code

    def step(self, command) -> PlantSample:
        """One plant step with a joint command held (`simulate.controller.JointCommand`: tau,
        q, qd, kp, kd); returns what was measured at the step's start (state, applied torques,
        contact wrenches, accelerations).

        The servo law u = tau + kp (q_ref - q) + kd (qd_ref - qd) is evaluated here, at every
        plant step, then saturated. Velocity-proportional terms are integrated implicitly
        (MuJoCo's implicitfast integrator, through the joints' damping): kd on joints that are not
        saturated, the voltage line's slope u_max/qd_max on joints held on it, and the slope of
        eq. 4 friction; each is added back explicitly at the current velocity, so the torque at
        the step's start is exactly the law's, and the step is stable for any gain."""
        import mujoco

        m, d = self.model, self.data
        dofs = self._dofs
        q, qd = d.qpos[self._qpos], d.qvel[dofs]
        u, code = self.saturate(command.torque(q, qd), qd)
        damping = command.kd * (code == SATURATION_NONE) + self.k_voltage * (code == SATURATION_VOLTAGE)
        if self.options.friction == "eq4":
            cq = self._c_r * qd
            friction = self._dry * np.arctan(cq) + self.u_v * qd
            damping += self._dry * self._c_r / (1.0 + cq * cq) + self.u_v
            drive = u - friction
        elif self.options.friction == "coulomb":
            drive = u - self.u_v * qd  # viscous part; the dry part is MuJoCo's frictionloss
            damping += self.u_v
        else:
            drive = u
        m.dof_damping[dofs] = damping
        d.qfrc_applied[dofs] = drive + damping * qd
        t, qpos, qvel = float(d.time), d.qpos.copy(), d.qvel.copy()
        mujoco.mj_step(m, d)
        self.time = float(d.time)
        if self.options.friction == "eq4":
            fr = friction
        elif self.options.friction == "coulomb":
            fr = self.u_v * qvel[self.dof_index] - self._dry_friction()
        else:
            fr = np.zeros(len(u))
        # after mj_step, positions, contacts and accelerations are still those of the step's start
        soles = (d.geom_xpos[self._sole_index].copy(), d.geom_xmat[self._sole_index].copy())
        root = 1 if self.free else 0
        return PlantSample(self, t, qpos, qvel, d.qacc.copy(), u, fr, code, soles,
                           self._ground_contacts(), d.subtree_com[root].copy())

    def _dry_friction(self) -> np.ndarray:
        """Joint torques of MuJoCo's frictionloss rows (coulomb model), acting on the joints."""
        d = self.data
        out = np.zeros(self.model.nv)
        rows = np.nonzero(d.efc_type[:d.nefc] == self._friction_rows)[0]
        if rows.size:
            out[d.efc_id[rows]] = d.efc_force[rows]
        return out[self.dof_index]

    def _ground_contacts(self):
        """Ground contacts of this step: (robot geom ids, world points, world forces on the
        robot, normal forces), or None."""
        d = self.data
        n = d.ncon
        if not n:
            return None
        con = d.contact
        geoms = con.geom[:n]
        ground = (geoms == self._floor).any(axis=1)
        if not ground.any():
            return None
        idx = np.flatnonzero(ground)
        g1, g2 = geoms[idx, 0], geoms[idx, 1]
        # elliptic cones: a contact's first efc rows are its contact-frame force (normal, t1, t2)
        f_local = d.efc_force[con.efc_address[idx][:, None] + self._three]
        frames = con.frame[idx].reshape(-1, 3, 3)           # rows: normal, t1, t2 (world)
        f_world = np.einsum("kij,ki->kj", frames, f_local)  # force of geom1 on geom2
        on_first = g1 != self._floor
        f_world[on_first] *= -1.0
        return np.where(on_first, g1, g2), con.pos[idx], f_world, f_local[:, 0]

    # ---- Pinocchio coordinates (tests, metrics) -------------------------------------------------
    def velocity_map(self, base_quat_xyzw=None) -> np.ndarray:
        """T with v_mujoco = T v_pinocchio at a base orientation (nv x nv)."""
        m = self.model
        nv = self.robot.nv
        T = np.zeros((m.nv, nv))
        if self.free:
            qx, qy, qz, qw = base_quat_xyzw
            T[0:3, 0:3] = _mat([qw, qx, qy, qz])
            T[3:6, 3:6] = np.eye(3)
        T[self.dof_index, self.robot.v_index] = 1.0
        return T

    def dynamics(self, q_pin: np.ndarray, v_pin: np.ndarray):
        """MuJoCo's mass matrix and bias forces at a Pinocchio state (q, v), in Pinocchio's
        coordinates: (M, b) with M a = tau - b for the same generalized forces."""
        import mujoco

        m, d = self.model, mujoco.MjData(self.model)
        robot = self.robot
        qj = q_pin[robot.q_index]
        vj = v_pin[robot.v_index]
        self._write_state(d, qj, vj, q_pin[:7] if self.free else None,
                          v_pin[:6] if self.free else None)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        T = self.velocity_map(q_pin[3:7] if self.free else None)
        Tdot = np.zeros_like(T)
        if self.free:
            R = T[0:3, 0:3]
            w = v_pin[3:6]
            W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            Tdot[0:3, 0:3] = R @ W
        M_pin = T.T @ M @ T
        b_pin = T.T @ (d.qfrc_bias + M @ (Tdot @ v_pin))
        return M_pin, b_pin, d

    def total_mass(self) -> float:
        return float(np.sum(self.model.body_mass))


def copy_options(options: PlantOptions, **changes) -> PlantOptions:
    return replace(options, **changes)
