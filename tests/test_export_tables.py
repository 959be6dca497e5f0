"""CSV + JSON sidecar controller tables, resampling, and export_reference argument checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from motionopt.core.errors import UserError
from motionopt.export import export_reference
from motionopt.export.resample import resample
from motionopt.motion.reference import controller_times
from motionopt.export.tables import read_csv, sidecar_path, write_csv
from test_export_data import CONTACTS, JOINTS, make_reference


@pytest.fixture(params=[0.0, 0.3], ids=["uniform", "jittered"])
def reference(request):
    return make_reference(n=33, duration=1.6, t0=0.25, jitter=request.param)


def test_header_names_every_column_in_order(tmp_path):
    ref = make_reference(n=5)
    csv, _ = write_csv(ref, tmp_path / "ref.csv")
    header = csv.read_text().splitlines()[0].split(",")
    expected = (["t"] + [f"{k}:{j}" for k in ("q", "qd", "qdd", "tau", "tau_friction") for j in JOINTS]
                + [f"base:{s}" for s in ("x", "y", "z", "qx", "qy", "qz", "qw")]
                + [f"base_twist:{s}" for s in ("vx", "vy", "vz", "wx", "wy", "wz")]
                + [f"base_acc:{s}" for s in ("ax", "ay", "az", "dwx", "dwy", "dwz")]
                + [f"f:{c}:{s}" for c in CONTACTS for s in ("fx", "fy", "fz", "mx", "my", "mz")]
                + [f"cop:{c}:{s}" for c in CONTACTS for s in "xyz"]
                + [f"com:{s}" for s in "xyz"] + [f"zmp:{s}" for s in "xyz"]
                + [f"contact:{c}" for c in CONTACTS])  # contact states last (issue 21)
    assert header == expected
    rows = csv.read_text().splitlines()[1:]
    assert len(rows) == 5 and all(len(r.split(",")) == len(header) for r in rows)


def test_round_trip_is_exact(reference, tmp_path):
    csv, _ = write_csv(reference, tmp_path / "ref.csv")
    back = read_csv(csv)
    assert back.equals(reference, atol=0.0)  # shortest repr: bit-exact float64
    for name in ("t", "q", "base_pose", "zmp"):
        assert np.array_equal(getattr(back, name), getattr(reference, name))
    assert back.meta == reference.meta and back.robot == reference.robot
    assert list(back.wrenches) == list(reference.wrenches)


def test_sidecar_contents(tmp_path):
    ref = make_reference(n=21, duration=1.0, joints=("hip", "slider"),
                         meta={"study_hash": "f00d", "checks": {"torque": "ok"}, "check_speed": "ok", "c_r": 0.1,
                               "retime": {"factor": 1.2, "check": {"ok": True}}})
    csv, side = write_csv(ref, tmp_path / "ref.csv", joint_units={"slider": "m"})
    assert side == sidecar_path(csv) and side.name == "ref.csv.json"
    data = json.loads(side.read_text())
    assert data["format"] == "motionopt.table/1" and data["file"] == "ref.csv"
    assert data["robot"] == "testbot" and data["joint_names"] == ["hip", "slider"]
    units = {c["name"]: c["unit"] for c in data["columns"]}
    assert units["t"] == "s" and units["q:hip"] == "rad" and units["q:slider"] == "m"
    assert units["qd:slider"] == "m/s" and units["tau:hip"] == "N.m" and units["tau:slider"] == "N"
    assert units["f:left_sole:fz"] == "N" and units["f:left_sole:mx"] == "N.m" and units["base:qw"] == "1"
    assert [c["name"] for c in data["columns"]] == csv.read_text().splitlines()[0].split(",")
    assert data["rate_hz"] == pytest.approx(20.0)
    assert data["source"]["study_hash"] == "f00d"
    assert data["checks"] == {"checks": {"torque": "ok"}, "check_speed": "ok", "retime.check": {"ok": True}}
    assert data["meta"]["c_r"] == 0.1 and data["samples"] == 21


def test_non_uniform_grid_has_no_rate(tmp_path):
    _, side = write_csv(make_reference(jitter=0.3), tmp_path / "r.csv")
    assert json.loads(side.read_text())["rate_hz"] is None


def test_meta_joint_units_are_used(tmp_path):
    ref = make_reference(n=4, meta={"joint_units": {"torso_1_joint": "m"}})
    _, side = write_csv(ref, tmp_path / "r.csv")
    units = {c["name"]: c["unit"] for c in json.loads(side.read_text())["columns"]}
    assert units["q:torso_1_joint"] == "m" and units["q:leg_left_1_joint"] == "rad"


@pytest.mark.parametrize("bad", ["a,b", 'say "hi"', "tab\there", " padded", ""])
def test_names_that_break_a_csv_header_are_user_errors(tmp_path, bad):
    ref = make_reference(n=3, joints=("ok", bad) if bad else ("ok", ""))
    with pytest.raises(UserError, match="joint name"):
        write_csv(ref, tmp_path / "r.csv")
    assert not list(tmp_path.iterdir())


def test_malformed_csv_is_a_user_error_naming_file_and_line(tmp_path):
    csv, _ = write_csv(make_reference(n=4), tmp_path / "r.csv")
    lines = csv.read_text().splitlines()
    lines[2] = lines[2].replace(",", ",x", 1)
    csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match=r"r\.csv:3: not a number"):
        read_csv(csv)
    lines[2] = "1,2"
    csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match=r"r\.csv:3: 2 values"):
        read_csv(csv)
    with pytest.raises(UserError, match="not found"):
        read_csv(tmp_path / "missing.csv")


def test_csv_without_its_sidecar_still_reads(tmp_path):
    ref = make_reference(n=6)
    csv, side = write_csv(ref, tmp_path / "r.csv")
    side.unlink()
    back = read_csv(csv)
    assert back.robot == "" and back.meta == {}
    assert np.array_equal(back.q, ref.q) and back.joint_names == ref.joint_names


# ---- resampling -------------------------------------------------------------------------------
def test_controller_times():
    t, at = controller_times(0.5, 1.5, 10.0)
    assert np.allclose(t, 0.5 + np.arange(11) / 10) and np.array_equal(at[:-1], t[:-1]) and at[-1] == 1.5
    assert len(controller_times(0.0, 1.0, 3.0)[0]) == 4  # 0, 1/3, 2/3, 1
    t, at = controller_times(0.0, 1.05, 10.0)  # t1 off the grid is the last row, after 1.0
    assert len(t) == 12 and t[-2] == 1.0 and t[-1] == 1.05 and np.array_equal(at, t)


@pytest.mark.parametrize("kind", ["linear", "hermite"])
def test_resample_keeps_the_samples_it_lands_on(kind):
    ref = make_reference(n=41, duration=2.0)  # 20 Hz
    down = resample(ref, 10.0, interpolation=kind)
    assert np.allclose(down.t, ref.t[::2], atol=1e-12)
    assert np.allclose(down.q, ref.q[::2], atol=1e-12)
    assert np.allclose(down.wrenches["left_sole"], ref.wrenches["left_sole"][::2], atol=1e-9)
    assert down.meta["export_rate_hz"] == 10.0 and down.meta["resampled_from_samples"] == 41
    assert ref.meta.get("export_rate_hz") is None  # the input is not modified


def test_hermite_resampling_uses_the_derivatives():
    coarse = make_reference(n=21, duration=2.0)
    fine_truth = make_reference(n=401, duration=2.0)
    up_h = resample(coarse, 200.0, interpolation="hermite")
    up_l = resample(coarse, 200.0, interpolation="linear")
    err_h = np.max(np.abs(up_h.q - fine_truth.q))
    err_l = np.max(np.abs(up_l.q - fine_truth.q))
    assert err_h < 0.05 * err_l  # cubic with exact slopes vs linear, h = 0.1 s
    assert np.allclose(np.linalg.norm(up_h.base_pose[:, 3:], axis=1), 1.0)


@pytest.mark.parametrize("rate", [0.0, -5.0, float("nan"), "fast", 0.1])
def test_bad_rates_are_user_errors(rate):
    with pytest.raises(UserError, match="rate"):
        resample(make_reference(n=11, duration=1.0), rate)


def test_export_reference_rate_and_formats(tmp_path):
    ref = make_reference(n=41, duration=2.0, jitter=0.3)
    written = export_reference(ref, tmp_path, ["csv", "openhrp"], rate=50.0, name="kick")
    names = sorted(p.name for p in written)
    assert "kick.csv" in names and "kick.pos" in names and "kick.openhrp.json" in names
    back = read_csv(tmp_path / "kick.csv")
    assert np.allclose(np.diff(back.t), 0.02) and back.t[0] == ref.t[0]
    assert json.loads((tmp_path / "kick.csv.json").read_text())["rate_hz"] == 50.0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp file left


@pytest.mark.parametrize("kwargs, field", [
    ({"formats": ["xls"]}, "formats"), ({"formats": []}, "formats"), ({"interpolation": "spline"}, "interpolation"),
    ({"end": "bounce"}, "end"), ({"name": "a,b"}, "name"), ({"joint_units": {"nope": "m"}}, "joint_units"),
    ({"joint_units": {"torso_1_joint": "deg"}}, "joint_units"),
])
def test_export_reference_argument_errors(tmp_path, kwargs, field):
    with pytest.raises(UserError) as err:
        export_reference(make_reference(n=4), tmp_path, **kwargs)
    assert err.value.field == field and "\n" not in str(err.value)
