"""How a path is shown to the user (relative to the working folder when inside it) and where reports
and dashboards go by default (reports/<study> in the working folder)."""

from __future__ import annotations

from pathlib import Path


def shown_path(path: Path, cwd: Path | None = None) -> str:
    """`path` relative to the working folder when it is inside it (what the user typed), else absolute."""
    path, cwd = Path(path).resolve(), (cwd or Path.cwd()).resolve()
    try:
        return str(path.relative_to(cwd))
    except ValueError:
        return str(path)


def reports_dir(study: str, cwd: Path | None = None) -> Path:
    """Where `motionopt report` / `dashboard` write by default: reports/<study> in the working
    folder, outside the result store (a report inside it would be taken for a point folder by
    `runs/<study>/*/`)."""
    return (cwd or Path.cwd()) / "reports" / study
