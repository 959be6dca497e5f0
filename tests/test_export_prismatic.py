"""Prismatic joints are exported in m, m/s, m/s2 and N: the reference records each joint's unit from
the model when it is made, and every export (CSV sidecar, OpenHRP sidecar, FMI 2 and 3 FMUs) uses it.

mini_biped's `forearm_slide` is prismatic in its URDF; the URDF itself, read with the standard
library's XML parser, is the independent reference for which joint is which.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from motionopt.dashboard.examples import swing_motion
from motionopt.export import export_reference
from motionopt.export.columns import resolve_joint_units
from motionopt.physics.numeric import reference_from_joint_motion
from motionopt.motion.reference import Reference

UNITS = {"q": "m", "qd": "m/s", "qdd": "m/s2", "tau": "N"}
REVOLUTE = {"q": "rad", "qd": "rad/s", "qdd": "rad/s2", "tau": "N.m"}


@pytest.fixture(scope="module")
def urdf_kinds(mini_biped):
    """joint name -> URDF joint type, from the file."""
    root = ET.parse(mini_biped.urdf).getroot()
    return {j.get("name"): j.get("type") for j in root.iter("joint")}


@pytest.fixture(scope="module")
def reference(mini_biped):
    t, q, qd, qdd = swing_motion(mini_biped, duration=1.0, samples=21)
    return reference_from_joint_motion(mini_biped, t, q, qd, qdd, support="left_foot")


def test_the_reference_records_each_joints_unit_from_the_model(mini_biped, reference, urdf_kinds, tmp_path):
    assert reference.meta["joint_units"] == {"forearm_slide": "m"}  # the prismatic ones; others rad
    resolved = resolve_joint_units(reference)
    assert set(resolved) == set(mini_biped.joint_names)
    for name in mini_biped.joint_names:
        assert resolved[name] == ("m" if urdf_kinds[name] == "prismatic" else "rad"), name
        assert mini_biped.joint_units[name] == resolved[name]
    assert Reference.load(reference.save(tmp_path / "r.npz")).meta["joint_units"] == {"forearm_slide": "m"}


def test_a_robot_without_prismatic_joints_records_none(talos):
    t = np.linspace(0.0, 0.1, 3)
    q = np.tile(talos.postures["half_sitting"][talos.q_index], (3, 1))
    ref = reference_from_joint_motion(talos, t, q, 0 * q, 0 * q, support=next(iter(talos.contacts)))
    assert ref.meta["joint_units"] == {}
    assert set(resolve_joint_units(ref).values()) == {"rad"}


def test_csv_and_openhrp_sidecars_label_the_prismatic_joint(reference, tmp_path):
    export_reference(reference, tmp_path, ["csv", "openhrp"])
    columns = {c["name"]: c["unit"] for c in json.loads((tmp_path / "reference.csv.json").read_text())["columns"]}
    for fld, unit in UNITS.items():
        assert columns[f"{fld}:forearm_slide"] == unit
        assert columns[f"{fld}:left_knee"] == REVOLUTE[fld]
    assert columns["tau_friction:forearm_slide"] == "N"
    openhrp = json.loads((tmp_path / "reference.openhrp.json").read_text())
    assert openhrp["joint_units"]["forearm_slide"] == "m"


@pytest.mark.parametrize("version", (2, 3))
def test_fmus_declare_m_and_n_and_play_the_slide(reference, version, tmp_path, monkeypatch):
    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path / "cache"))
    path = export_reference(reference, tmp_path, [f"fmu{version}"])[0]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    by_name = {v.name: v for v in md.modelVariables}
    for fld, unit in UNITS.items():
        assert by_name[f"{fld}.forearm_slide"].unit == unit
        assert by_name[f"{fld}.left_knee"].unit == REVOLUTE[fld]
    defined = {u.name for u in md.unitDefinitions}
    assert {"m", "m/s", "m/s2", "N"} <= defined
    names = [f"{fld}.forearm_slide" for fld in UNITS]
    result = fmpy.simulate_fmu(str(path), start_time=reference.t[0], stop_time=reference.t[-1],
                               output_interval=float(reference.t[1] - reference.t[0]), output=names)
    j = reference.joint_names.index("forearm_slide")
    for name, fld in zip(names, UNITS):
        assert np.max(np.abs(result[name] - getattr(reference, fld)[:, j])) < 1e-9, name
