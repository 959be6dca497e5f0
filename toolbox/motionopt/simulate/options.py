"""How the plant differs from the ideal model: `PlantOptions`, the values the robustness variants
change (`simulate.variants`), checked against the stage's named choices (`simulate.choices`); and
the clock rules (`clock_problems`, `span_problems`) the study schema and the stage share.

Light (no numpy, no MuJoCo): the study schema imports it."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.errors import UserError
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


# ---- the clock: whole plant steps, bounded loops --------------------------------------------

def whole_steps(period: float, step: float) -> int | None:
    """period / step if it is a whole number >= 1 (to rounding), else None: the loop holds each
    command, and delays it, over whole plant steps (simulate.master). The study schema refuses
    what this refuses, so it lives here, in the light options module (no numpy, no MuJoCo)."""
    ratio = period / step
    if not math.isfinite(ratio):
        return None
    n = int(round(ratio))
    return n if n >= 1 and abs(ratio - n) <= 1e-9 * max(1.0, ratio) else None


STUDY_NAMES = {key: f"simulate.{key}" for key in ("plant_step", "control_rate", "settle", "hold", "robustness")}


def clock_problems(plant_step: float, control_rate: float, variants=(), *,
                   names: dict = STUDY_NAMES) -> list[tuple]:
    """(key, message) for a control period, or a variant's delay, that is not a whole number of
    plant steps. Key "control_rate" is about both settings (the caller names the one the user set),
    an int the index of the variant in `variants`. One rule for the study schema and the command
    line; `names` is how each names the settings."""
    from .variants import VARIANTS, split

    step = f"({names['plant_step']} = {plant_step:g} s)"
    out = []
    if whole_steps(1.0 / control_rate, plant_step) is None:
        out.append(("control_rate", f"the control period 1 / {names['control_rate']} = "
                                    f"{1.0 / control_rate:.6g} s is not a whole number of plant steps {step}"))
    for i, name in enumerate(variants):
        delay = split(name)[1] if name in VARIANTS else None
        if delay and whole_steps(delay, plant_step) is None:
            out.append((i, f"variant '{name}' delays commands by {delay:g} s, not a whole number of "
                           f"plant steps {step}"))
    return out


def span_problems(plant_step: float, control_rate: float, span: float, longest: float | None = None, *,
                  names: dict = STUDY_NAMES) -> list[tuple[str, str]]:
    """(key, message) for a clock that would not end: a control period longer than the `span` s
    simulated (settle + motion + hold; the loop runs whole periods, so a 1e-6 Hz rate would run
    1e9 plant steps in its first one), or more plant or control steps over `longest` s (default:
    span; a free-time study's longest motion) than the simulation_steps limit. Within these the
    loop runs at most ~2.5 x the limit's plant steps."""
    from ..core.limits import LIMITS

    longest = span if longest is None else longest
    period, out = 1.0 / control_rate, []
    if period > span:
        motion = "motion" if longest == span else "shortest motion"
        out.append(("control_rate", f"the control period 1 / {names['control_rate']} = {period:.6g} s is "
                                    f"longer than the {span:g} s simulated (settle + {motion} + hold)"))
    cap = LIMITS["simulation_steps"].value()
    for key, steps in (("plant_step", longest / plant_step), ("control_rate", longest * control_rate)):
        if steps > cap:
            out.append((key, f"{steps:.3g} {key.split('_')[0]} steps over {longest:g} s (settle + motion "
                             f"+ hold) is more than the limit of {cap} ({LIMITS['simulation_steps'].hint()})"))
    return out
