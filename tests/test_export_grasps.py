"""The wrench a carried object applies to a second holding hand is exported (issue 21, item 3):
`grasp:<hand>:fx..mz` columns after the contact states in the CSV, `<base>.grasps` beside the
OpenHRP files (the `.wrenches` file keeps one 6-wide record per contact), FMU outputs; each file
read back gives the reference's values exactly, a resampled table interpolates them like every
other column, and a name that is not 'grasp:<hand>' is refused in one line."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from motionopt.core.errors import UserError
from motionopt.export.fmu.description import describe
from motionopt.export.fmu.table import decode_table
from motionopt.export.openhrp import read_openhrp, write_openhrp
from motionopt.export.resample import resample
from motionopt.export.tables import read_csv, write_csv
from test_export_data import make_reference

HAND = "gripper_right_base_link"
GRASP = f"grasp:{HAND}"


def _holding(n=41):
    ref = make_reference(n=n)
    t = ref.t
    w = np.column_stack([30 + 10 * np.sin(t), -5 * np.cos(2 * t), 45 + 20 * t, 0.3 * t, -0.2 * np.sin(t),
                         0.1 * np.cos(3 * t)])
    return replace(ref, grasp={GRASP: w})


def test_csv_has_the_grasp_columns_last_and_reads_them_back(tmp_path):
    ref = _holding()
    csv, side = write_csv(ref, tmp_path / "lift.csv")
    header = csv.read_text().splitlines()[0].split(",")
    assert header[-6:] == [f"grasp:{HAND}:{c}" for c in ("fx", "fy", "fz", "mx", "my", "mz")]
    info = json.loads(side.read_text())
    assert info["grasps"] == [GRASP]
    units = {c["name"]: c["unit"] for c in info["columns"]}
    assert units[f"grasp:{HAND}:fz"] == "N" and units[f"grasp:{HAND}:mx"] == "N.m"
    back = read_csv(csv)
    assert back.equals(ref, atol=0.0) and np.array_equal(back.grasp[GRASP], ref.grasp[GRASP])


def test_csv_missing_a_grasp_component_is_refused(tmp_path):
    csv, _ = write_csv(_holding(), tmp_path / "lift.csv")
    lines = csv.read_text().splitlines()
    drop = lines[0].split(",").index(f"grasp:{HAND}:my")
    csv.write_text("\n".join(",".join(c for i, c in enumerate(line.split(",")) if i != drop)
                             for line in lines) + "\n")
    with pytest.raises(UserError, match=f"missing columns for {GRASP}"):
        read_csv(csv)


def test_openhrp_grasps_file_round_trips_and_keeps_the_wrench_width(tmp_path):
    ref = _holding()
    written = write_openhrp(ref, tmp_path / "lift")
    assert tmp_path / "lift.grasps" in written
    pattern = read_openhrp(tmp_path / "lift")
    assert np.array_equal(pattern.grasps[HAND], ref.grasp[GRASP])
    wrench_width = len((tmp_path / "lift.wrenches").read_text().splitlines()[0].split()) - 1
    assert wrench_width == 6 * len(ref.wrenches)
    side = json.loads((tmp_path / "lift.openhrp.json").read_text())
    assert side["grasps"] == [HAND] and side["files"]["grasps"] == "lift.grasps"


def test_resampled_table_interpolates_the_grasp_wrench():
    ref = _holding(n=21)
    fine = resample(ref, rate=40.0, interpolation="linear")
    for k in range(6):
        expect = np.interp(fine.t, ref.t, ref.grasp[GRASP][:, k])
        assert np.allclose(fine.grasp[GRASP][:, k], expect, atol=1e-12, rtol=0)


def test_fmu_outputs_carry_the_grasp_wrench():
    ref = _holding()
    desc = describe(ref, 2)
    names = [v.name for v in desc.outputs]
    assert [n for n in names if n.startswith("grasp.")] == [
        f"grasp.{HAND}.{c}" for c in ("fx", "fy", "fz", "mx", "my", "mz")]
    table = decode_table(desc.table)
    col = 1 + names.index(f"grasp.{HAND}.fz")  # the table's column 0 is time
    assert np.array_equal(table[:, col], ref.grasp[GRASP][:, 2])


def test_a_grasp_name_without_its_hand_is_refused(tmp_path):
    ref = replace(_holding(), grasp={"box": _holding().grasp[GRASP]})
    with pytest.raises(UserError, match="expected a name 'grasp:<hand>'"):
        write_csv(ref, tmp_path / "bad.csv")
    assert not (tmp_path / "bad.csv").exists()
