"""Exports of a motion `Reference`: controller tables (CSV, OpenHRP) and FMI co-simulation FMUs.

This module stays light (no numpy at import) because `motionopt.export.commands` lives below it and
the CLI imports that for `--help`. The work is in `tables`, `openhrp`, `resample` and `fmu`.
"""

from __future__ import annotations

import os
from pathlib import Path

from .options import DEFAULT_FORMATS, END_BEHAVIOURS, FORMATS, INTERPOLATIONS

__all__ = ["DEFAULT_FORMATS", "END_BEHAVIOURS", "FORMATS", "INTERPOLATIONS", "export_reference"]


def export_reference(reference, out_dir: str | os.PathLike, formats=DEFAULT_FORMATS, *,
                     name: str = "reference", rate: float | None = None,
                     interpolation: str = "hermite", end: str = "hold", time_offset: float = 0.0,
                     source_only: bool = False, include_wrenches: bool = True,
                     joint_units: dict[str, str] | None = None) -> list[Path]:
    """Write `reference` in each of `formats` into `out_dir`; return the files written.

    Parameters
    ----------
    reference : motionopt.motion.reference.Reference
        The sampled motion (never modified).
    out_dir : path
        Folder for the outputs (created if missing). Every file is written atomically.
    formats : iterable of str
        Any of "csv" (`<name>.csv` + `<name>.csv.json`), "openhrp" (`<name>.pos/.vel/.acc/
        .torque/.zmp/.waist/.wrenches` + `<name>.openhrp.json`), "fmu2" (`<name>_fmi2.fmu`),
        "fmu3" (`<name>_fmi3.fmu`).
    name : str
        Base name of the files.
    rate : float, optional
        Resample every signal on a uniform grid at this rate [Hz] before export (interpolated as
        `interpolation` says); None keeps the reference's own samples.
    interpolation, end, time_offset :
        FMU parameter defaults (start values): "linear" | "hermite", "hold" | "loop", offset [s].
        `interpolation` also selects how `rate` resamples.
    source_only : bool
        FMUs without a compiled binary (sources/ only); otherwise a C compiler is needed.
    include_wrenches : bool
        Give the FMUs one output per contact wrench component.
    joint_units : dict, optional
        joint name -> "rad" (revolute, default) or "m" (prismatic); overrides
        `reference.meta["joint_units"]`.
    """
    from ..core.errors import UserError

    wanted = list(dict.fromkeys(formats))
    unknown = [f for f in wanted if f not in FORMATS]
    if unknown or not wanted:
        raise UserError(f"unknown export format {', '.join(unknown) or '(none)'}; "
                        f"choose from {', '.join(FORMATS)}", field="formats")
    if interpolation not in INTERPOLATIONS:
        raise UserError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, not {interpolation!r}",
                        field="interpolation")
    if end not in END_BEHAVIOURS:
        raise UserError(f"end behaviour must be one of {', '.join(END_BEHAVIOURS)}, not {end!r}",
                        field="end")
    from .columns import check_name, resolve_joint_units

    check_name(name)
    if "/" in name or "\\" in name or name in (".", "..") or len(name) > 100:
        raise UserError(f"name {name!r} must be a plain file name (no '/', at most 100 characters): "
                        "it names the files written in the output folder", field="name")
    units = resolve_joint_units(reference, joint_units)
    if rate is not None:
        from .resample import resample

        reference = resample(reference, rate, interpolation=interpolation)
    out_dir = Path(out_dir)
    written: list[Path] = []
    for fmt in wanted:
        if fmt == "csv":
            from .tables import write_csv

            written += write_csv(reference, out_dir / f"{name}.csv", joint_units=units)
        elif fmt == "openhrp":
            from .openhrp import write_openhrp

            written += write_openhrp(reference, out_dir / name, joint_units=units)
        else:
            from .fmu.build import build_fmu

            version = 2 if fmt == "fmu2" else 3
            written.append(build_fmu(reference, out_dir / f"{name}_fmi{version}.fmu", version=version,
                                     interpolation=interpolation, end=end, time_offset=time_offset,
                                     source_only=source_only, include_wrenches=include_wrenches,
                                     joint_units=units))
    return written
