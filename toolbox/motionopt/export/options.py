"""The export stage's option choices, light (no numpy): the study schema's `exports.formats` and
the `motionopt export` options take them from here, so a format added here is accepted there."""

FORMATS = ("csv", "openhrp", "fmu2", "fmu3")
DEFAULT_FORMATS = ("csv", "fmu2")
INTERPOLATIONS = ("linear", "hermite")
END_BEHAVIOURS = ("hold", "loop")
