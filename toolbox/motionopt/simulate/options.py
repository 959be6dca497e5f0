"""How the plant differs from the ideal model: `PlantOptions`, the values the robustness variants
change (`simulate.variants`), checked against the stage's named choices (`simulate.choices`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import UserError
from .choices import COLLISION_MODES, FRICTION_MODELS, GROUND_PRESETS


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
