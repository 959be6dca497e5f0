"""OpenHRP SequencePlayer pattern files: layout as hrpsys loadPattern reads it, and round trips."""

from __future__ import annotations

import json

import numpy as np
import pytest

from motionopt.core.errors import UserError
from motionopt.export.openhrp import (matrix_to_quat, matrix_to_rpy, quat_to_matrix, read_openhrp,
                                      read_pattern_file, rpy_to_matrix, write_openhrp)
from test_export_data import CONTACTS, JOINTS, make_reference


@pytest.fixture(params=[0.0, 0.3], ids=["uniform", "jittered"])
def reference(request):
    return make_reference(n=29, duration=1.4, t0=0.005, jitter=request.param)


def load_pattern_like_hrpsys(path, dim):
    """Independent reader mimicking hrpsys interpolator::load: a whitespace stream of doubles read
    as records `time v_1..v_dim`; no header or comment support. Returns (times, values)."""
    tokens = path.read_text().split()
    values = np.array([float(x) for x in tokens])
    assert len(values) % (dim + 1) == 0, f"{path.name}: stream is not records of time + {dim}"
    rec = values.reshape(-1, dim + 1)
    return rec[:, 0], rec[:, 1:]


def test_files_and_layout(reference, tmp_path):
    written = write_openhrp(reference, tmp_path / "kick")
    assert sorted(p.name for p in written) == sorted(
        ["kick.pos", "kick.vel", "kick.acc", "kick.torque", "kick.zmp", "kick.waist", "kick.wrenches",
         "kick.contacts", "kick.openhrp.json"])
    n, nc = len(JOINTS), len(CONTACTS)
    dims = {"pos": n, "vel": n, "acc": n, "torque": n, "zmp": 3, "waist": 6, "wrenches": 6 * nc,
            "contacts": nc}
    for ext, dim in dims.items():
        path = tmp_path / f"kick.{ext}"
        lines = path.read_text().splitlines()
        assert len(lines) == len(reference.t)  # one line per sample
        assert all(len(line.split(" ")) == dim + 1 for line in lines)  # single spaces, time first
        t, values = load_pattern_like_hrpsys(path, dim)
        assert np.array_equal(t, reference.t)
    _, pos = load_pattern_like_hrpsys(tmp_path / "kick.pos", n)
    assert np.array_equal(pos, reference.q)
    _, tq = load_pattern_like_hrpsys(tmp_path / "kick.torque", n)
    assert np.array_equal(tq, reference.tau)
    _, wr = load_pattern_like_hrpsys(tmp_path / "kick.wrenches", 6 * nc)
    assert np.array_equal(wr[:, 6:12], reference.wrenches["right_sole"])  # sidecar contact order
    side = json.loads((tmp_path / "kick.openhrp.json").read_text())
    assert side["contacts"] == list(CONTACTS) and side["joint_names"] == list(JOINTS)
    assert side["format"] == "motionopt.openhrp/1" and side["source"]["study_hash"] == "abc123"


def test_waist_and_zmp_conventions(tmp_path):
    ref = make_reference(n=9)
    write_openhrp(ref, tmp_path / "m")
    _, waist = load_pattern_like_hrpsys(tmp_path / "m.waist", 6)
    _, zmp = load_pattern_like_hrpsys(tmp_path / "m.zmp", 3)
    assert np.array_equal(waist[:, :3], ref.base_pose[:, :3])
    # the synthetic base is Rz(yaw) Ry(pitch): roll 0, pitch and yaw as generated
    yaw, pitch = 0.3 * np.sin(1.1 * ref.t), 0.2 * np.sin(0.7 * ref.t)
    assert np.allclose(waist[:, 3], 0.0, atol=1e-12)
    assert np.allclose(waist[:, 4], pitch, atol=1e-12) and np.allclose(waist[:, 5], yaw, atol=1e-12)
    # ZMP in the waist frame: R^T (zmp - p), checked with an explicit per-sample matrix
    for k in range(len(ref.t)):
        cz, sz = np.cos(yaw[k]), np.sin(yaw[k])
        cy, sy = np.cos(pitch[k]), np.sin(pitch[k])
        rot = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        assert np.allclose(zmp[k], rot.T @ (ref.zmp[k] - ref.base_pose[k, :3]), atol=1e-12)


def test_round_trip(reference, tmp_path):
    write_openhrp(reference, tmp_path / "p")
    back = read_openhrp(tmp_path / "p")
    assert back.joint_names == reference.joint_names and back.robot == "testbot"
    assert np.array_equal(back.t, reference.t)
    for name in ("q", "qd", "qdd", "tau"):
        assert np.array_equal(getattr(back, name), getattr(reference, name))  # exact: repr digits
    for c in CONTACTS:
        assert np.array_equal(back.wrenches[c], reference.wrenches[c])
    pose = back.base_pose()
    assert np.array_equal(pose[:, :3], reference.base_pose[:, :3])
    assert np.max(np.abs(quat_to_matrix(pose[:, 3:]) - quat_to_matrix(reference.base_pose[:, 3:]))) < 1e-12
    assert np.max(np.abs(back.zmp_world() - reference.zmp)) < 1e-12
    assert back.meta == reference.meta


def test_without_wrenches_no_wrench_file(tmp_path):
    ref = make_reference(n=5, contacts=())
    names = [p.name for p in write_openhrp(ref, tmp_path / "w")]
    assert "w.wrenches" not in names
    assert read_openhrp(tmp_path / "w").wrenches == {}


def test_reading_without_sidecar_uses_given_names(tmp_path):
    ref = make_reference(n=5)
    write_openhrp(ref, tmp_path / "x")
    (tmp_path / "x.openhrp.json").unlink()
    back = read_openhrp(tmp_path / "x", joint_names=JOINTS, contacts=list(CONTACTS))
    assert back.joint_names == JOINTS and list(back.wrenches) == list(CONTACTS)
    generic = read_openhrp(tmp_path / "x")
    assert generic.joint_names == ("joint0", "joint1", "joint2") and list(generic.wrenches) == ["sensor0", "sensor1"]


def test_rotation_helpers_round_trip():
    rng = np.random.default_rng(3)
    quat = rng.normal(size=(200, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    rot = quat_to_matrix(quat)
    assert np.allclose(rot @ np.transpose(rot, (0, 2, 1)), np.eye(3), atol=1e-12)
    assert np.max(np.abs(rpy_to_matrix(matrix_to_rpy(rot)) - rot)) < 1e-12
    back = matrix_to_quat(rot)
    assert np.allclose(np.abs(np.sum(back * quat, axis=1)), 1.0, atol=1e-12)  # same rotation (q or -q)
    assert np.all(back[:, 3] >= 0)


def test_malformed_pattern_files_are_user_errors(tmp_path):
    write_openhrp(make_reference(n=5), tmp_path / "b")
    pos = tmp_path / "b.pos"
    lines = pos.read_text().splitlines()
    pos.write_text("\n".join(lines[:2] + [lines[2] + " 1.0"] + lines[3:]) + "\n")
    with pytest.raises(UserError, match=r"b\.pos:3: 5 values, expected 4"):
        read_openhrp(tmp_path / "b")
    pos.write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(UserError, match="times differ"):
        read_openhrp(tmp_path / "b")
    with pytest.raises(UserError, match="no pattern files"):
        read_openhrp(tmp_path / "nothing")
    (tmp_path / "c.zmp").write_text("0.0 a b c\n")
    with pytest.raises(UserError, match="not a number"):
        read_pattern_file(tmp_path / "c.zmp", 3)
