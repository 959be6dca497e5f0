"""The simulation stage (motionopt.simulate): the MuJoCo plant against Pinocchio, the motor and
friction models against closed forms, the FMU-driven loop against the reference-driven one, and
verdicts of planted good and bad references (tests/sim_cases.py)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import zipfile

import numpy as np
import pinocchio as pin
import pytest

from motionopt.core.errors import UserError
from motionopt.physics.numeric import with_extra_masses
from motionopt.simulate.controller import JointCommand, controller_gains
from motionopt.simulate.master import cosimulate
from motionopt.simulate.motors import SATURATION_TORQUE, SATURATION_VOLTAGE
from motionopt.simulate.options import PlantOptions
from motionopt.simulate.payload import CarriedObject, ExtraMass
from motionopt.simulate.plant import MujocoPlant
from motionopt.simulate.sources import FmuSource, TableSource

from sim_cases import balanced_stance, foot_lift

FAST = {"hold": 0.3, "settle": 0.2}


@pytest.fixture(scope="module")
def stance(mini_biped):
    return balanced_stance(mini_biped)


@pytest.fixture(scope="module")
def good(mini_biped, stance):
    return foot_lift(mini_biped, stance=stance, duration=0.8)


def _random_states(robot, n, seed):
    rng = np.random.default_rng(seed)
    model = robot.model
    lo = np.maximum(model.lowerPositionLimit, -3.0)
    hi = np.minimum(model.upperPositionLimit, 3.0)
    for _ in range(n):
        q = pin.randomConfiguration(model, lo, hi)
        if robot.floating_base:
            q[:3] = rng.normal(size=3)
        yield q, rng.normal(size=model.nv)


def _pinocchio(model, q, v):
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return M, pin.nonLinearEffects(model, data, q, v), pin.centerOfMass(model, data, q)


def _close(a, b, rel=1e-9):
    return np.max(np.abs(a - b)) <= rel * max(1.0, np.max(np.abs(b)))


@pytest.mark.parametrize("name", ["mini_biped", "talos"])
def test_plant_dynamics_equal_pinocchio(request, name):
    """Same URDF inertias: total mass, CoM, mass matrix and bias forces at random postures and
    velocities (locked joints at their values: mini_biped's gripper at 0.1 rad)."""
    robot = request.getfixturevalue(name)
    plant = MujocoPlant(robot)
    assert abs(plant.total_mass() - robot.total_mass) <= 1e-9 * robot.total_mass
    for q, v in _random_states(robot, 4, seed=7):
        M, b, d = plant.dynamics(q, v)
        M_ref, b_ref, com = _pinocchio(robot.model, q, v)
        assert _close(M, M_ref) and _close(b, b_ref)
        assert np.max(np.abs(d.subtree_com[1] - com)) < 1e-9


def test_plant_with_extra_masses_and_object_equals_pinocchio(mini_biped):
    """Extra point masses and a rigid object in the hand: the plant's tree dynamics equal
    Pinocchio's model with the same inertias added (numeric.with_extra_masses, pin.Inertia)."""
    masses = (ExtraMass("hand", 1.5, (0.02, 0.0, -0.03)), ExtraMass("torso", 2.0, (0.0, 0.05, 0.1)))
    a, b, c = 0.1, 0.2, 0.15  # a box of 3 kg, turned: a full (non-diagonal) inertia
    R = pin.rpy.rpyToMatrix(0.4, 0.1, -0.7)
    inertia = R @ np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * 3.0 / 12 @ R.T
    H = np.eye(4)
    H[:3, :3] = pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)
    H[:3, 3] = [0.05, 0.01, -0.08]
    obj = CarriedObject(mass=3.0, inertia=inertia, hands=("hand",), placements={"hand": H}, size=(0.1, 0.2, 0.1))
    plant = MujocoPlant(mini_biped, extra_masses=masses, carried=obj)
    twin = with_extra_masses(mini_biped, [(m.frame, m.mass, np.array(m.offset)) for m in masses])
    model = twin.model.copy()
    frame = model.frames[mini_biped.frame_id("hand")]
    placement = frame.placement * pin.SE3(H[:3, :3], H[:3, 3])
    model.inertias[frame.parentJoint] += placement.act(pin.Inertia(3.0, np.zeros(3), inertia))
    assert abs(plant.total_mass() - (mini_biped.total_mass + 6.5)) < 1e-9
    for q, v in _random_states(mini_biped, 3, seed=11):
        M, b, d = plant.dynamics(q, v)
        M_ref, b_ref, com = _pinocchio(model, q, v)
        assert _close(M, M_ref) and _close(b, b_ref)
        assert np.max(np.abs(d.subtree_com[1] - com)) < 1e-9


def test_two_hand_object_is_welded_where_the_hands_hold_it(talos):
    """An object held by both grippers: rigid in the first, welded to the second at the
    placement the reference gives; at a posture where both placements agree the weld is
    satisfied (constraint residual ~ 0)."""
    import mujoco

    q = talos.postures["half_sitting"]
    data = talos.new_data()
    pin.framesForwardKinematics(talos.model, data, q)
    hands = ("gripper_left_base_link", "gripper_right_base_link")
    mid = 0.5 * (data.oMf[talos.frame_id(hands[0])].translation + data.oMf[talos.frame_id(hands[1])].translation)
    world_object = pin.SE3(np.eye(3), mid)
    placements = {h: (data.oMf[talos.frame_id(h)].inverse() * world_object).homogeneous for h in hands}
    obj = CarriedObject(mass=8.0, inertia=np.diag([0.05, 0.05, 0.05]), hands=hands, placements=placements)
    plant = MujocoPlant(talos, carried=obj)
    plant.reset(q[talos.q_index], np.zeros(talos.n_joints), q[:7], np.zeros(6))
    d = plant.data
    rows = d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert rows.sum() == 6
    assert np.max(np.abs(d.efc_pos[:d.nefc][rows])) < 1e-9
    assert abs(plant.total_mass() - (talos.total_mass + 8.0)) < 1e-9


def test_soles_sit_on_the_contact_rectangles(mini_biped, good):
    """Each sole box's bottom face is the robot.yaml rectangle at the contact frame (Pinocchio)."""
    plant = MujocoPlant(mini_biped)
    plant.reset(good.q[0], good.qd[0], good.base_pose[0], good.base_twist[0])
    data = mini_biped.new_data()
    pin.framesForwardKinematics(mini_biped.model, data, mini_biped.configuration(good.q[0], good.base_pose[0]))
    for c, contact in mini_biped.contacts.items():
        gid = plant._sole_ids[c]
        R, centre = plant.data.geom_xmat[gid].reshape(3, 3), plant.data.geom_xpos[gid]
        half = plant.model.geom_size[gid]
        s = contact.sole
        oMf = data.oMf[contact.frame_id]
        for x, y in ((-s.x_neg, -s.y_neg), (s.x_pos, s.y_pos)):
            corner = centre + R @ np.array([np.sign(x) * half[0], np.sign(y) * half[1], -half[2]])
            assert np.max(np.abs(corner - oMf.act(np.array([x, y, -s.z_surf])))) < 1e-12


def test_standing_still_the_soles_carry_the_weight(mini_biped, good):
    """Standing still on the right foot with the reference's first torques: the plant's sole
    wrench balances gravity (Newton, to 0.5%) and its CoP is under the centre of mass (static
    moments, to 1 mm): the contact wrench extraction, forces and moments, against physics."""
    from motionopt.simulate.record import simulated_reference

    still = dataclasses.replace(good, q=np.repeat(good.q[:1], len(good.t), 0), qd=np.zeros_like(good.qd),
                                tau=np.repeat(good.tau[:1], len(good.t), 0))
    ctrl, _ = controller_gains(mini_biped)
    trace = cosimulate(TableSource(still), ctrl, MujocoPlant(mini_biped),
                       initial={"q": good.q[0], "qd": good.qd[0], "base_pose": good.base_pose[0],
                                "base_twist": good.base_twist[0]}, duration=1.0, control_period=0.001)
    sim = simulated_reference(trace, mini_biped)
    last = slice(-300, None)
    weight = mini_biped.total_mass * 9.81
    assert abs(sim.wrenches["right_foot"][last, 2].mean() - weight) < 5e-3 * weight
    assert np.all(sim.wrenches["left_foot"][last, 2] == 0.0)  # resting on the floor unloaded
    cop, com = sim.cop["right_foot"][last, :2].mean(axis=0), sim.com[last, :2].mean(axis=0)
    assert np.max(np.abs(cop - com)) < 1e-3
    assert np.max(np.abs(sim.zmp[last, :2].mean(axis=0) - cop)) < 1e-6  # one sole: ZMP = CoP


def test_wrenches_agree_with_mujoco_contact_force(mini_biped, good):
    """The vectorised contact extraction equals MuJoCo's own mj_contactForce, contact by contact."""
    import mujoco

    plant = MujocoPlant(mini_biped)
    plant.reset(good.q[0], good.qd[0], good.base_pose[0] - np.array([0, 0, 0.002, 0, 0, 0, 0]), good.base_twist[0])
    cmd = JointCommand(good.tau[0], good.q[0], good.qd[0], np.zeros(mini_biped.n_joints), np.zeros(mini_biped.n_joints))
    sample = plant.step(cmd)
    m, d = plant.model, plant.data
    total = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f6)
        total += d.contact[i].frame.reshape(3, 3).T @ f6[:3]
    geom_robot, _, f_world, _ = sample._contacts
    assert len(geom_robot) == d.ncon > 0
    assert np.max(np.abs(f_world.sum(axis=0) - total)) < 1e-9 * max(1.0, np.abs(total).max())
    assert total[2] > 0


def test_saturation_on_the_torque_box_and_the_voltage_line(rotor):
    plant = MujocoPlant(rotor)
    u_max, k = plant.motors.u_max[0], plant.motors.k_voltage[0]
    qd = np.array([0.5 * rotor.actuators.qd_max[0]])
    u, code = plant.motors.saturate(np.array([2 * u_max]), qd)          # driving: voltage line
    assert u[0] == pytest.approx(u_max - k * qd[0]) and code[0] == SATURATION_VOLTAGE
    u, code = plant.motors.saturate(np.array([-2 * u_max]), qd)         # braking: torque box
    assert u[0] == pytest.approx(-u_max) and code[0] == SATURATION_TORQUE
    u, code = plant.motors.saturate(np.array([0.3 * u_max]), qd)
    assert u[0] == pytest.approx(0.3 * u_max) and code[0] == 0
    off = MujocoPlant(rotor, PlantOptions(torque_limits=False, voltage_limits=False))
    assert off.motors.saturate(np.array([5 * u_max]), qd)[0][0] == pytest.approx(5 * u_max)


def _spin(rotor, options, torque, seconds=3.0):
    """The rotor (pure inertia, limits off) under a constant motor command; its last sample."""
    plant = MujocoPlant(rotor, dataclasses.replace(options, joint_limits=False))
    plant.reset(np.zeros(1), np.zeros(1))
    z = np.zeros(1)
    cmd = JointCommand(np.array([torque]), z, z, z, z)
    for _ in range(int(seconds / plant.dt)):
        sample = plant.step(cmd)
    return sample


def test_friction_eq4_terminal_speed_is_the_closed_form(rotor):
    """A constant torque u on a pure inertia with eq. 4 friction ends at the speed where friction
    balances it: u = 2 u_d / pi atan(c_r qd) + u_v qd (root by brentq)."""
    from scipy.optimize import brentq

    act = dataclasses.replace(rotor.actuators, u_d=np.array([2.0]), u_v=np.array([0.5]))
    robot = dataclasses.replace(rotor, actuators=act)
    u = 10.0
    f = lambda w: 2 * 2.0 / np.pi * np.arctan(100.0 * w) + 0.5 * w - u  # noqa: E731
    expected = brentq(f, 0.0, 100.0)
    sample = _spin(robot, PlantOptions(voltage_limits=False), u)
    assert sample.qd[0] == pytest.approx(expected, rel=1e-6)
    assert sample.friction[0] == pytest.approx(u, rel=1e-6)
    dry = _spin(robot, PlantOptions(voltage_limits=False, friction="coulomb"), u)
    assert dry.qd[0] == pytest.approx((u - 2.0) / 0.5, rel=1e-3)   # exact Coulomb: u = u_d + u_v qd


def test_voltage_line_limits_the_no_load_speed(rotor):
    """Without friction, a saturating command settles on the voltage line at qd_max (no-load
    speed: u_max - u_max / qd_max qd = 0)."""
    sample = _spin(rotor, PlantOptions(friction="none"), 10 * rotor.actuators.u_max[0], seconds=1.0)
    assert sample.qd[0] == pytest.approx(rotor.actuators.qd_max[0], rel=1e-6)
    assert sample.saturation[0] == SATURATION_VOLTAGE


@pytest.mark.parametrize("stabilized", [False, True], ids=["joint_pd", "stabilizer"])
def test_fmu_and_reference_driven_loops_agree(tmp_path, mini_biped, good, stabilized):
    """The same loop driven by the exported FMI 2 and FMI 3 FMUs (fmpy) and by the reference
    itself: setpoints and plant states agree to 1e-9, with the joint PD alone and with the
    stabilizer (which reads the plant's measurements)."""
    from motionopt.export import export_reference
    from motionopt.simulate.stabilizer import Stabilizer

    fmus = export_reference(good, tmp_path, ["fmu2", "fmu3"], name="lift")
    ctrl, _ = controller_gains(mini_biped)
    if stabilized:
        ctrl = Stabilizer(ctrl, mini_biped, good)
    init = {"q": good.q[0], "qd": good.qd[0], "base_pose": good.base_pose[0], "base_twist": good.base_twist[0]}

    def run(source):
        return cosimulate(source, ctrl, MujocoPlant(mini_biped), initial=init, duration=good.duration,
                          control_period=0.002, settle=0.1)

    table = run(TableSource(good))
    for fmu in fmus:
        other = run(FmuSource(fmu, mini_biped.joint_names))
        assert len(other.samples) == len(table.samples)
        for name in ("q", "qd", "tau"):
            assert np.max(np.abs(other.reference(name) - table.reference(name))) < 1e-9
        for name in ("q", "qd", "base_pose", "u"):
            assert np.max(np.abs(other.stack(name) - table.stack(name))) < 1e-9


def _verdict(tmp_path, reference, name, **settings):
    from motionopt.simulate.run import simulate_result

    path = tmp_path / f"{name}.npz"
    reference.save(path)
    return simulate_result(path, {**FAST, **settings}, out_dir=tmp_path / name,
                           progress=open(tmp_path / f"{name}.log", "w"))


def test_good_reference_passes_and_is_saved(tmp_path, mini_biped, good):
    from motionopt.motion.reference import Reference

    report = _verdict(tmp_path, good, "good")
    assert report["verdict"] == "stays up" and report["passed"], report["failures"]
    assert report["nominal"]["tracking"]["max"] < 0.01
    sim = Reference.load(tmp_path / "good" / "simulated.npz")
    assert sim.meta["source"] == "simulation" and sim.joint_names == good.joint_names
    assert sim.t[0] == pytest.approx(-FAST["settle"]) and sim.t[-1] == pytest.approx(good.t[-1] + FAST["hold"])
    weight = mini_biped.total_mass * 9.81
    late = sim.t > good.t[-1] + 0.1
    assert np.all(np.abs(sim.wrenches["right_foot"][late, 2] - weight) < 0.05 * weight)
    saved = json.loads((tmp_path / "good" / "simulate.json").read_text())
    assert saved["verdict"] == "stays up" and saved["source"]["kind"] == "reference"


ON_OFF = pytest.mark.parametrize("stabilizer", [True, False], ids=["stabilizer", "joint_pd"])


@ON_OFF
def test_swing_foot_through_the_floor_fails(tmp_path, mini_biped, stance, stabilizer):
    bad = foot_lift(mini_biped, stance=stance, duration=0.8, through_floor=True)
    report = _verdict(tmp_path, bad, "floor", stabilizer=stabilizer)
    assert not report["passed"]
    assert "left_foot" in report["nominal"]["unplanned_contacts"]
    assert any("through the floor" in f for f in report["failures"])


@ON_OFF
def test_halved_feed_forward_falls(tmp_path, good, stabilizer):
    """The stabilizer moves the CoM horizontally; it does not hold up legs whose feed-forward is
    half what they need."""
    half = dataclasses.replace(good, tau=0.5 * good.tau)
    report = _verdict(tmp_path, half, "half", hold=1.5, stabilizer=stabilizer)
    assert report["verdict"] == "falls" and not report["passed"]


def test_simulate_json_names_the_controller(tmp_path, good):
    on = _verdict(tmp_path, good, "on")
    assert on["controller"]["kind"] == "joint PD + stabilizer"
    assert on["controller"]["stabilizer"]["enabled"] and on["controller"]["stabilizer"]["gains"]["k_com"] > 0
    assert 0 < on["controller"]["stabilizer"]["offset_max"] < 0.05
    off = _verdict(tmp_path, good, "off", stabilizer=False)
    assert off["controller"]["kind"] == "joint PD" and off["controller"]["stabilizer"] == {"enabled": False}
    assert off["nominal"]["servo"]["offset_max"] == 0.0
    assert off["nominal"]["servo"]["max"] == pytest.approx(off["nominal"]["tracking"]["max"], abs=1e-12)
    servo, tracking = on["nominal"]["servo"], on["nominal"]["tracking"]
    # q_ref - q = (q_cmd - q) + (q_ref - q_cmd): the tracking error is at most servo + offset
    assert tracking["max"] <= servo["max"] + servo["offset_max"] + 1e-12


def test_robustness_variants_are_listed(tmp_path, good):
    report = _verdict(tmp_path, good, "variants", robustness=["ground_soft", "delay_2ms", "mass_plus_5"])
    assert [r["name"] for r in report["robustness"]] == ["ground_soft", "delay_2ms", "mass_plus_5"]
    assert all(r["verdict"] == "stays up" for r in report["robustness"])
    with pytest.raises(UserError, match="unknown robustness variant 'ground_wet'"):
        _verdict(tmp_path, good, "bad_variant", robustness=["ground_wet"])


def test_export_folder_alone_gives_the_same_verdict(tmp_path, mini_biped, good):
    """The CSV sidecar and the FMU carry the plant section; simulating the export folder (FMU
    source) gives the run's result."""
    from motionopt.export import export_reference
    from motionopt.simulate.params import plant_section
    from motionopt.simulate.run import simulate_result

    ref = good.with_meta(plant=plant_section(mini_biped, good))
    export_reference(ref, tmp_path / "export", ["csv", "fmu2"], name="lift")
    side = json.loads((tmp_path / "export" / "lift.csv.json").read_text())
    assert side["plant"]["robot"] == "mini_biped" and side["plant"]["contacts"]["right_foot"]["mu"] == 0.8
    with zipfile.ZipFile(tmp_path / "export" / "lift_fmi2.fmu") as zf:
        assert json.loads(zf.read("resources/plant.json"))["actuators"]["u_max"][0] == mini_biped.actuators.u_max[0]
    from_export = simulate_result(tmp_path / "export", FAST, progress=open(tmp_path / "a.log", "w"))
    assert from_export["source"]["kind"] == "fmu"
    ref.save(tmp_path / "ref.npz")
    direct = simulate_result(tmp_path / "ref.npz", FAST, out_dir=tmp_path / "direct", progress=open(tmp_path / "b.log", "w"))
    assert from_export["verdict"] == direct["verdict"] == "stays up"
    assert from_export["nominal"]["tracking"]["max"] == pytest.approx(direct["nominal"]["tracking"]["max"], abs=1e-9)


def test_controller_gains_from_robot_yaml_and_study(mini_biped):
    ctrl, origin = controller_gains(mini_biped, {"left_knee": {"kp": 123.0}})
    j = mini_biped.joint_index("left_knee")
    assert ctrl.kp[j] == 123.0 and ctrl.kd[j] == 25.0 and origin["left_knee"] == "study:left_knee"
    assert origin["torso_tilt"] == "robot.yaml:torso"
    with pytest.raises(UserError, match="simulate.gains.lefty_knee"):
        controller_gains(mini_biped, {"lefty_knee": {"kp": 1.0}})
    with pytest.raises(UserError, match="unknown key 'kq'"):
        controller_gains(mini_biped, {"left_knee": {"kq": 1.0}})


def test_cli_one_line_errors(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "motionopt", "simulate", str(tmp_path / "nothing")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "no such run folder" in proc.stderr
    (tmp_path / "empty").mkdir()
    proc = subprocess.run([sys.executable, "-m", "motionopt", "simulate", str(tmp_path / "empty")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "neither a run folder" in proc.stderr


def _simulate_cli(result, *options):
    return subprocess.run([sys.executable, "-m", "motionopt", "simulate", str(result), *options],
                          capture_output=True, text=True, timeout=120)


def test_cli_overrides_are_checked_before_the_plant(tmp_path, good):
    """--plant-step and --control-rate get the study's clock rules (whole plant steps per control
    period, a period within the simulated span) before anything is built, naming the option; a
    setting from the run's config.yaml keeps its study name."""
    good.save(tmp_path / "ref.npz")
    for options, first in (
            (("--plant-step", "0.003"), "--plant-step: the control period 1 / --control-rate = 0.001 s is not a "
                                        "whole number of plant steps (--plant-step = 0.003 s)"),
            (("--control-rate", "1e-6"), "--control-rate: the control period 1 / --control-rate = 1e+06 s is "
                                         "longer than the")):
        proc = _simulate_cli(tmp_path / "ref.npz", *options, "--out", str(tmp_path / "out"))
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
        assert proc.stderr.startswith(f"motionopt simulate: error: {first}"), proc.stderr
    assert not (tmp_path / "out").exists()
    run = tmp_path / "run"
    run.mkdir()
    good.save(run / "reference.npz")
    (run / "config.yaml").write_text("robot: mini_biped\nsimulate: {enabled: true, plant_step: 0.001, "
                                     "control_rate: 500.0, settle: 0.5, hold: 1.0}\n")
    proc = _simulate_cli(run, "--plant-step", "0.003")
    assert proc.returncode == 2 and proc.stderr.startswith(
        "motionopt simulate: error: --plant-step: the control period 1 / simulate.control_rate = 0.002 s"), proc.stderr
    assert not (run / "simulate.json").exists()


def test_study_section_checks_variant_names(tmp_path):
    from motionopt.study.loader import load_study

    base = tmp_path / "s.yaml"
    base.write_text("name: s\nextends: %s\nsimulate:\n  enabled: true\n  robustness: [ground_sof]\n"
                    % (__import__("pathlib").Path(__file__).parents[1] / "studies" / "mini_kick.yaml"))
    with pytest.raises(UserError, match=r"s.yaml:5.*simulate.robustness\[0\].*did you mean 'ground_soft'"):
        load_study(base)


def test_run_simulates_after_the_exports(tmp_path):
    """A study with `simulate: {enabled: true}`: motionopt run plays the point on the plant after
    its exports and summary.json carries the verdict (the rotor: a fixed-base rest-to-rest turn)."""
    import yaml

    from optim_cases import rotor_config

    study = {**rotor_config(), "name": "rotor_sim",
             "simulate": {"enabled": True, "hold": 0.2, "settle": 0.1, "robustness": ["delay_1ms"]}}
    # free final time: a fixed-time study through `motionopt run` trips over duration_bounds: null
    # in problem.build (reported to the lead, issue 11's area)
    study["motion"] = {**study["motion"], "free_time": True, "duration_bounds": [0.4, 1.0]}
    path = tmp_path / "rotor_sim.yaml"
    path.write_text(yaml.safe_dump(study))
    proc = subprocess.run([sys.executable, "-m", "motionopt", "run", str(path), "--out", str(tmp_path / "runs")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    (point,) = [p for p in (tmp_path / "runs").iterdir() if (p / "summary.json").is_file()]
    summary = json.loads((point / "summary.json").read_text())
    assert summary["simulate"]["verdict"] == "stays up" and summary["simulate"]["passed"], summary
    assert summary["simulate"]["robustness"] == {"delay_1ms": "stays up"}
    assert summary["simulate"]["tracking_max"] < 0.01
    report = json.loads((point / "simulate.json").read_text())
    assert report["controller"]["gains"]["spin"]["from"] == "default"
    assert (point / "simulated.npz").is_file()


def test_simulated_cop_and_zmp_are_numerics(mini_biped, good):
    """simulated.npz's CoP and ZMP (vectorised) equal numeric.center_of_pressure and
    numeric.zero_moment_point applied sample by sample to the plant's wrenches and sole poses,
    including instants where both soles touch the ground."""
    from motionopt.physics.numeric import center_of_pressure, zero_moment_point
    from motionopt.simulate.record import simulated_reference

    ctrl, _ = controller_gains(mini_biped)
    trace = cosimulate(TableSource(good), ctrl, MujocoPlant(mini_biped),
                       initial={"q": good.q[0], "qd": good.qd[0], "base_pose": good.base_pose[0],
                                "base_twist": good.base_twist[0]},
                       duration=0.3, control_period=0.001, settle=0.1)
    sim = simulated_reference(trace, mini_biped)
    both = 0
    for k, sample in enumerate(trace.samples):
        world, heights = [], []
        for c, contact in mini_biped.contacts.items():
            T = sample.sole_poses[c]
            oMf = pin.SE3(T[:3, :3], T[:3, 3])
            w = sample.wrenches[c]
            expected = center_of_pressure(contact, oMf, w)
            assert np.allclose(sim.cop[c][k], expected, atol=1e-12, equal_nan=True)
            if w[2] > 1e-9:
                fw = oMf.act(pin.Force(w))
                world.append((fw.linear, fw.angular))
                heights.append(T[2, 3] - contact.sole.z_surf * T[2, 2])
        both += len(world) == 2
        expected = zero_moment_point(world, min(heights)) if world else np.full(3, np.nan)
        assert np.allclose(sim.zmp[k], expected, atol=1e-12, equal_nan=True)
    assert both > 0


def test_a_carried_object_from_the_reference_meta(tmp_path, mini_biped):
    """reference.meta["object"] (the lead's format: mass, inertia about its CoM, hands, hand
    placements, box size) goes into the plant section and the plant: a reference computed with the
    object in the hand (Pinocchio twin) stays up, and the plant carries the object's mass."""
    from motionopt.motion.reference import Reference
    from motionopt.simulate.params import plant_section
    from motionopt.simulate.run import simulate_result

    H = np.eye(4)
    H[:3, 3] = [0.0, 0.0, -0.06]
    inertia = np.diag([0.004, 0.004, 0.002])
    obj = {"mass": 1.0, "inertia": inertia.tolist(), "hands": ["hand"], "placements": {"hand": H.tolist()},
           "size": [0.08, 0.08, 0.08]}
    model = mini_biped.model.copy()
    frame = model.frames[mini_biped.frame_id("hand")]
    model.inertias[frame.parentJoint] += (frame.placement * pin.SE3(H[:3, :3], H[:3, 3])).act(
        pin.Inertia(1.0, np.zeros(3), inertia))
    twin = dataclasses.replace(mini_biped, model=model)
    ref = foot_lift(twin, stance=balanced_stance(twin), duration=0.8).with_meta(object=obj)
    ref = ref.with_meta(plant=plant_section(mini_biped, ref))
    assert ref.meta["plant"]["object"]["hands"] == ["hand"]
    ref.save(tmp_path / "carry.npz")
    report = simulate_result(tmp_path / "carry.npz", FAST, out_dir=tmp_path / "carry",
                             progress=open(tmp_path / "carry.log", "w"))
    assert report["plant"]["total_mass"] == pytest.approx(mini_biped.total_mass + 1.0)
    assert report["verdict"] == "stays up" and report["passed"], report["failures"]
    sim = Reference.load(tmp_path / "carry" / "simulated.npz")
    assert np.max(np.abs(sim.com[0] - ref.com[0])) < 1e-9  # at rest in the first sample: same CoM, object included


def test_collision_meshes_touch_the_ground_but_not_each_other(talos):
    """collision: meshes resolves the URDF's package:// meshes; standing in half-sitting only
    the soles touch anything (SRDF pairs and the feet excluded); lying on the floor, the body's
    meshes carry it and count as other bodies' ground contact."""
    q = talos.postures["half_sitting"]
    plant = MujocoPlant(talos, PlantOptions(collision="meshes"))
    data = talos.new_data()
    pin.framesForwardKinematics(talos.model, data, q)
    base = q[:7].copy()
    base[2] -= min(data.oMf[talos.contacts[c].frame_id].translation[2] for c in talos.contacts)
    z = np.zeros(talos.n_joints)
    cmd = JointCommand(np.zeros(talos.n_joints), q[talos.q_index], z, z, z)
    plant.reset(q[talos.q_index], z, base, np.zeros(6))
    sample = plant.step(cmd)
    geoms = {plant.model.geom_bodyid[g] for i in range(plant.data.ncon)
             for g in (plant.data.contact[i].geom1, plant.data.contact[i].geom2)}
    soles = {plant.model.geom_bodyid[g] for g in plant._sole_ids.values()} | {0}
    assert geoms <= soles and sample.other_force == 0.0
    lying = np.concatenate([[0.0, 0.0, 0.12], pin.Quaternion(pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0)).coeffs()])
    plant.reset(q[talos.q_index], z, lying, np.zeros(6))
    sample = plant.step(cmd)
    assert sample.other_force > 0.0 and all(w[2] == 0.0 for w in sample.wrenches.values())
