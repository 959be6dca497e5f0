"""Stage entry points take the study schema's frozen sections (pydantic models), never mappings.

Why: a mapping invites `.get(key, default)`, a second copy of a default that can drift from the
schema's; a section's attributes carry the schema's defaults and rules. The stages sit below the
schema in the layers contract, so they cannot name its classes: a mapping is what they refuse.
"""

from collections.abc import Mapping


def section(value, name: str):
    """`value` itself when it is a schema section; TypeError for a mapping or None (a caller that
    skipped `study.point.point_config`)."""
    if value is None or isinstance(value, Mapping) or not hasattr(type(value), "model_fields"):
        raise TypeError(f"the {name} section must be the study schema's model (validate the point's "
                        f"config once: motionopt.study.point.point_config), got {type(value).__name__}")
    return value
