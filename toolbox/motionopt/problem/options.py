"""The defaults of the study fields the problem builder reads, in one table per section.

The study schema takes its field defaults from these tables (study/motion.py, study/terms.py), so
a validated study and a partial mapping (a test's config, a posture sub-study written by
optimize/posture.py) mean the same problem: a default changed here changes both, and a default
written twice cannot drift (tests/test_option_defaults.py compares every defaulted schema field
with its table). Light: no casadi, no pinocchio.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..geometry.options import SELF_COLLISION
from ..motion.rows import GRID_FACTOR

MOTION = {"free_time": False, "free_initial": False, "final_posture": "free", "rest_start": True,
          "rest_end": True, "rest_order": 2, "closure": "auto"}
DISCRETIZATION = {"degree": 3, "coefficients": 9, "integration_points": 61, "constraint_points": 13,
                  "dense_factor": 10, "convex_hull_limits": True}
REFINEMENT = {"enabled": True, "tolerance": 0.01, "max_rounds": 3, "warm_start": True}
FRICTION = {"enabled": True, "c_r": 100.0}

CRITERION = {"weight": 1.0}
CONSTRAINT = {"enabled": True}
_SCALED = {**CONSTRAINT, "scale": 1.0}
TERMS = {
    "energy": {**CRITERION, "power": "signed", "positive_smoothing": 1.0},
    "time": dict(CRITERION),
    "body_speed": {**CRITERION, "at": 0.5},
    "regularization": dict(CRITERION),
    "posture_deviation": dict(CRITERION),
    "joint_limits": {**CONSTRAINT, "margin": 0.0},
    "speed_limits": dict(_SCALED),
    "voltage_limits": dict(_SCALED),
    "torque_limits": dict(_SCALED),
    "contact_stability": {**CONSTRAINT, "fz_min": 1.0, "sole_scale": 1.0},
    "body_position": {**CONSTRAINT, "axes": "xyz"},
    "half_plane": {**CONSTRAINT, "relative_to": "world", "grid_factor": GRID_FACTOR},
    "body_velocity": {**CONSTRAINT, "at": 0.5},
    "body_orientation": {**CONSTRAINT, "orientation": "initial"},
    "com_over_support": dict(CONSTRAINT),
    "self_collision": {**CONSTRAINT, **SELF_COLLISION},
    "ground_clearance": {**CONSTRAINT, "margin": 0.005, "ramp": 0.2, "grid_factor": GRID_FACTOR},
    "rest_contacts": {**CONSTRAINT, "tangential_ratio": 0.1, "cop_margin": 0.2},
}


def option(section: Mapping | None, table: Mapping, key: str):
    """section[key], or the table's default where a partial mapping leaves it out."""
    return (section or {}).get(key, table[key])


def term_option(spec: Mapping, key: str):
    """A study term's field, or its type's default (TERMS)."""
    return spec.get(key, TERMS[spec["type"]][key])
