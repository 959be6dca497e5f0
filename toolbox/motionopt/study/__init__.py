"""Studies: YAML files that describe one motion problem or a sweep of them, and how they are run.

A study file is validated into an immutable `StudyConfig` (schema.py); `load_study` adds where every
value came from and the expanded sweep points. Running them is `motionopt.runs` (`run_study`).

This package module stays light: the public names below are imported on first use.
"""

from __future__ import annotations

import importlib

_PUBLIC = {
    "StudyConfig": "schema",
    "point_hash": "schema",
    "Study": "loader",
    "Point": "loader",
    "load_study": "loader",
    "check_robot_names": "checks",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _PUBLIC:
        module = importlib.import_module(f".{_PUBLIC[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
