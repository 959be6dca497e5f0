"""The joint controller of the co-simulation: PD around the reference plus its feed-forward torque.

    u = tau_ff + kp (q_ref - q) + kd (qd_ref - qd)

At each control instant the controller hands the plant a `JointCommand` (setpoint and gains); the
plant's joint servo evaluates the law at every plant step until the next command, as a motor
drive does, and integrates its damping implicitly (`simulate.plant.MujocoPlant.step`).

Gains are per actuator type, in the `controller:` section of `models/<robot>/robot.yaml`
(a key may also be a joint name, which overrides its type; the key `stabilizer` holds the
balance stabilizer's gains, `simulate.stabilizer`), and a study may override them
(`simulate.gains`). A joint without gains gets the documented default below. One `command` call:
the master owns time, delays and the plant.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..core.errors import UserError

# Default when neither robot.yaml nor the study gives gains: full motor torque u_max at an error
# of DEFAULT_ERROR_AT_U_MAX rad (or m), and kd = kp * DEFAULT_KD_TIME (a 50 ms velocity horizon).
DEFAULT_ERROR_AT_U_MAX = 0.15
DEFAULT_KD_TIME = 0.05
# the key of `controller:` that holds the stabilizer's gains (simulate.stabilizer), not a joint's
STABILIZER_KEY = "stabilizer"


@dataclass(frozen=True)
class JointCommand:
    """What the joint servo holds between control instants: feed-forward torque, position and
    velocity setpoints (n,) and the PD gains (n,)."""

    tau: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    kp: np.ndarray
    kd: np.ndarray

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The law at a measured state, before saturation."""
        return self.tau + self.kp * (self.q - q) + self.kd * (self.qd - qd)


@dataclass(frozen=True)
class JointPD:
    """kp [N m/rad], kd [N m s/rad] per joint, in the robot's joint order."""

    kp: np.ndarray
    kd: np.ndarray

    def command(self, setpoint, q: np.ndarray, qd: np.ndarray) -> JointCommand:
        """The servo command for a setpoint (q, qd, tau); this PD needs no measurement (q, qd
        are there for controllers that do)."""
        return JointCommand(tau=setpoint.tau, q=setpoint.q, qd=setpoint.qd, kp=self.kp, kd=self.kd)


def controller_gains(robot, overrides: dict | None = None) -> tuple[JointPD, dict]:
    """The PD gains of `robot` (robot.yaml `controller:`, as the loader kept it on the RobotModel,
    then `overrides` by type or joint name, then the default). Returns the controller and, per
    joint, where its gains came from."""
    types = dict(zip(robot.joint_names, robot.joint_types))
    known = set(types.values()) | set(robot.joint_names)
    section = {k: v for k, v in robot.controller.items() if k != STABILIZER_KEY}
    for key, entry in section.items():
        if key not in known:
            from ..core.errors import did_you_mean

            raise robot.controller.error((key,), f"'{key}' is neither an actuator type nor a joint "
                                         f"of the robot{did_you_mean(key, sorted(known))}")
        _check_gains(entry, lambda sub, msg, key=key: robot.controller.error((key,) + sub, msg))
    for key, entry in (overrides or {}).items():
        if key not in known:
            from ..core.errors import did_you_mean

            raise UserError(f"'{key}' is neither an actuator type nor a joint of robot "
                            f"'{robot.name}'{did_you_mean(key, sorted(known))}", field=f"simulate.gains.{key}")
        _check_gains(entry, lambda sub, msg, key=key: UserError(
            msg, field=".".join(["simulate", "gains", key, *map(str, sub)])))
    n = robot.n_joints
    kp, kd, origin = np.zeros(n), np.zeros(n), {}
    u_max = np.asarray(robot.actuators.u_max, float)
    for j, name in enumerate(robot.joint_names):
        kp[j] = u_max[j] / DEFAULT_ERROR_AT_U_MAX
        kd[j] = kp[j] * DEFAULT_KD_TIME
        origin[name] = "default"
        for where, source in (("robot.yaml", section), ("study", overrides or {})):
            for key in (types.get(name), name):
                entry = source.get(key) if key is not None else None
                if entry:
                    kp[j] = float(entry.get("kp", kp[j]))
                    kd[j] = float(entry.get("kd", kd[j]))
                    origin[name] = f"{where}:{key}"
    return JointPD(kp=kp, kd=kd), origin


def _check_gains(entry, error) -> None:
    if not isinstance(entry, Mapping):
        raise error((), "expected a mapping {kp: N m/rad, kd: N m s/rad}")
    for key, value in entry.items():
        if key not in ("kp", "kd"):
            raise error((key,), f"unknown key '{key}' (allowed: kp, kd)")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) \
                or value < 0:
            raise error((key,), f"expected a number >= 0, got {value!r}")
