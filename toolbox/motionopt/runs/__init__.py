"""The run machinery: `run_study` (skip finished points, submit each once its warm start is done), the
executor and the point process, the result store, the progress line, `motionopt run | validate | status
| compare`.

This package module stays light (the CLI imports `motionopt.runs.commands` at start-up): the public
names below are imported on first use.
"""

from __future__ import annotations

import importlib

_PUBLIC = {
    "run_study": "runner",
    "RunReport": "runner",
    "StudyStore": "store",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _PUBLIC:
        module = importlib.import_module(f".{_PUBLIC[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
