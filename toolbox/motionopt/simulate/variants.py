"""The robustness set: named plant variants a study lists under `simulate.robustness`.

Each variant changes one thing of the nominal plant or loop (ground compliance, link masses,
control delay, friction model) and is played with the same reference and gains; simulate.json
lists the verdict of each. Light module: the study schema checks names against VARIANTS.
"""

from __future__ import annotations

# name -> (what it changes: PlantOptions fields, or "delay" [s] of the loop; one-line meaning)
VARIANTS: dict[str, tuple[dict, str]] = {
    "ground_stiff": ({"ground": "stiff"}, "stiff ground (contact time constant 4 ms)"),
    "ground_soft": ({"ground": "soft"}, "soft ground (contact time constant 40 ms)"),
    "mass_plus_5": ({"mass_scale": 1.05}, "every link 5% heavier (mass and inertia)"),
    "mass_minus_5": ({"mass_scale": 0.95}, "every link 5% lighter (mass and inertia)"),
    "delay_1ms": ({"delay": 0.001}, "commands applied 1 ms late"),
    "delay_2ms": ({"delay": 0.002}, "commands applied 2 ms late"),
    "friction_coulomb": ({"friction": "coulomb"}, "MuJoCo's dry friction (sticking) and damping instead of eq. 4"),
    "friction_plus_50": ({"friction_scale": 1.5}, "joint friction 50% stronger (u_d and u_v)"),
    "friction_off": ({"friction": "none"}, "no joint friction in the plant"),
}


def describe(name: str) -> str:
    return VARIANTS[name][1]


def split(name: str) -> tuple[dict, float | None]:
    """(PlantOptions changes, loop delay or None) of a variant."""
    changes = dict(VARIANTS[name][0])
    delay = changes.pop("delay", None)
    return changes, delay
