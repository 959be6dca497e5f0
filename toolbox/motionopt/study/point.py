"""A point's resolved config read once into the schema: what `pipeline.run_point` and the commands
that rerun a stage from a point folder (`motionopt post`, `export`, `simulate`, `dashboard`) hand
the stages, section by section (`Solver`, `Post`, `Exports`, `Simulate`, ...).

Why here: the runner ships and hashes the plain resolved dict (point hashes stay what they are);
each consumer validates it the same way, so a stage reads attributes whose defaults live in the
schema alone, and a config.yaml edited by hand is refused in one line, not deep inside a stage.
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import UserError
from .schema import StudyConfig


def point_config(data, *, source: str | None = None) -> StudyConfig:
    """The point's resolved config (a plain mapping, or already a `StudyConfig`) as a
    `StudyConfig`; a UserError naming the first field the schema refuses."""
    if isinstance(data, StudyConfig):
        return data
    if not isinstance(data, dict):
        raise UserError(f"got {type(data).__name__} (expected a point's resolved config: a mapping)",
                        source=source)
    return _validated(StudyConfig, data, source)


def saved_point_config(folder: Path) -> StudyConfig | None:
    """The config.yaml of a point folder as a `StudyConfig`, or None when the folder has none."""
    data = _saved(folder)
    return None if data is None else point_config(data, source=str(Path(folder) / "config.yaml"))


def saved_section(folder: Path, name: str):
    """One section of a folder's config.yaml (`simulate`, ...) as its schema model, or None when
    the folder has no config.yaml. For the stages that also read folders a study did not write
    whole (`motionopt simulate` on a run folder with a hand-written config.yaml)."""
    data = _saved(folder)
    if data is None:
        return None
    raw = data.get(name) if isinstance(data, dict) else None
    return _validated(StudyConfig.model_fields[name].annotation, raw if raw is not None else {},
                      str(Path(folder) / "config.yaml"), prefix=(name,))


def _validated(model, data, source, prefix: tuple = ()):
    """`model` validated from `data`; a UserError naming the first field it refuses."""
    from pydantic import ValidationError

    from ..core.errors import dotted_path
    from .diagnostics import problem_from_error

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        path, message = problem_from_error(exc.errors(include_url=False)[0], model, data)
        raise UserError(message, source=source, field=dotted_path((*prefix, *path)) or None) from None


def _saved(folder: Path):
    """The plain data of a folder's config.yaml (read as every YAML input is: size limits, unique
    keys, plain data), or None when it has none."""
    from ..core.yamlio import load_yaml

    path = Path(folder) / "config.yaml"
    if not path.is_file():
        return None
    return load_yaml(path, what="config").data or {}
