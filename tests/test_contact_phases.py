"""Contact sequences (`motion.phases`, issue 21) on the small biped: the schema and its one-line
errors, the hash of single-phase studies, the wrench layout (zero outside a contact's stance,
reaching zero continuously at its switches), the rows held where a contact is on the ground or in
the air, inverse dynamics against Pinocchio's rnea in every phase, and the showcase
studies/mini_kick_from_standing.yaml run end to end: its post report (contacts checked where the
exported table has them down, the swing sole's height against Pinocchio) and its simulation from
double support (per phase, the plant's swing sole against Pinocchio at the plant's states)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

from motionopt.core.errors import UserError
from motionopt.motion.reference import Reference
from motionopt.problem.build import build_problem
from motionopt.study.loader import load_study

from optim_cases import assert_first_derivatives_match_ad, hessians, perturbed_guess, study_config

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "mini_kick_from_standing.yaml"


@pytest.fixture(scope="module")
def problem():
    return build_problem(study_config("mini_kick_from_standing"))


def _variant(tmp_path, edit) -> Path:
    data = yaml.safe_load(STUDY.read_text())
    edit(data)
    path = tmp_path / "variant.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# ---- schema ---------------------------------------------------------------------------------

def test_phases_parse_and_round_trip():
    config = load_study(STUDY).points[0].config
    assert [p.contacts for p in config.motion.phases] == [("right_foot", "left_foot"), ("right_foot",),
                                                           ("right_foot", "left_foot")]
    assert config.motion.always_contacts == ("right_foot",)
    resolved = config.resolved_dict()
    assert resolved["motion"]["phases"][1] == {"contacts": ["right_foot"], "duration": 0.6}
    assert type(config).model_validate(resolved) == config


def test_single_phase_studies_keep_their_hash():
    """The point hash covers every schema default: an unset `phases` stays out of it."""
    point = load_study(ROOT / "studies" / "mini_kick.yaml").points[0]
    assert "phases" not in point.config.resolved_dict()["motion"]
    assert point.hash == "c6398a310b0e"


def _phases(data):
    return data["motion"]["phases"]


BAD = {
    "both": (lambda d: d["motion"].update(contacts=["right_foot"]), "motion.phases", "given with motion.contacts"),
    "one phase": (lambda d: d["motion"].update(phases=_phases(d)[:1], duration=0.3), "motion.phases",
                  "1 phase"),
    "no common contact": (lambda d: _phases(d)[1].update(contacts=["left_foot"]) or
                          _phases(d)[0].update(contacts=["right_foot"]), "motion.phases",
                          "no contact is in every phase"),
    "same contacts": (lambda d: _phases(d)[1].update(contacts=["left_foot", "right_foot"]),
                      "motion.phases[1].contacts", "the contacts of the phase before"),
    "sum": (lambda d: _phases(d)[1].update(duration=0.5), "motion.duration", "the phases last 1.1 s"),
    "off knot": (lambda d: d["discretization"].update(coefficients=13), "motion.phases[0].duration",
                 "not on a knot"),
    "unordered": (lambda d: _phases(d)[1].update(duration=[0.7, 0.5]), "motion.phases[1].duration",
                  "bounds not ordered"),
    "text": (lambda d: _phases(d)[1].update(duration="long"), "motion.phases[1].duration",
             "expected a duration in s"),
    "bounds, fixed time": (lambda d: d["motion"].update(free_time=False) or
                           _phases(d)[1].update(duration=[0.5, 0.7]), "motion.phases[1].duration",
                           "needs motion.free_time: true"),
    "empty time range": (lambda d: _phases(d)[1].update(duration=[0.59, 0.61]) or
                         d["motion"].update(duration_bounds=[2.5, 3.0]), "motion.phases",
                         "bound it to"),
    # (the study's per-contact terms dropped: they name left_foot, which these phases do not have)
    "unknown contact": (lambda d: [p.update(contacts=["right_foot"] + (["left_fot"] if k != 1 else []))
                                   for k, p in enumerate(_phases(d))] + [c.pop("contacts", None)
                                                                         for c in d["constraints"]],
                        "motion.phases[0].contacts[1]", "unknown contact 'left_fot'"),
    "named twice": (lambda d: _phases(d)[0].update(contacts=["right_foot", "right_foot"]),
                    "motion.phases[0].contacts[1]", "named twice"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_phases_are_refused_in_one_line_naming_the_field(tmp_path, case):
    edit, field, words = BAD[case]
    from motionopt.study.checks import check_robot_names

    with pytest.raises(UserError) as info:
        check_robot_names(load_study(_variant(tmp_path, edit)))  # names: against the robot
    message = str(info.value)
    assert "\n" not in message.strip(), message
    assert f": {field}: " in message and words in message, message


def test_talos_kick_from_standing_loads_and_validates():
    """studies/kick_from_standing.yaml (schema and robot names only, no build or solve): three
    phases on Talos from the given half-sitting stance, its switches on knots of the spline and on
    integration and constraint points, and no left-sole position or orientation targets (its
    closure holds the sole in stance)."""
    from motionopt.problem.phases import phase_bounds
    from motionopt.study.checks import check_robot_names

    study = load_study(ROOT / "studies" / "kick_from_standing.yaml")
    check_robot_names(study)
    (point,) = study.points
    config = point.config
    motion, disc = config.motion, config.discretization
    assert config.robot == "talos"
    assert [p.contacts for p in motion.phases] == [("right_foot", "left_foot"), ("right_foot",),
                                                   ("right_foot", "left_foot")]
    assert motion.always_contacts == ("right_foot",)
    assert motion.initial_posture == "half_sitting" and not motion.free_initial
    assert motion.final_posture == "initial" and motion.rest_start and motion.rest_end
    assert motion.free_time
    bounds = phase_bounds([{"duration": p.duration} for p in motion.phases])
    assert bounds == pytest.approx((0.0, 0.25, 0.75, 1.0))
    for s in bounds:
        for n in (disc.coefficients - disc.degree + 1, disc.integration_points, disc.constraint_points):
            assert s * (n - 1) == pytest.approx(round(s * (n - 1)), abs=1e-9), (s, n)
    types = {c["type"] for c in config.resolved_dict()["constraints"]}
    assert {"joint_limits", "speed_limits", "voltage_limits", "torque_limits", "contact_stability",
            "body_velocity", "half_plane"} <= types
    assert not types & {"body_position", "body_orientation"}
    # played from double support with the kick's robustness variants
    assert config.simulate.enabled
    kick = load_study(STUDY.parent / "kick.yaml").config
    assert config.simulate.robustness == kick.simulate.robustness


# ---- layout and rows ------------------------------------------------------------------------

def test_wrench_coefficients_outside_the_stance_are_not_variables(problem):
    """A coefficient of the left wrench is a variable iff its basis function vanishes everywhere
    in the swing (s in [0.25, 0.75]), by the spline's own basis."""
    lay, phases = problem.layout, problem.setup.phases
    assert lay.wrench_contacts == ("left_foot",)
    (swing,) = phases.swing("left_foot")
    s = np.linspace(swing[0], swing[1], 401)
    basis = problem.wrench_spline.basis(s)
    expected = tuple(i for i in range(lay.n_wrench_coef) if np.any(basis[:, i] != 0.0))
    assert lay.wrench_zero == (expected,) and 0 < len(expected) < lay.n_wrench_coef
    assert lay.n_wrench_vars == 6 * (lay.n_wrench_coef - len(expected))
    assert not [n for n in lay.var_names if any(n.startswith(f"w[{i}]:") for i in expected)]


def test_wrench_is_zero_outside_the_stance_and_reaches_zero_continuously(problem):
    from motionopt.optimize.start import solution_from_x

    lay = problem.layout
    x = perturbed_guess(problem, 5)[0]
    x[lay.wrench_slice(0)] += 0.3  # every free coefficient far from zero
    sol = solution_from_x(problem, x, np.linspace(0, 1, 13))
    W = sol.wrench_coefficients["left_foot"]
    lifts, lands = problem.setup.phases.switches("left_foot")
    swing = np.linspace(lifts[0], lands[0], 101)
    assert np.all(sol.wrenches(swing * sol.T)["left_foot"] == 0.0)
    spline = problem.wrench_spline
    for s in lifts + lands:  # value, slope and curvature vanish at the switch: C2
        for d in range(3):
            assert np.max(np.abs(spline.basis(np.array([s]), d) @ W)) < 1e-9 * np.max(np.abs(W))
    inside = np.array([lifts[0] - 0.05, lands[0] + 0.05])
    assert np.all(np.abs(sol.wrenches(inside * sol.T)["left_foot"][:, 2]) > 1.0)  # loaded in its stance


def test_rows_hold_where_the_contact_is_on_the_ground_or_in_the_air(problem):
    """At the constraint points: contact rows of the left foot inside its stance only (not at
    its switches), its closure over its stance, ground clearance in its swing, the switch twist
    at lift-off and touch-down."""
    from motionopt.optimize.nlp import Transcription

    tr = Transcription(problem, np.linspace(0, 1, 13), cache={})
    where = {}
    for g in tr.groups:
        for b in g.blocks:
            where.setdefault(b.name, set()).update(np.round(g.s, 6))
    stance = {round(k / 12, 6) for k in (0, 1, 2, 10, 11, 12)}  # open stance: 0.25, 0.75 are switches
    # the study's contact_stability terms, one per foot: "kicking" (left), "support" (right)
    assert where["kicking:left_foot"] == stance
    assert where["support:right_foot"] == {round(k / 12, 6) for k in range(13)}
    # the crouch is given at both ends: a closure row there would be a constant
    assert where["closure:left_foot"] == {round(k / 12, 6) for k in (1, 2, 3, 9, 10, 11)}
    assert where["contact_switch:left_foot"] == {0.25, 0.75}
    clearance = where["ground_clearance:left_foot"]
    assert min(clearance) == 0.25 and max(clearance) == 0.75 and len(clearance) > 7


def test_phased_transcription_derivatives_are_exact(problem):
    from motionopt.optimize.nlp import Transcription

    tr = Transcription(problem, np.linspace(0, 1, 13), hessian="exact", cache={})
    x, p = perturbed_guess(problem, 0)
    assert_first_derivatives_match_ad(tr, x, p)
    lg = np.random.default_rng(2).normal(size=tr.g.numel())
    H1, H0 = hessians(tr, x, p, 0.7, lg)
    assert np.max(np.abs(H1 - H0)) <= 1e-11 * np.max(np.abs(H0))


# ---- inverse dynamics against Pinocchio -----------------------------------------------------

def _pinocchio_dynamics(robot, setup, q, qd, qdd, w_left):
    """(joint torques, support wrench) by pin.rnea with the left foot's wrench as an external
    force, the support's from the base rows (base state from the support held still)."""
    import pinocchio as pin

    from motionopt.physics.numeric import support_base_state

    model, data = robot.model, robot.model.createData()
    fid_s = robot.contacts[setup.support].frame_id
    qf, vf, af = support_base_state(robot, fid_s, setup.support_placement, q, qd, qdd)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    frame = model.frames[robot.contacts["left_foot"].frame_id]
    fext[frame.parentJoint] += frame.placement.act(pin.Force(np.asarray(w_left, float)))
    tau = np.array(pin.rnea(model, data, qf, vf, af, fext))
    J = pin.computeFrameJacobian(model, data, qf, fid_s, pin.LOCAL)
    f_s = np.linalg.solve(J[:, :6].T, tau[:6])
    return (tau - J.T @ f_s)[robot.v_index], f_s


@pytest.mark.parametrize("s", [0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.95])
def test_inverse_dynamics_equals_pinocchio_in_every_phase(problem, s):
    from motionopt.problem.point import PointSymbols

    setup, robot, lay = problem.setup, problem.robot, problem.layout
    pt = PointSymbols(setup)
    tau_m, f_s = pt.dynamics
    fn = ca.Function("dyn", [pt.z], [tau_m, f_s])
    x = perturbed_guess(problem, 7)[0]
    x[lay.wrench_slice(0)] += np.random.default_rng(8).normal(scale=0.2, size=lay.n_wrench_vars)
    T = float(x[lay.time_index])
    C, W = lay.joint_coefficients(x), lay.wrench_coefficients(x)["left_foot"]
    sp = problem.spline
    q, q_s, q_ss = (sp.basis(np.array([s]), d)[0] @ C for d in range(3))
    w = problem.wrench_spline.basis(np.array([s]))[0] @ W
    assert (np.linalg.norm(w) > 1.0) == setup.phases.active("left_foot", s)  # zero in the swing
    ours = [np.array(v).ravel() for v in fn(np.concatenate([q, q_s, q_ss, w / setup.wrench_scale, [T]]))]
    ref = _pinocchio_dynamics(robot, setup, q, q_s / T, q_ss / T ** 2, w)
    for a, b in zip(ours, ref):
        assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(b)))


# ---- the showcase ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def showcase(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "phases"
    proc = subprocess.run([sys.executable, "-m", "motionopt", "run", str(STUDY), "--out", str(out)],
                          cwd=out.parent, capture_output=True, text=True, env=dict(os.environ), timeout=900)
    assert proc.returncode == 0, proc.stderr
    (point,) = [p for p in out.iterdir() if (p / "summary.json").is_file()]
    return point, json.loads((point / "summary.json").read_text())


def test_showcase_converges_and_passes_its_dense_check_in_every_phase(showcase):
    _, summary = showcase
    assert summary["status"] == "converged"
    assert summary["max_constraint_violation_dense"] <= 0.01
    assert summary["dynamics_residual"] <= 1e-8  # CasADi against Pinocchio at the dense points
    left = summary["contact_phases"]["contacts"]["left_foot"]
    assert left["swing_wrench"] == 0.0
    assert left["touch_down_speed"] <= 1e-3 and left["touch_down_angular_speed"] <= 1e-3
    assert left["drift"] <= 1e-3 and summary["contact_drift"] == pytest.approx(left["drift"])
    assert left["min_swing_clearance"] >= -1e-4  # closure band at the switches: 0.1 mm
    assert summary["violations_dense"]["contact_switch"] <= 1.0


def test_showcase_forces_are_continuous_at_200_hz(showcase):
    """No contact force changes by more than 10% of the weight between consecutive rows; the
    left foot's is zero in its swing and reaches zero over several rows before it."""
    point, _ = showcase
    ref = Reference.load(point / "reference.npz")
    weight = float(np.sum(ref.wrenches["right_foot"][0, 2] + ref.wrenches["left_foot"][0, 2]))
    assert weight == pytest.approx(26.7 * 9.81, rel=0.05)  # at rest: the feet carry the weight
    for name, w in ref.wrenches.items():
        step = np.linalg.norm(np.diff(w[:, :3], axis=0), axis=1)
        assert step.max() < 0.1 * weight, name
    phases = ref.meta["contact_phases"]["switches"]["left_foot"]
    lift, land = phases["lift_off"][0], phases["touch_down"][0]
    fz = ref.wrenches["left_foot"][:, 2]
    swing = (ref.t > lift + 1e-9) & (ref.t < land - 1e-9)
    assert swing.sum() > 20 and np.all(ref.wrenches["left_foot"][swing] == 0.0)
    before = fz[(ref.t <= lift) & (ref.t > lift - 5 / 200.0)]
    assert len(before) >= 4 and np.all(np.diff(before) <= 1e-9) and before[-1] < 0.01 * weight


def test_showcase_yaw_moments_stay_within_torsional_friction(showcase):
    """In double support the two soles' yaw moments are internal, and the mini biped's legs have
    no hip yaw joint to feel them: without the phased contact's torsion rows they drifted to
    +-52 kN m (on a 27 kg robot) in the exported table. With them both feet stay within
    TORSION_ARM mu min(half-sizes) fz wherever they carry load, and the robot's torsion is what
    the motion needs (a few N m)."""
    from motionopt.model import load_robot
    from motionopt.problem.terms.contacts import TORSION_ARM

    point, _ = showcase
    ref = Reference.load(point / "reference.npz")
    robot = load_robot("mini_biped")
    left = robot.contacts["left_foot"]
    arm = TORSION_ARM * left.mu * min(left.sole.x_pos, left.sole.x_neg, left.sole.y_pos, left.sole.y_neg)
    w = ref.wrenches["left_foot"]
    loaded = w[:, 2] > 1e-3 * robot.total_mass * 9.81
    assert loaded.sum() > 40
    # the rows hold at the constraint and refinement points; between them 1% (the dense tolerance)
    assert np.all(np.abs(w[loaded, 5]) <= arm * w[loaded, 2] * 1.01 + 1e-9)
    for name, wrench in ref.wrenches.items():
        assert np.abs(wrench[:, 5]).max() < 0.05 * robot.total_mass * 9.81, name  # N m


def test_a_contact_that_lands_later_lands_levelled_below_where_it_starts():
    """A contact not on the ground in the first phase holds, once it lands, where the initial
    posture has it, levelled onto the ground: z = 0, flat, same x, y and heading."""
    import pinocchio as pin

    config = study_config("mini_kick_from_standing")
    config["motion"]["phases"] = [{"contacts": ["right_foot"], "duration": 0.6},
                                  {"contacts": ["right_foot", "left_foot"], "duration": 0.6}]
    config["motion"]["initial_posture"] = {"from": "crouch", "joints": {"left_knee": 1.2,
                                                                        "left_ankle_roll": 0.1}}
    config["motion"]["final_posture"] = "free"
    config["constraints"] = [c for c in config["constraints"] if c["type"] != "rest_contacts"]
    prob = build_problem(config)
    data = prob.robot.model.createData()
    pin.framesForwardKinematics(prob.robot.model, data, prob.initial_q)
    start = data.oMf[prob.robot.contacts["left_foot"].frame_id]
    held = prob.setup.contact_placements["left_foot"]
    assert start.translation[2] > 0.02  # the left foot starts in the air
    assert held.translation[2] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(held.translation[:2], start.translation[:2], atol=1e-12)
    assert np.allclose(held.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-12)
    assert prob.layout.wrench_zero == ((0, 1, 2, 3, 4, 5, 6, 7, 8),)  # its stance: s in [0.5, 1]


def test_showcase_exported_table_says_which_contacts_hold(showcase, tmp_path):
    """The CSV of the showcase's reference: contact:left_foot is 0 strictly inside the swing and
    1 in stance, contact:right_foot (the support) 1 throughout; the sidecar has the switches."""
    from motionopt.export.tables import read_csv, write_csv

    point, _ = showcase
    ref = Reference.load(point / "reference.npz")
    csv, side = write_csv(ref, tmp_path / "reference.csv")
    lines = csv.read_text().splitlines()
    header = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    sw = json.loads(side.read_text())["contact_phases"]["switches"]["left_foot"]
    (lift,), (land,) = sw["lift_off"], sw["touch_down"]
    t, left = data[:, 0], data[:, header.index("contact:left_foot")]
    assert 0.0 < lift < land < t[-1]
    assert np.all(left[(t > lift + 1e-9) & (t < land - 1e-9)] == 0.0) and np.any(left == 0.0)
    assert np.all(left[(t <= lift) | (t >= land)] == 1.0)
    assert np.all(data[:, header.index("contact:right_foot")] == 1.0)
    back = read_csv(csv)  # checks the state columns against the sidecar's phases
    assert back.equals(ref, atol=0.0)  # every array to the bit (the left CoP NaN in the swing)
    assert np.all(np.isnan(back.cop["left_foot"][(t > lift + 1e-9) & (t < land - 1e-9)]))


# ---- post and simulation of the showcase ---------------------------------------------------

def _corner_heights(robot, q, base, contact):
    """World z of the four sole corners (robot.yaml's rectangle) at one posture, by Pinocchio."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(q, base))
    M = data.oMf[robot.contacts[contact].frame_id]
    s = robot.contacts[contact].sole
    corners = np.array([[x, y, 0.0] for x in (s.x_pos, -s.x_neg) for y in (s.y_pos, -s.y_neg)])
    return (corners @ M.rotation.T + M.translation)[:, 2]


def test_showcase_post_checks_each_contact_where_the_table_has_it_down(showcase):
    """post.json against the exported table and Pinocchio: the left foot is checked on the rows
    its contact column is 1 (its share), carries nothing on the others, and the lowest sole corner
    the report gives for its swing is the one Pinocchio puts at the reference's rows there."""
    from motionopt.model import load_robot

    point, summary = showcase
    post = json.loads((point / "post.json").read_text())
    (csv,) = (point / "export").glob("*.csv")
    lines = csv.read_text().splitlines()
    header = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    down = data[:, header.index("contact:left_foot")] == 1.0
    left = post["limits"]["contacts"]["left_foot"]
    assert post["verdict"]["limits"] and left["ok"]
    assert left["ground_fraction"] == pytest.approx(np.mean(down))
    assert left["air"] == {"ok": True, "wrench_max": 0.0}
    ref = Reference.load(point / "reference.npz")
    robot = load_robot("mini_biped")
    low = min(_corner_heights(robot, ref.q[k], ref.base_pose[k], "left_foot").min()
              for k in np.flatnonzero(~down))
    swing = post["phases"]["phases"][1]
    assert swing["contacts"] == ["right_foot"] and swing["air"]["left_foot"]["swing_wrench"] == 0.0
    assert swing["air"]["left_foot"]["min_swing_clearance"] == pytest.approx(low, abs=1e-9)
    landing = post["phases"]["phases"][2]["ground"]["left_foot"]
    assert landing["touch_down_speed"] <= 0.01 and landing["drift"] <= 1e-3
    assert [p["name"] for p in summary["post_phases"]] == [p["name"] for p in post["phases"]["phases"]]
    assert post["verdict"]["phases"]


def test_showcase_plays_from_double_support_phase_by_phase(showcase):
    """simulate.json and simulated.npz: the phases were read from the exported sidecar, the plant
    starts at rest with both soles carrying load (MuJoCo's contact forces), stays up in every
    phase and variant, and the swinging sole's lowest corner the report gives is the one
    Pinocchio puts at the plant's own joint and base states in the swing."""
    from motionopt.model import load_robot

    point, summary = showcase
    sim = json.loads((point / "simulate.json").read_text())
    assert sim["contact_phases"]["source"].endswith(".csv.json")
    assert summary["simulate"]["verdict"] == "stays up" and sim["robustness_stays_up"]
    phases = sim["nominal"]["phases"]
    assert [p["contacts"] for p in phases] == [["right_foot", "left_foot"], ["right_foot"],
                                               ["right_foot", "left_foot"]]
    assert all(p["stays_up"] for p in phases) and len(summary["simulate"]["phases"]) == 3
    plant = Reference.load(point / "simulated.npz")
    weight = 26.7 * 9.81
    assert plant.t[0] < 0.0 and np.abs(plant.qd[0]).max() < 1e-9  # at rest, before the motion
    for foot in ("right_foot", "left_foot"):
        assert plant.wrenches[foot][0, 2] > 0.2 * weight, foot  # both soles down at the start
    sw = sim["contact_phases"]["switches"]["left_foot"]
    (lift,), (land,) = sw["lift_off"], sw["touch_down"]
    robot = load_robot("mini_biped")
    rows = np.flatnonzero((plant.t > lift + 1e-9) & (plant.t < land - 1e-9))
    low = min(_corner_heights(robot, plant.q[k], plant.base_pose[k], "left_foot").min() for k in rows)
    assert phases[1]["air"]["left_foot"]["clearance_min"] == pytest.approx(low, abs=1e-6)
    assert phases[2]["touch_down"]["left_foot"]["sole_speed"] < 0.05
    assert "left_foot" in sim["nominal"]["supports"]  # its stance metrics, not its swing
    assert sim["nominal"]["supports"]["left_foot"]["slip"] <= 0.01
