"""The named choices of the simulate stage: reference sources and plant options.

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
