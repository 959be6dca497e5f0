"""The body targets a simulation compares the plant with: the study's instant constraints
(body_position, body_orientation, body_velocity) and the targets of its solved postures, with
their times. Kept apart from `run.py` so the stage stays one job."""

from __future__ import annotations


def targets_from_config(config: dict) -> list[dict]:
    """Body targets of a resolved study config, each with its instant `at` (fraction of the
    duration): motion constraints that hold at instants, and the targets of solved postures used
    as the initial / final posture. The pipeline stores them in reference.meta["targets"]."""
    raw = []
    for c in config.get("constraints") or []:
        if c.get("type") in ("body_position", "body_orientation", "body_velocity") \
                and c.get("enabled", True):
            at = c.get("at", 0.5)
            for a in (at if isinstance(at, list) else [at]):
                entry = {"name": c["name"], "type": c["type"], "frame": c["frame"], "at": float(a)}
                if c["type"] == "body_position":
                    entry["axes"] = c.get("axes", "xyz")
                if c["type"] == "body_velocity":
                    entry["direction"] = [float(x) for x in c["direction"]]
                raw.append(entry)
    motion = config.get("motion") or {}
    for key, at in (("initial_posture", 0.0), ("final_posture", 1.0)):
        name = motion.get(key)
        posture = (config.get("postures") or {}).get(name) if isinstance(name, str) else None
        for tgt in (posture or {}).get("targets") or []:
            raw.append({"name": f"posture:{name}", "type": "posture", "frame": tgt["frame"],
                        "at": at, "axes": tgt.get("axes", "xyz") if tgt.get("position") else "xyz"})
    return raw


def targets_of(config: dict | None, reference) -> list[dict]:
    """The targets (from the config, else reference.meta["targets"]) with their times [s]."""
    raw = targets_from_config(config) if config else reference.meta.get("targets") or []
    t0, T = float(reference.t[0]), reference.duration
    return [{**entry, "time": t0 + float(entry["at"]) * T} for entry in raw]
