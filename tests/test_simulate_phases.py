"""Contact phases in the simulation (issue 21): which soles are down comes from the exported files
(the CSV's contact:<name> columns and its sidecar's contact_phases), the stabilizer's supports
follow the current phase, and a single-phase result has no schedule (the stage runs as it always
did). Built from a hand-made mini_biped reference written with the exporter; the showcase on the
plant is checked in test_contact_phases.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

from motionopt.core.errors import UserError
from motionopt.export.tables import write_csv
from motionopt.simulate.controller import controller_gains
from motionopt.simulate.phases import schedule_of
from motionopt.simulate.stabilizer import Stabilizer

from test_post_phases import _ramped_left, _reference


def _export(tmp_path, reference):
    folder = tmp_path / "export"
    folder.mkdir()
    write_csv(reference, folder / "motion.csv")
    return folder


def _columns(folder):
    """contact -> (t, state) read from the CSV text itself (not through the toolbox)."""
    lines = (folder / "motion.csv").read_text().splitlines()
    header = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return data[:, 0], {h.split(":", 1)[1]: data[:, i] for i, h in enumerate(header) if h.startswith("contact:")}


def test_the_schedule_is_the_exported_tables_contact_columns(mini_biped, tmp_path):
    folder = _export(tmp_path, _reference(mini_biped, _ramped_left()))
    schedule = schedule_of(None, folder)
    assert schedule.source == str(folder / "motion.csv.json")
    t, columns = _columns(folder)
    for c, state in columns.items():
        assert np.array_equal(schedule.down_mask(c, t), state == 1.0), c
    side = json.loads((folder / "motion.csv.json").read_text())["contact_phases"]
    assert [p["contacts"] for p in schedule.phases] == [p["contacts"] for p in side["phases"]]
    assert schedule.down(-0.3) == ["right_foot", "left_foot"]  # settling: the first phase's
    assert schedule.down(5.0) == ["right_foot", "left_foot"]   # holding: the last phase's


def test_an_edited_contact_column_is_refused(mini_biped, tmp_path):
    folder = _export(tmp_path, _reference(mini_biped, _ramped_left()))
    path = folder / "motion.csv"
    lines = path.read_text().splitlines()
    row = lines[51].split(",")  # t = 0.5 s: the left foot in the air
    row[lines[0].split(",").index("contact:left_foot")] = "1.0"
    lines[51] = ",".join(row)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match="disagrees with the sidecar"):
        schedule_of(None, folder)


def test_a_single_set_of_supports_has_no_schedule(mini_biped, tmp_path):
    ref = _reference(mini_biped, _ramped_left(), meta={})
    assert schedule_of(None, _export(tmp_path, ref)) is None
    assert schedule_of(ref, None) is None  # a reference alone, without phases


def test_the_stabilizer_holds_the_feet_the_phase_has_down(mini_biped, tmp_path):
    """With the schedule: both feet before lift-off (the left one's load ramping to zero is still a
    support), the right one alone in the swing, both after touch-down. Without it: the load rule,
    which drops the left foot before its lift-off."""
    ref = _reference(mini_biped, _ramped_left())
    schedule = schedule_of(None, _export(tmp_path, ref))
    pd, _ = controller_gains(mini_biped, {})
    phased = Stabilizer(pd, mini_biped, ref, schedule=schedule)
    loaded = Stabilizer(pd, mini_biped, ref)
    assert phased.supports(0.24) == ["right_foot", "left_foot"]
    assert loaded.supports(0.24) == ["right_foot"]  # 0.1 N < 5% of the weight
    for t in (0.3, 0.5, 0.7):
        assert phased.supports(t) == ["right_foot"]
    assert phased.supports(0.9) == ["right_foot", "left_foot"]


def test_the_command_prints_one_line_per_phase():
    from motionopt.simulate.commands import phase_lines

    phases = [{"name": "0: a+b", "stays_up": True, "tracking": {"max": 0.0074}, "air": {}},
              {"name": "1: a", "stays_up": True, "tracking": {"max": 0.0066},
               "air": {"b": {"clearance_min": -7e-5}}},
              {"name": "2: a+b", "stays_up": False, "tracking": None, "air": {},
               "touch_down": {"b": {"sole_speed": 0.0052, "delay": 0.016}}}]
    assert phase_lines(phases) == ["  phase 0: a+b: stays up, tracking max 0.0074",
                                   "  phase 1: a: stays up, tracking max 0.0066, b lowest corner -0.07 mm",
                                   "  phase 2: a+b: FALLS, b lands at 0.0052 m/s, loaded +16 ms"]
    assert phase_lines([]) == []  # a single-phase result prints what it always did
