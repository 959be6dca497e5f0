"""The co-simulation master: reference source -> joint controller -> plant, on a fixed clock.

The three parts meet through small interfaces, so any one can be replaced (an FMU plant, another
controller):

* source: `start(t0) -> Setpoint`, `step(h) -> Setpoint` (outputs after advancing by h), `close()`
  (`simulate.sources`);
* controller: `command(setpoint, q, qd) -> u_cmd` (`simulate.controller.JointPD`); a controller
  with `measures = True` is called `command(setpoint, q, qd, measurement)` instead
  (`simulate.stabilizer.Stabilizer`);
* plant: `dt`, `reset(q, qd, base_pose, base_twist, t0)`, `joint_state() -> (q, qd)`,
  `step(u_cmd) -> sample` (`simulate.plant.MujocoPlant`), and `measure() -> measurement` for
  controllers that ask for one.

Every control period (a whole number of plant steps) the master reads the encoders, asks the
controller for a command from the source's current outputs, and holds it over the plant steps
(zero-order hold). A control delay d shifts the commands by d / plant step steps (the first
command fills the delay line). The trace records, at every control instant, the setpoint, the
command and the plant's sample.
"""

from __future__ import annotations

import sys
import time as _time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

# the clock rules live with the stage's options (light: the study schema refuses what they refuse);
# named here too, where the loop applies them
from .options import STUDY_NAMES, clock_problems, span_problems, whole_steps  # noqa: F401


@dataclass
class Trace:
    """What one co-simulation produced: per control instant the setpoint, the command and the
    plant sample (`simulate.sensing.PlantSample`); `stopped` is the reason an early stop gave."""

    setpoints: list = field(default_factory=list)
    commands: list = field(default_factory=list)
    samples: list = field(default_factory=list)
    stopped: str | None = None
    wall_seconds: float = 0.0
    plant_steps: int = 0

    @property
    def t(self) -> np.ndarray:
        return np.array([s.t for s in self.samples])

    def stack(self, name: str) -> np.ndarray:
        return np.array([getattr(s, name) for s in self.samples])

    def reference(self, name: str) -> np.ndarray:
        return np.array([getattr(s, name) for s in self.setpoints])


def _whole(period: float, step: float, what: str) -> int:
    from ..core.errors import UserError

    n = whole_steps(period, step)
    if n is None:
        raise UserError(f"{what} must be a whole number of plant steps (got {period / step:.6g})", field=what)
    return n


def cosimulate(source, controller, plant, *, initial: dict, duration: float, control_period: float,
               delay: float = 0.0, settle: float = 0.0, stop=None, progress=None,
               label: str = "") -> Trace:
    """Run the loop for `duration` s from the source's start.

    initial: {"q", "qd", "base_pose", "base_twist", "t0"} where the plant starts (Pinocchio
    conventions). settle: seconds before t0 during which the controller holds the source's first
    outputs (the robot settles on its ground before the motion starts; the plant clock runs from
    t0 - settle, the source's from t0). stop(sample, setpoint) -> str | None ends the run early
    with that reason (a fall). progress: a text stream for one line every ~2 s of wall time.
    """
    dt = plant.dt
    n_sub = _whole(control_period, dt, "control_period")
    n_delay = _whole(delay, dt, "delay") if delay > 0 else 0
    n_settle = int(round(settle / control_period)) if settle > 0 else 0
    n_control = int(np.floor(duration / control_period + 1e-9)) + 1
    t0 = float(initial.get("t0", 0.0))
    plant.reset(initial["q"], initial["qd"], initial.get("base_pose"), initial.get("base_twist"),
                t0 - n_settle * control_period)
    trace = Trace()
    started = last = _time.perf_counter()
    setpoint = source.start(t0)
    line: deque | None = None
    measures = bool(getattr(controller, "measures", False))
    try:
        for k in range(-n_settle, n_control):
            q, qd = plant.joint_state()
            if measures:
                command = controller.command(setpoint, q, qd, plant.measure())
            else:
                command = controller.command(setpoint, q, qd)
            if n_delay and line is None:
                line = deque([command] * n_delay)
            for i in range(n_sub):
                if n_delay:
                    line.append(command)
                    applied = line.popleft()
                else:
                    applied = command
                sample = plant.step(applied)
                trace.plant_steps += 1
                if i == 0:
                    trace.setpoints.append(setpoint)
                    trace.commands.append(applied)
                    trace.samples.append(sample)
            if stop is not None:
                reason = stop(trace.samples[-1], setpoint)
                if reason:
                    trace.stopped = reason
                    break
            if 0 <= k < n_control - 1:
                setpoint = source.step(control_period)
            now = _time.perf_counter()
            if progress is not None and now - last > 2.0:
                sim = (k + 1 + n_settle) * control_period
                print(f"simulate{label}: {sim:.2f} / {duration + settle:.2f} s simulated "
                      f"({(now - started) / max(sim, 1e-9):.1f} s per simulated s)",
                      file=progress, flush=True)
                last = now
    finally:
        source.close()
    trace.wall_seconds = _time.perf_counter() - started
    return trace


