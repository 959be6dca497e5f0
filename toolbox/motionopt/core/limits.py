"""Resource limits: how large a study, a robot file or a sweep may be, checked before anything big
is allocated (a 1 kB YAML file must not be able to ask for terabytes).

Each limit has a default that leaves room for every real study, and an environment variable
`MOTIONOPT_MAX_<NAME>` that raises it (the sweep size also has `--max-points`). docs/studies.md,
"Limits", lists them; `tests/test_hostile_inputs.py` proves each one is enforced.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from .errors import UserError


@dataclass(frozen=True)
class Limit:
    """One named limit: its default, what it counts, and the variable that raises it."""

    name: str
    default: int
    counts: str

    @property
    def env(self) -> str:
        return f"MOTIONOPT_MAX_{self.name.upper()}"

    def value(self) -> int:
        """The limit in force: $MOTIONOPT_MAX_<NAME> if set (a positive integer), else the default."""
        text = os.environ.get(self.env, "").strip()
        if not text:
            return self.default
        try:
            value = int(text.replace("_", ""))
        except ValueError:
            value = 0
        if value < 1:
            raise UserError(f"expected a positive integer, got '{text}'", source=self.env)
        return value

    def hint(self) -> str:
        return f"raise it with {self.env}=N"


LIMITS = {limit.name: limit for limit in (
    Limit("yaml_bytes", 1 << 20, "bytes of one YAML file (study, extended study, robot.yaml)"),
    Limit("yaml_nodes", 50_000, "values in one YAML file, counting each expansion of an alias"),
    Limit("yaml_depth", 64, "levels of nested mappings and lists in one YAML file"),
    Limit("model_bytes", 64 << 20, "bytes of a URDF or SRDF file a robot.yaml names"),
    Limit("sweep_points", 10_000, "points of one sweep (also --max-points)"),
    Limit("integration_points", 2_001, "discretization.integration_points"),
    Limit("constraint_points", 1_001, "discretization.constraint_points"),
    Limit("coefficients", 200, "discretization.coefficients (per joint)"),
    Limit("dense_points", 100_000, "dense verification points: dense_factor x constraint_points"),
    Limit("instants", 1_000, "instants ('at' values) of all criteria and constraints"),
    Limit("samples", 2_000_000, "reference samples: post.rate x the longest duration (retimed copy "
                                "included), and those of `motionopt export --rate`"),
    Limit("toppra_gridpoints", 100_000, "post.checks.toppra_gridpoints"),
    Limit("simulation_steps", 5_000_000, "plant steps of `simulate` (settle + longest duration + hold) / "
                                         "plant_step, and control steps at control_rate"),
    Limit("workers_per_core", 8, "point processes `motionopt run` starts at once (--workers N, "
                                 "--dask-local N), per core of the machine"),
)}


def limit(name: str) -> int:
    """The value in force of the limit `name` (see LIMITS)."""
    return LIMITS[name].value()


def human_bytes(n: float) -> str:
    """'3.4 GB' (powers of 1000, the unit people compare with their machine's memory)."""
    for unit in ("bytes", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.3g} {unit}"
        n /= 1000.0
