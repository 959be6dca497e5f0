"""The stage sections of the study schema: `solver`, `post`, `exports`, `dashboard`, `simulate`.

Their choices and value rules are the stages' own, taken from the stages' light option modules
(no casadi, MuJoCo or numpy graph code: `optimize.options`, `export.options`,
`post.options`, `simulate.choices`, `simulate.options`), so what a stage would refuse after the
solve is refused when the study loads.
"""

import dataclasses
from typing import Annotated, Any, Literal, Optional

from pydantic import AfterValidator, Field, model_validator

# the choices of the enumerated fields come from the modules that use them (light ones: no casadi,
# no MuJoCo), so a value added there is accepted here
from ..export.options import FORMATS as EXPORT_FORMATS
from ..optimize.options import DEFAULT_GUESS, DEFAULT_HESSIAN, GUESSES, HESSIANS, LINEAR_SOLVERS
from ..simulate.choices import COLLISION_MODES, FRICTION_MODELS, GROUND_PRESETS, SOURCES
from .values import (Bool, Fraction, FrozenDict, Int, Map, Model, Name, NonNegative, Positive, Scalar,
                     field_error)

# ---- solver, post-processing, outputs -------------------------------------------------------


def _ipopt_options(options):
    """Only the allow-listed IPOPT options (numbers, keywords: nothing naming a file or library)."""
    from ..optimize.options import check_option

    for name, value in options.items():
        problem = check_option(name, value)
        if problem:
            raise field_error((name,), problem)
    return options


class Solver(Model):
    hessian: Literal[HESSIANS] = DEFAULT_HESSIAN
    tol: Positive = 1.0e-6
    max_iter: Annotated[Int, Field(ge=0, le=2**31 - 1)] = 500  # IPOPT's integer range
    linear_solver: Literal[LINEAR_SOLVERS] = "mumps"
    print_level: Annotated[Int, Field(ge=0, le=12)] = 0
    compile: Bool = True
    time_limit: Positive = 900.0
    warm_start: Name = "nearest"  # 'nearest' | 'none' | path to a finished run folder
    guess: Literal[GUESSES] = DEFAULT_GUESS  # the start without a warm start (optimize.guess)
    options: Annotated[Map(Scalar), AfterValidator(_ipopt_options)] = Field(default_factory=lambda: FrozenDict())


class Post(Model):
    enabled: Bool = True
    rate: Positive = 200.0
    retime_factor: Optional[Positive] = None
    # options of motionopt.post.post_process (docs/post.md), e.g. accel_limits, jerk_limits,
    # transition_payload; names and values checked here (post/options.py), robot names with the
    # robot (study/checks.py)
    checks: Map(Any) = Field(default_factory=lambda: FrozenDict())

    @model_validator(mode="after")
    def _check_names(self):
        from difflib import get_close_matches

        from ..post.options import PostOptions

        known = sorted(f.name for f in dataclasses.fields(PostOptions)
                       if f.name not in ("retime_factors",))
        for key in self.checks:
            if key not in known:
                hint = get_close_matches(key, known, n=1)
                raise field_error(("checks", key), "unknown post option" + (
                    f" (did you mean '{hint[0]}'?)" if hint else f" (known: {', '.join(known)})"))
        from ..post.options import option_problems

        for subpath, message in option_problems(self.checks)[:1]:  # values too, at load
            raise field_error(("checks", *subpath), message)
        return self


class Exports(Model):
    formats: tuple[Literal[EXPORT_FORMATS], ...] = ("csv",)

    @model_validator(mode="after")
    def _check(self):
        seen = set()
        for i, f in enumerate(self.formats):
            if f in seen:
                raise field_error(("formats", i), f"format '{f}' is listed twice")
            seen.add(f)
        return self


class Dashboard(Model):
    enabled: Bool = False
    compare_with: tuple[Name, ...] = ()


class SimulateTolerances(Model):
    """Where `motionopt simulate` draws the line (docs/simulate.md)."""

    fall_height: Positive = 0.1     # m of base height below the reference: a fall
    fall_tilt: Positive = 0.5       # rad of base tilt from the reference: a fall
    tracking: Positive = 0.1        # rad (or m) of joint tracking error
    slip: Positive = 0.01           # m of support sole drift
    lift: Positive = 0.005          # m of support sole rise
    contact_force: Fraction = 0.05  # of the weight: an unplanned or lost contact
    clearance: NonNegative = 0.005  # m above the ground in the reference: a sole that should not touch


class Simulate(Model):
    """The simulation stage after the exports (docs/simulate.md): the reference played by a joint
    PD + feed-forward controller on a MuJoCo plant, with a robustness set of plant variants."""

    enabled: Bool = False
    source: Literal[SOURCES] = "auto"
    plant_step: Positive = 0.001
    control_rate: Positive = 1000.0
    settle: NonNegative = 0.5         # s standing in the first sample before the motion starts
    hold: NonNegative = 1.0           # s simulated after the motion, holding its last sample
    ground: Literal[tuple(GROUND_PRESETS)] = "default"
    friction: Literal[FRICTION_MODELS] = "eq4"
    collision: Literal[COLLISION_MODES] = "soles"
    gains: Map(Map(NonNegative)) = Field(default_factory=lambda: FrozenDict())  # type or joint -> {kp, kd}
    stabilizer: Bool = True           # the balance stabilizer around the joint PD (simulate/stabilizer.py)
    record_rate: Optional[Positive] = None  # simulated.npz rate (default: the control rate)
    robustness: tuple[Name, ...] = ()
    tolerances: SimulateTolerances = SimulateTolerances()

    @model_validator(mode="after")
    def _check(self):
        from difflib import get_close_matches

        from ..simulate.choices import VARIANTS

        for i, name in enumerate(self.robustness):
            if name not in VARIANTS:
                hint = get_close_matches(name, sorted(VARIANTS), n=1)
                raise field_error(("robustness", i), f"unknown variant '{name}'" + (
                    f" (did you mean '{hint[0]}'?)" if hint else f" (known: {', '.join(VARIANTS)})"))
        for joint, gains in self.gains.items():
            for key in gains:
                if key not in ("kp", "kd"):
                    raise field_error(("gains", joint, key), f"unknown gain '{key}' (expected kp, kd)")
        self._check_whole_plant_steps()
        return self

    def _check_whole_plant_steps(self):
        """The control period and the delay variants' delays are whole numbers of plant steps (the
        simulate stage's own rule, simulate.options.clock_problems): refused here, not by the stage
        after the solve."""
        from ..simulate.options import clock_problems

        for key, message in clock_problems(self.plant_step, self.control_rate, self.robustness)[:1]:
            if key == "control_rate":
                raise field_error(("control_rate" if "control_rate" in self.model_fields_set else "plant_step",),
                                  message)
            raise field_error(("robustness", key), message)
