"""Studies: YAML files that describe one motion problem or a sweep of them, and how they are run.

A study file is validated into an immutable `StudyConfig` (schema.py); `load_study` adds where every
value came from and the expanded sweep points; `run_study` solves the points in parallel (local
processes or a Dask cluster) into a result store with one folder per point.

This package module stays light (the CLI imports `motionopt.runs.commands` at start-up): the public
names below are imported on first use.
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
