"""The MuJoCo plant: the robot of `robot.yaml` simulated by an independent physics engine.

`MujocoPlant` compiles the spec `simulate.spec.build_spec` builds from the same URDF Pinocchio
reads, and steps it with the motors of `simulate.motors`. Its interface is three calls (`reset`,
`step`, `joint_state`), and `measure` (base, centre of mass, sole wrenches; `simulate.sensing`)
for a controller that asks for it: the co-simulation master (`simulate.master`) never touches
MuJoCo, so another plant (an FMU) can take its place.

Conventions at the interface are Pinocchio's: joint vectors in `robot.joint_names` order, base
pose (x, y, z, qx, qy, qz, qw) in the world, base twist and acceleration in the base frame
(linear, angular). MuJoCo's free joint uses (w, x, y, z) and a world-frame linear velocity; the
conversions live here and in `simulate.sensing`, nowhere else.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import UserError
from .collision import FLOOR, sole_centre
from .motors import Motors
from .options import PlantOptions
from .payload import CarriedObject
from .rigid import rotation_wxyz, skew
from .sensing import Measurement, PlantSample, ground_contacts
from .spec import build_spec


def _as_slice(index: np.ndarray):
    """A slice equal to an index array of consecutive integers, else the array itself."""
    if len(index) and np.all(np.diff(index) == 1):
        return slice(int(index[0]), int(index[-1]) + 1)
    return index


class MujocoPlant:
    """The simulated robot. `reset` places it, `step(u_cmd)` advances one plant step with a motor
    torque command (saturated by `motors`, as a motor would), `joint_state` is what encoders read."""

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
        self.joint_names = robot.joint_names
        self.free = robot.floating_base
        self._index(mujoco, robot)
        # contact frame placement in its sole geom: the geom's frame is the contact frame
        # shifted along its normal to the box centre
        self._sole_offset = {c: sole_centre(contact.sole, options.sole_thickness)
                             for c, contact in robot.contacts.items()}
        self.motors = Motors(robot.actuators, options)
        self.motors.set_coulomb(self.model, self.dof_index)
        d = self.data
        d.ctrl[:] = 0.0
        d.qfrc_applied[:] = 0.0  # only the joints' entries are written from here on
        self._friction_rows = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
        self.time = 0.0

    def _index(self, mujoco, robot) -> None:
        """MuJoCo's addresses of the robot's joints, soles and floor."""
        m = self.model
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in robot.joint_names]
        if min(jids) < 0:
            missing = [j for j, i in zip(robot.joint_names, jids) if i < 0]
            raise UserError(f"joints {', '.join(missing)} are not in the MuJoCo plant")
        self.qpos_index = np.array([m.jnt_qposadr[i] for i in jids])
        self.dof_index = np.array([m.jnt_dofadr[i] for i in jids])
        self._sole_ids = {c: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g)
                          for c, g in self.sole_geoms.items()}
        self._floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
        self._sole_index = np.array(list(self._sole_ids.values()), dtype=int)
        # joints as slices when MuJoCo keeps Pinocchio's order (views, no fancy-index copies)
        self._qpos, self._dofs = _as_slice(self.qpos_index), _as_slice(self.dof_index)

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
            R = rotation_wxyz(d.qpos[3:7])
            d.qvel[0:3] = R @ twist[:3]
            d.qvel[3:6] = twist[3:]
        d.time = t0
        mujoco.mj_forward(self.model, d)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.qpos[self.qpos_index].copy(), d.qvel[self.dof_index].copy()

    def measure(self) -> Measurement:
        """What a humanoid's sensors give a balance controller now: the base pose and twist
        (IMU and odometry), the centre of mass and its velocity (a kinematic estimator) and each
        sole's ground wrench (foot force/torque sensors). The positions and contact forces are
        those MuJoCo computed at the last step's start (one plant step old, as a sensor sample);
        the base pose and twist are current."""
        import mujoco

        m, d = self.model, self.data
        mujoco.mj_subtreeVel(m, d)
        root = 1 if self.free else 0
        sample = self._sample(float(d.time), d.qpos.copy(), d.qvel.copy(), d.qacc, None, None, None)
        return Measurement(t=sample.t, base_pose=sample.base_pose, base_twist=sample.base_twist,
                           com=sample.com, com_velocity=d.subtree_linvel[root].copy(), contacts=sample)

    def _sample(self, t, qpos, qvel, qacc, u, friction, code) -> PlantSample:
        """A sample of the state given and of MuJoCo's current positions and contacts (after
        mj_step still those of the step's start)."""
        d = self.data
        soles = (d.geom_xpos[self._sole_index].copy(), d.geom_xmat[self._sole_index].copy())
        root = 1 if self.free else 0
        return PlantSample(self, t, qpos, qvel, qacc, u, friction, code, soles,
                           ground_contacts(d, self._floor), d.subtree_com[root].copy())

    def step(self, command) -> PlantSample:
        """One plant step with a joint command held (`simulate.controller.JointCommand`: tau,
        q, qd, kp, kd); returns what was measured at the step's start (state, applied torques,
        contact wrenches, accelerations).

        The servo law u = tau + kp (q_ref - q) + kd (qd_ref - qd) is evaluated here, at every
        plant step, then saturated (`Motors.servo`). Velocity-proportional terms are integrated
        implicitly (MuJoCo's implicitfast integrator, through the joints' damping): kd on joints
        that are not saturated, the voltage line's slope u_max/qd_max on joints held on it, and
        the slope of eq. 4 friction; each is added back explicitly at the current velocity, so
        the torque at the step's start is exactly the law's, and the step is stable for any gain."""
        import mujoco

        m, d = self.model, self.data
        dofs = self._dofs
        q, qd = d.qpos[self._qpos], d.qvel[dofs]
        u, code, drive, damping, friction = self.motors.servo(command, q, qd)
        m.dof_damping[dofs] = damping
        d.qfrc_applied[dofs] = drive + damping * qd
        t, qpos, qvel = float(d.time), d.qpos.copy(), d.qvel.copy()
        mujoco.mj_step(m, d)
        self.time = float(d.time)
        if friction is None:  # coulomb: viscous at the start velocity, dry as MuJoCo solved it
            friction = self.motors.u_v * qvel[self.dof_index] - self._dry_friction()
        return self._sample(t, qpos, qvel, d.qacc.copy(), u, friction, code)

    def _dry_friction(self) -> np.ndarray:
        """Joint torques of MuJoCo's frictionloss rows (coulomb model), acting on the joints."""
        d = self.data
        out = np.zeros(self.model.nv)
        rows = np.nonzero(d.efc_type[:d.nefc] == self._friction_rows)[0]
        if rows.size:
            out[d.efc_id[rows]] = d.efc_force[rows]
        return out[self.dof_index]

    # ---- Pinocchio coordinates (tests, metrics) -------------------------------------------------
    def velocity_map(self, base_quat_xyzw=None) -> np.ndarray:
        """T with v_mujoco = T v_pinocchio at a base orientation (nv x nv)."""
        m = self.model
        nv = self.robot.nv
        T = np.zeros((m.nv, nv))
        if self.free:
            qx, qy, qz, qw = base_quat_xyzw
            T[0:3, 0:3] = rotation_wxyz([qw, qx, qy, qz])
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
            Tdot[0:3, 0:3] = R @ skew(v_pin[3:6])
        M_pin = T.T @ M @ T
        b_pin = T.T @ (d.qfrc_bias + M @ (Tdot @ v_pin))
        return M_pin, b_pin, d

    def total_mass(self) -> float:
        return float(np.sum(self.model.body_mass))
