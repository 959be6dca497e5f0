"""The short forms of simulate.json: one robustness variant's line and the part that goes into
summary.json. Apart from `run.py` so the stage keeps one job; a contact sequence adds its
per-phase figures (`phase_metrics.phases_summary`) to both, a single-phase result gets the keys
it always had."""

from __future__ import annotations

from .phase_metrics import phases_summary


def variant_entry(name: str, m: dict) -> dict:
    """simulate.json's line of one robustness variant, from its metrics `m`."""
    from .variants import describe

    return {"name": name, "description": describe(name), "verdict": m["verdict"],
            "passed": m["passed"], "failures": m["failures"],
            "fall_time": (m["fall"] or {}).get("time"),
            "tracking_max": m["tracking"]["max"], "servo_max": m["servo"]["max"],
            "offset_max": m["servo"]["offset_max"],
            "saturation_fraction": m["saturation"]["fraction_any"],
            **({"phases": phases_summary(m["phases"])} if "phases" in m else {})}


def summary_of(report: dict) -> dict:
    """The part of simulate.json that goes into summary.json."""
    nominal = report["nominal"]
    return {"verdict": report["verdict"], "passed": report["passed"],
            "controller": report["controller"]["kind"], "failures": report["failures"][:5],
            "fall_time": (nominal["fall"] or {}).get("time"),
            "tracking_max": nominal["tracking"]["max"], "tracking_rms": nominal["tracking"]["rms"],
            "saturation_fraction": nominal["saturation"]["fraction_any"],
            "robustness": {r["name"]: r["verdict"] for r in report["robustness"]},
            **({"phases": phases_summary(nominal["phases"])} if "phases" in nominal else {})}
