"""The simulation stage of a point run: what the plant needs, carried in the reference's meta
before it is saved (`with_plant`), and the simulation of the point folder (`simulate_stage`)."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import StorageError, UserError
from ..core.sections import section


def with_plant(ref, robot, study):
    """The reference with what a simulation plant needs in its meta (extra masses, body targets,
    the plant section that exports carry: simulate.params). `robot`: the problem's; `study`: the
    point's `StudyConfig` (its motion, friction and the targets of its terms)."""
    from .params import plant_section
    from .targets import targets_from_config

    section(study, "study")
    ref = ref.with_meta(extra_masses=[m.model_dump(mode="json") for m in study.motion.extra_masses],
                        targets=targets_from_config(study.resolved_dict()))
    c_r = study.friction.c_r
    return ref.with_meta(plant=plant_section(robot, ref, {**ref.meta, "c_r": c_r or ref.meta.get("c_r")}))


def simulate_stage(simulate, out_dir: Path, summary: dict, progress) -> None:
    """The simulation stage on the point folder with `simulate` (the schema's `Simulate`
    section); its verdict into the summary (a UserError becomes `simulate_error`)."""
    from ..core.phases import announce
    from .run import simulate_result
    from .summary import summary_of

    settings = simulate_settings(simulate)
    try:
        summary["simulate"] = summary_of(simulate_result(out_dir, settings, progress=progress))
    except StorageError:
        raise  # a full disk: the point stays unfinished
    except UserError as exc:
        summary["simulate_error"] = str(exc)
        announce(progress, "simulate", f"failed: {exc}")


def simulate_settings(simulate) -> dict:
    """The `Simulate` section as the settings mapping of `simulate.run` (which the command line
    fills from its options and programmatic callers give as plain data)."""
    settings = section(simulate, "simulate").model_dump(mode="json")
    del settings["enabled"]
    return settings
