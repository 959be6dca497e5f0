"""The named choices of the simulate stage: reference sources, plant options, robustness variants.

Light module (no numpy, no MuJoCo): the study schema and the `simulate` command take their choices
from here, the plant (`options.PlantOptions`) checks against the same names.
"""

SOURCES = ("auto", "fmu", "reference")

# Ground contact presets: MuJoCo solref (time constant [s], damping ratio) and solimp of the
# sole-ground pairs. The time constant is the contact's spring-damper settling time: smaller is
# stiffer (MuJoCo needs >= 2 plant steps; 2 steps chatters). mini_biped standing on one foot
# (262 N) sinks 0.03 mm (stiff), 0.36 mm (default), 3.1 mm (soft); Talos: docs/simulate.md.
GROUND_PRESETS = {
    "stiff": {"solref": (0.004, 1.0), "solimp": (0.95, 0.99, 0.001, 0.5, 2.0)},
    "default": {"solref": (0.01, 1.0), "solimp": (0.9, 0.95, 0.001, 0.5, 2.0)},
    "soft": {"solref": (0.04, 1.0), "solimp": (0.9, 0.95, 0.002, 0.5, 2.0)},
}
FRICTION_MODELS = ("eq4", "coulomb", "none")
COLLISION_MODES = ("soles", "meshes")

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
