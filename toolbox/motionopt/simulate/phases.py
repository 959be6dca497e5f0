"""Contact phases on the plant: which soles the exported motion has on the ground when, and the
simulation's figures phase by phase.

Where the phases come from: the exported files, never the optimizer. A run folder or an export
folder with a CSV table: its sidecar's `contact_phases` (phases, contacts, start and end,
lift-off and touch-down instants), checked row by row against the table's `contact:<name>`
columns by `export.tables.read_csv` (a table that disagrees is refused); a reference `.npz`
alone: its meta, read by the same `motion.contacts.phases_of`. A motion of one set of supports
has one phase: `schedule_of` returns None and the stage runs exactly as it does for a
single-phase motion.

What uses it: the stabilizer's supports at each instant are the contacts of the current phase
(`Schedule.down`; before the motion the first phase's, after it the last's), the support metrics
of a phased foot cover its stance only (`metrics.evaluate`), and `phase_metrics` gives per phase:
stays up, joint tracking, each foot on the ground (slip, lift, smallest normal force, CoP margin),
each foot in the air (its sole's lowest corner on the plant and in the reference, ground force
while the reference holds it clear), and at a touch-down the plant sole's speed and landing force.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import UserError
from ..motion.contacts import TOLERANCE, down_at

EPS = TOLERANCE  # s: an instant this close to a phase bound is on it, as in the exported table
LANDING_WINDOW = 0.05  # s after a touch-down in which its landing force is measured


@dataclass(frozen=True)
class Schedule:
    """phases: [{name, contacts, start, end}] on the reference's clock; switches: contact ->
    {lift_off, touch_down} [s]; source: the file the phases were read from."""

    phases: tuple
    switches: dict
    source: str

    @property
    def contacts(self) -> tuple:
        return tuple(dict.fromkeys(c for p in self.phases for c in p["contacts"]))

    def phase_at(self, t: float) -> dict:
        """The phase at t (the first one that holds t; held before the first and after the last)."""
        for p in self.phases:
            if t <= p["end"] + EPS:
                return p
        return self.phases[-1]

    def down(self, t: float) -> list[str]:
        """Contacts on the ground at t: a switch instant counts as on the ground for both phases."""
        if t <= self.phases[0]["start"] or t >= self.phases[-1]["end"]:
            return list(self.phase_at(t)["contacts"])
        down = down_at(self.phases, t)
        return [c for c in self.contacts if down[c]]

    def down_mask(self, contact: str, t: np.ndarray) -> np.ndarray:
        """(N,) bool: `contact` on the ground at each time of t."""
        return np.array([contact in self.down(float(x)) for x in t], dtype=bool)


def schedule_of(reference, export_dir: Path | None = None, label: str = "") -> Schedule | None:
    """The contact phases of a result (module docstring); None for a single set of supports."""
    from ..motion.contacts import phases_of

    csvs = sorted(Path(export_dir).glob("*.csv")) if export_dir and Path(export_dir).is_dir() else []
    side = csvs[0].with_name(csvs[0].name + ".json") if csvs else None
    if side is not None and side.is_file():
        try:
            given = json.loads(side.read_text(encoding="utf-8")).get("contact_phases")
        except (OSError, ValueError) as exc:
            raise UserError(f"unreadable sidecar ({exc})", source=str(side)) from None
        source = str(side)
    else:
        given, source = (phases_of(reference) if reference.meta.get("contact_phases") else None), label
    if not given or len(given.get("phases") or []) < 2:
        return None  # one set of supports (or an export older than contact phases): as always
    if side is not None and side.is_file():
        from ..export.tables import read_csv

        read_csv(csvs[0])  # refuses a table whose contact columns disagree with its sidecar
    return Schedule(phases=tuple(given["phases"]), switches=dict(given.get("switches") or {}),
                    source=source)


def describe(schedule: Schedule | None) -> dict | None:
    """simulate.json `contact_phases`: where the phases were read and what they are."""
    if schedule is None:
        return None
    return {"source": schedule.source, "phases": list(schedule.phases), "switches": schedule.switches}
