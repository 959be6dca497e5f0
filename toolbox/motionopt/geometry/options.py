"""The defaults of the `self_collision` term, read here (constraint.py, planes.py) and taken by the
study schema (study/terms.py, through problem/options.py), so both mean the same rows."""

from __future__ import annotations

from collections.abc import Mapping

SELF_COLLISION = {
    "margin": 0.005,      # m
    "activation": 0.03,   # m: pairs closer than margin + activation get rows
    "smoothing": 0.001,   # m: soft minimum over support vertices (linearized rows)
    "curvature": True,    # the rows' second derivatives in the Hessian
    "rows": "planes",     # separating planes as variables; or "linearized"
    "grid_factor": 1,     # planes: also hold on a fixed grid this many times finer
}


def collision_option(spec: Mapping, key: str):
    """The self_collision spec's field, or its default."""
    return spec.get(key, SELF_COLLISION[key])
