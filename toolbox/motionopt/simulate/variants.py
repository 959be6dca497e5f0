"""The robustness set: named plant variants a study lists under `simulate.robustness`.

Each variant changes one thing of the nominal plant or loop (ground compliance, link masses,
control delay, friction model) and is played with the same reference and gains; simulate.json
lists the verdict of each. Light module; the names are in `simulate.choices` (the study schema
checks them there).
"""

from __future__ import annotations

from .choices import VARIANTS  # noqa: F401 - the names live with the stage's other choices


def describe(name: str) -> str:
    return VARIANTS[name][1]


def split(name: str) -> tuple[dict, float | None]:
    """(PlantOptions changes, loop delay or None) of a variant."""
    changes = dict(VARIANTS[name][0])
    delay = changes.pop("delay", None)
    return changes, delay
