"""The balance stabilizer of the simulation (motionopt.simulate.stabilizer): its law on constructed
measurements, its gains in robot.yaml, and what it does on a soft floor against the plain PD."""

from __future__ import annotations

import shutil

import numpy as np
import pinocchio as pin
import pytest

from motionopt.core.errors import UserError
from motionopt.simulate.controller import controller_gains
from motionopt.simulate.master import cosimulate
from motionopt.simulate.metrics import FallMonitor
from motionopt.simulate.options import PlantOptions
from motionopt.simulate.plant import MujocoPlant
from motionopt.simulate.sensing import Measurement
from motionopt.simulate.sources import TableSource
from motionopt.simulate.stabilizer import (DEFAULT_GAINS, Stabilizer, StabilizerGains, com_shift,
                                           gains_from, stabilizer_gains)

from sim_cases import balanced_stance, foot_lift


@pytest.fixture(scope="module")
def good(mini_biped):
    return foot_lift(mini_biped, stance=balanced_stance(mini_biped), duration=0.8)


def _measured(reference, k: int, com_error=(0.0, 0.0), rate_error=(0.0, 0.0)) -> Measurement:
    """A measurement at the reference's sample k with the CoM off by com_error [m] and its
    velocity off by rate_error [m/s] (horizontal)."""
    rate = np.gradient(reference.com, reference.t, axis=0)[k]
    return Measurement(t=float(reference.t[k]), base_pose=reference.base_pose[k],
                       base_twist=np.zeros(6),
                       com=reference.com[k] + np.array([*com_error, 0.0]),
                       com_velocity=rate + np.array([*rate_error, 0.0]))


def _com_after(robot, reference, k: int, q: np.ndarray) -> np.ndarray:
    """The CoM of joint posture q with the base placed so that the right sole stays where the
    reference has it at sample k (the support foot does not move)."""
    model, data = robot.model, robot.new_data()
    fid = robot.contacts["right_foot"].frame_id
    q_ref = robot.configuration(reference.q[k], reference.base_pose[k])
    pin.framesForwardKinematics(model, data, q_ref)
    foot = data.oMf[fid].copy()
    q_new = robot.configuration(q, reference.base_pose[k])
    pin.framesForwardKinematics(model, data, q_new)
    base = pin.XYZQUATToSE3(reference.base_pose[k])
    moved = foot * data.oMf[fid].inverse() * base
    return pin.centerOfMass(model, data, robot.configuration(q, pin.SE3ToXYZQUAT(moved)))


def test_com_error_moves_the_com_back_by_the_documented_amount(mini_biped, good):
    """A CoM 10 mm ahead of the reference gives support-leg offsets that put the CoM k_com * 10 mm
    back; a CoM velocity 0.1 m/s off sideways, d_com * 0.1 m/s back; the support foot stays and
    only the support leg's joints move."""
    pd, _ = controller_gains(mini_biped)
    stab = Stabilizer(pd, mini_biped, good)
    k = 0
    setpoint = TableSource(good).start(float(good.t[k]))
    still = _com_after(mini_biped, good, k, setpoint.q)
    for com_error, rate_error, expected in (
            ((0.01, 0.0), (0.0, 0.0), (-DEFAULT_GAINS.k_com * 0.01, 0.0)),
            ((0.0, 0.0), (0.0, 0.1), (0.0, -DEFAULT_GAINS.d_com * 0.1))):
        dq = stab.offsets(setpoint, _measured(good, k, com_error, rate_error))
        moved = [mini_biped.joint_names[j] for j in np.flatnonzero(dq)]
        assert moved and all(name.startswith("right_") for name in moved), moved
        shift = _com_after(mini_biped, good, k, setpoint.q + dq) - still
        # first-order inverse kinematics about the support sole, the legs bending: 10%
        assert np.allclose(shift[:2], expected, atol=0.1 * np.linalg.norm(expected)), (shift, expected)
    # the ankle pitch turns the body the other way for a CoM behind the reference
    j = mini_biped.joint_index("right_ankle_pitch")
    ahead = stab.offsets(setpoint, _measured(good, k, (0.01, 0.0)))[j]
    behind = stab.offsets(setpoint, _measured(good, k, (-0.01, 0.0)))[j]
    assert ahead != 0 and behind == pytest.approx(-ahead, rel=1e-9)


def test_zero_error_gives_the_plain_pd_command(mini_biped, good):
    pd, _ = controller_gains(mini_biped)
    stab = Stabilizer(pd, mini_biped, good)
    source = TableSource(good)
    for k in (0, len(good.t) // 3):
        setpoint = source.start(float(good.t[k]))
        plain = pd.command(setpoint, good.q[k], good.qd[k])
        command = stab.command(setpoint, good.q[k], good.qd[k], _measured(good, k))
        for name in ("tau", "q", "qd", "kp", "kd"):
            assert np.array_equal(getattr(command, name), getattr(plain, name)), name


def test_no_support_no_correction_and_the_shift_is_bounded(mini_biped, good):
    pd, _ = controller_gains(mini_biped)
    setpoint = TableSource(good).start(float(good.t[0]))
    far = _measured(good, 0, com_error=(0.5, 0.5))
    # a support needs 1000% of the weight here: none is loaded, the PD plays alone
    alone = Stabilizer(pd, mini_biped, good, StabilizerGains(support_force=10.0))
    assert not np.any(alone.offsets(setpoint, far))
    shift = com_shift(DEFAULT_GAINS, np.array([0.5, 0.5]), np.zeros(2))
    assert np.hypot(*shift) == pytest.approx(DEFAULT_GAINS.max_shift)
    assert np.all(shift < 0)


def test_gains_from_robot_yaml_and_one_line_errors(tmp_path):
    from motionopt.model import load_robot

    folder = tmp_path / "mini_biped"
    shutil.copytree(load_robot("mini_biped").source, folder)
    text = (folder / "robot.yaml").read_text()
    start = text.index("  stabilizer:")
    end = text.index("\n", start)
    (folder / "robot.yaml").write_text(text[:start] + "  stabilizer: {k_com: 3.0}" + text[end:])
    robot = load_robot(str(folder))
    gains = stabilizer_gains(robot)
    assert gains.k_com == 3.0 and gains.d_com == DEFAULT_GAINS.d_com
    controller_gains(robot)  # the stabilizer key is not a joint or an actuator type
    (folder / "robot.yaml").write_text(text[:start] + "  stabilizer: {k_cm: 3.0}" + text[end:])
    with pytest.raises(UserError, match=r"controller\.stabilizer\.k_cm.*unknown stabilizer gain 'k_cm'") as err:
        stabilizer_gains(load_robot(str(folder)))
    assert "\n" not in str(err.value)
    with pytest.raises(UserError, match="expected a number >= 0"):
        gains_from({"d_com": -1.0}, lambda sub, msg: UserError(msg, field=".".join(sub)))


def _soft_run(robot, reference, controller):
    """Motion + 0.5 s hold on the soft ground: (max base tilt [rad], RMS distance of the support
    sole's CoP to the reference's while it carries half the weight or more [m])."""
    init = {"q": reference.q[0], "qd": reference.qd[0], "base_pose": reference.base_pose[0],
            "base_twist": reference.base_twist[0]}
    trace = cosimulate(TableSource(reference), controller, MujocoPlant(robot, PlantOptions(ground="soft")),
                       initial=init, duration=reference.duration + 0.5, control_period=0.001, settle=0.2)
    t = trace.t
    tilt = FallMonitor(reference, 0.1, 0.5).deviations(t, trace.stack("base_pose"))[:, 1]
    w = np.array([s.wrenches["right_foot"] for s in trace.samples])
    T = np.array([s.sole_poses["right_foot"] for s in trace.samples])
    loaded = w[:, 2] > 0.5 * robot.total_mass * 9.81
    local = np.column_stack([-w[loaded, 4] / w[loaded, 2], w[loaded, 3] / w[loaded, 2]])
    cop = T[loaded, :2, 3] + np.einsum("kij,kj->ki", T[loaded, :2, :2], local)
    ref = np.column_stack([np.interp(t[loaded], reference.t, reference.cop["right_foot"][:, i])
                           for i in range(2)])
    return float(tilt.max()), float(np.sqrt(np.mean(np.sum((cop - ref) ** 2, axis=1))))


def test_on_soft_ground_the_stabilizer_keeps_the_stance(mini_biped, good):
    """mini_biped lifting its foot on the 40 ms ground: with the stabilizer the base tilts less
    and the support CoP stays nearer the reference's than with the joint PD alone."""
    pd, _ = controller_gains(mini_biped)
    plain_tilt, plain_cop = _soft_run(mini_biped, good, pd)
    tilt, cop = _soft_run(mini_biped, good, Stabilizer(pd, mini_biped, good))
    assert tilt < 0.5 * plain_tilt, (tilt, plain_tilt)
    assert cop < 0.5 * plain_cop, (cop, plain_cop)


def test_cli_switches_the_stabilizer_off(tmp_path, good):
    import json
    import subprocess
    import sys

    good.save(tmp_path / "ref.npz")
    runs = {}
    for flag in ("on", "off"):
        proc = subprocess.run([sys.executable, "-m", "motionopt", "simulate", str(tmp_path / "ref.npz"),
                               "--no-robustness", "--hold", "0.2", "--stabilizer", flag,
                               "--out", str(tmp_path / flag)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        runs[flag] = json.loads((tmp_path / flag / "simulate.json").read_text())
    assert runs["on"]["controller"]["kind"] == "joint PD + stabilizer"
    assert runs["off"]["controller"]["kind"] == "joint PD"
    assert runs["off"]["nominal"]["servo"]["offset_max"] == 0.0 < runs["on"]["nominal"]["servo"]["offset_max"]
