"""The simulation stage of a point run: what the plant needs, carried in the reference's meta
before it is saved (`with_plant`), and the simulation of the point folder (`simulate_stage`)."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import StorageError, UserError


def with_plant(ref, robot, config: dict):
    """The reference with what a simulation plant needs in its meta (extra masses, body targets,
    the plant section that exports carry: simulate.params). `robot`: the problem's."""
    from .params import plant_section
    from .run import targets_from_config

    motion = config.get("motion") or {}
    ref = ref.with_meta(extra_masses=[dict(m) for m in motion.get("extra_masses") or []],
                        targets=targets_from_config(config))
    c_r = (config.get("friction") or {}).get("c_r")
    return ref.with_meta(plant=plant_section(robot, ref, {**ref.meta, "c_r": c_r or ref.meta.get("c_r")}))


def simulate_stage(sim_cfg: dict, out_dir: Path, summary: dict, progress) -> None:
    """The simulation stage on the point folder; its verdict into the summary (a UserError
    becomes `simulate_error`)."""
    from ..core.phases import announce
    from .run import simulate_result, summary_of

    try:
        summary["simulate"] = summary_of(simulate_result(out_dir, sim_cfg, progress=progress))
    except StorageError:
        raise  # a full disk: the point stays unfinished
    except UserError as exc:
        summary["simulate_error"] = str(exc)
        announce(progress, "simulate", f"failed: {exc}")
