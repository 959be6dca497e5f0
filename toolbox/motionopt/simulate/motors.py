"""The joint motors as the plant applies them: `robot.yaml` `actuators:` (friction scaled by the
options), the torque box and voltage line a motor saturates on, and joint friction (eq. 4, or
MuJoCo's Coulomb elements). Numpy only: the plant (`simulate.plant`) writes the results into
MuJoCo."""

from __future__ import annotations

import numpy as np

from .options import PlantOptions

SATURATION_NONE, SATURATION_TORQUE, SATURATION_VOLTAGE = 0, 1, 2


class Motors:
    """u_max, k_voltage = u_max / qd_max, u_d, u_v (friction-scaled) per joint, in the robot's
    joint order; `saturate` and `servo` are what one plant step asks of them."""

    def __init__(self, actuators, options: PlantOptions):
        self.options = options
        self.u_max = np.array(actuators.u_max, float)
        self.k_voltage = self.u_max / np.array(actuators.qd_max, float)
        scale = float(options.friction_scale)
        self.u_d, self.u_v = np.array(actuators.u_d, float) * scale, np.array(actuators.u_v, float) * scale
        self._dry, self._c_r = 2.0 * self.u_d / np.pi, float(options.c_r)

    def set_coulomb(self, model, dof_index) -> None:
        """The "coulomb" model is MuJoCo's: frictionloss = u_d, damping = u_v on the joints."""
        if self.options.friction == "coulomb":
            model.dof_frictionloss[dof_index] = self.u_d
            model.dof_damping[dof_index] = self.u_v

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

    def servo(self, command, q: np.ndarray, qd: np.ndarray):
        """The servo law of a command at (q, qd), saturated, and friction: (u, code, drive,
        damping, friction). drive = u - friction is the joint torque; damping is its slope in qd
        that the step integrates implicitly (kd unless saturated, the voltage line's slope, the
        friction's). friction is None for "coulomb": MuJoCo solves its dry part in the step."""
        u, code = self.saturate(command.torque(q, qd), qd)
        damping = command.kd * (code == SATURATION_NONE) + self.k_voltage * (code == SATURATION_VOLTAGE)
        if self.options.friction == "eq4":
            cq = self._c_r * qd
            friction = self._dry * np.arctan(cq) + self.u_v * qd
            damping += self._dry * self._c_r / (1.0 + cq * cq) + self.u_v
            drive = u - friction
        elif self.options.friction == "coulomb":
            friction = None
            drive = u - self.u_v * qd  # viscous part; the dry part is MuJoCo's frictionloss
            damping += self.u_v
        else:
            friction = np.zeros(len(u))
            drive = u
        return u, code, drive, damping, friction
