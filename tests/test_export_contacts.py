"""Contact-state columns of the exported table (issue 21): `contact:<name>` in the CSV (1 on the
ground, 0 in the air), the phases and switch instants in the sidecar, `<base>.contacts` beside the
OpenHRP files; a single-phase reference gets the same columns, all 1. Built from a Reference
whose meta carries `contact_phases` as `physics.sampling` writes it (the showcase run is checked in
test_contact_phases.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from motionopt.core.errors import UserError
from motionopt.export.openhrp import read_openhrp, write_openhrp
from motionopt.export.tables import read_csv, write_csv
from motionopt.problem.phases import ContactPhases
from test_export_data import make_reference

T = 2.0
PHASES = ContactPhases(bounds=(0.0, 0.25, 0.75, 1.0), support="right_sole",
                       contacts=(("right_sole", "left_sole"), ("right_sole",), ("right_sole", "left_sole")))


def _phased(n=41):
    return make_reference(n=n, duration=T, meta={"contact_phases": PHASES.describe(T)})


def _table(path):
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    return header, np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def test_csv_states_follow_the_switch_instants(tmp_path):
    csv, side = write_csv(_phased(), tmp_path / "ref.csv")
    header, data = _table(csv)
    assert header[-2:] == ["contact:left_sole", "contact:right_sole"]
    t, left, right = data[:, 0], data[:, header.index("contact:left_sole")], data[:, -1]
    lift, land = 0.25 * T, 0.75 * T
    assert np.all(left[(t > lift) & (t < land)] == 0.0) and np.any(left == 0.0)
    assert np.all(left[(t <= lift) | (t >= land)] == 1.0)  # switch instants count as stance
    assert np.all(right == 1.0)
    info = json.loads(side.read_text())["contact_phases"]
    assert [p["contacts"] for p in info["phases"]] == [["right_sole", "left_sole"], ["right_sole"],
                                                       ["right_sole", "left_sole"]]
    assert [p["name"] for p in info["phases"]] == ["0: right_sole+left_sole", "1: right_sole",
                                                   "2: right_sole+left_sole"]
    assert info["switches"] == {"left_sole": {"lift_off": [lift], "touch_down": [land]}}
    assert info["columns"] == [{"name": "contact:left_sole", "unit": "1", "contact": "left_sole"},
                               {"name": "contact:right_sole", "unit": "1", "contact": "right_sole"}]
    units = {c["name"]: c["unit"] for c in json.loads(side.read_text())["columns"]}
    assert units["contact:left_sole"] == "1"


def test_csv_round_trip_checks_the_states(tmp_path):
    ref = _phased()
    csv, _ = write_csv(ref, tmp_path / "ref.csv")
    assert read_csv(csv).equals(ref, atol=0.0)
    text = csv.read_text().splitlines()
    row = text[21].split(",")  # t = 1.0 s, inside the swing: left state 0
    assert row[-2] == "0.0"
    row[-2] = "1.0"
    text[21] = ",".join(row)
    csv.write_text("\n".join(text) + "\n")
    with pytest.raises(UserError, match="disagrees with the sidecar's contact phases"):
        read_csv(csv)


def test_single_phase_has_all_ones(tmp_path):
    csv, side = write_csv(make_reference(n=9), tmp_path / "one.csv")
    header, data = _table(csv)
    cols = [i for i, h in enumerate(header) if h.startswith("contact:")]
    assert len(cols) == 2 and np.all(data[:, cols] == 1.0)
    info = json.loads(side.read_text())["contact_phases"]
    assert len(info["phases"]) == 1 and info["switches"] == {}
    assert info["phases"][0]["contacts"] == ["left_sole", "right_sole"]


def test_openhrp_contacts_file_round_trips(tmp_path):
    ref = _phased()
    written = write_openhrp(ref, tmp_path / "kick")
    assert (tmp_path / "kick.contacts") in written
    back = read_openhrp(tmp_path / "kick")
    left = back.contacts["left_sole"]
    inside = (back.t > 0.25 * T) & (back.t < 0.75 * T)
    assert np.all(left[inside] == 0.0) and np.all(left[~inside] == 1.0)
    assert np.all(back.contacts["right_sole"] == 1.0)
    side = json.loads((tmp_path / "kick.openhrp.json").read_text())
    assert side["contact_phases"]["switches"]["left_sole"]["lift_off"] == [0.25 * T]
    assert "contacts" in side["layout"] and side["files"]["contacts"] == "kick.contacts"


def test_phases_that_do_not_span_the_table_are_refused(tmp_path):
    ref = make_reference(n=41, duration=T, meta={"contact_phases": PHASES.describe(1.5 * T)})
    with pytest.raises(UserError, match="retimed or shifted"):
        write_csv(ref, tmp_path / "r.csv")
