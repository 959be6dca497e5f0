"""Simulation benchmark: how fast `motionopt simulate` plays a Talos motion, on one core.

The motion is a finished run folder (`--result runs/throw/<hash>`, its FMU if exported) or, by
default, a synthetic Talos motion computed by Pinocchio in a second: half-sitting on both feet,
both arms swinging for `--duration` s (dashboard.examples.swing_motion on the arms only). Each
variant is timed over the whole co-simulation (settle, motion, hold):

  mujoco only     the plant's MjModel stepped with zero torques for as many steps (the baseline:
                  MuJoCo alone, no controller, no source, no recording)
  reference       the loop driven by the reference (TableSource), soles only
  fmu             the loop driven by the exported FMU through fmpy (when there is one / --fmu)
  meshes          the reference-driven loop with the URDF collision meshes against the ground
                  and each other (collision: meshes)
  stage           simulate_result: the whole stage (inputs, plant build, nominal run, metrics,
                  simulated.npz and simulate.json), nominal plant only

and printed as wall seconds per simulated second (target: <= 10, i.e. at most 10x slower than
real time) and the ratio to MuJoCo alone. One BLAS thread; MuJoCo steps on one thread. The best
of --repeat runs is reported (the machine is shared); the load average is printed with it.

Usage: python benchmarks/simulate.py [--result DIR] [--duration 2.0] [--repeat 2] [--no-meshes]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

TARGET = 10.0  # s of wall time per simulated s


def synthetic_talos(duration: float):
    """A Talos reference: half-sitting on both feet (half the weight on each), arms swinging (legs
    and torso still)."""
    import pinocchio as pin

    from motionopt.dashboard.examples import swing_motion
    from motionopt.model import load_robot
    from motionopt.physics.numeric import reference_from_joint_motion

    robot = load_robot("talos")
    t, q, qd, qdd = swing_motion(robot, duration=duration, samples=int(duration * 200) + 1,
                                 amplitude=0.1, posture="half_sitting")
    half = np.asarray(robot.postures["half_sitting"])[robot.q_index]
    still = np.array([not n.startswith("arm_") for n in robot.joint_names])
    q[:, still], qd[:, still], qdd[:, still] = half[still], 0.0, 0.0
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(half))
    sole = data.oMf[robot.contacts["right_foot"].frame_id].copy()
    sole.translation = sole.translation - np.array([0, 0, sole.translation[2]])
    half_weight = np.zeros((len(t), 6))
    half_weight[:, 2] = 0.5 * robot.total_mass * 9.81  # the left foot carries half the weight
    ref = reference_from_joint_motion(robot, t, q, qd, qdd, support="right_foot", support_placement=sole,
                                      other_wrenches={"left_foot": half_weight},
                                      meta={"example": "arm swing", "support": "right_foot",
                                            "others": ["left_foot"]})
    return robot, ref


def timed(fn, repeat: int):
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main() -> int:
    from machine import machine_facts

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--result", help="a finished run folder (Talos) instead of the synthetic motion")
    parser.add_argument("--duration", type=float, default=2.0, help="synthetic motion length [s]")
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--no-meshes", action="store_true", help="skip the collision-mesh variant")
    args = parser.parse_args()

    import mujoco

    from motionopt.simulate import run as stage
    from motionopt.simulate.params import plant_section, robot_for_plant

    print(machine_facts("mujoco", "fmpy", "pinocchio"))
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    tmp = Path(tempfile.mkdtemp(prefix="simbench-"))
    if args.result:
        result = Path(args.result)
        label = f"run folder {result}"
    else:
        from motionopt.export import export_reference

        robot, ref = synthetic_talos(args.duration)
        ref = ref.with_meta(plant=plant_section(robot, ref))
        result = tmp / "synthetic"
        result.mkdir()
        ref.save(result / "reference.npz")
        try:
            export_reference(ref, result / "export", ["fmu2"], name="arms")
        except Exception as exc:  # no C compiler: the FMU variant is skipped
            print(f"(no FMU: {exc})")
        label = f"synthetic Talos arm swing, {args.duration:g} s"
    inputs = stage.find_inputs(result)
    robot = robot_for_plant(inputs.plant)
    settings = stage.settings_from(None, stop_on_fall=False)
    simulated = inputs.reference.duration + settings["settle"] + settings["hold"]
    print(f"motion: {label}; simulated {simulated:.2f} s per run (settle {settings['settle']:g} s, "
          f"hold {settings['hold']:g} s), plant step {settings['plant_step'] * 1e3:g} ms, "
          f"controller {settings['control_rate']:g} Hz")

    rows = []

    def loop(fmu=None, collision="soles"):
        trace, metrics, _ = stage.play(inputs, robot, {**settings, "collision": collision}, fmu=fmu)
        return metrics

    # baseline: MuJoCo alone on the same plant model
    from motionopt.simulate.params import payload
    from motionopt.simulate.options import PlantOptions
    from motionopt.simulate.plant import MujocoPlant

    masses, carried = payload(inputs.plant)
    plant = MujocoPlant(robot, PlantOptions(), extra_masses=masses, carried=carried)
    ref = inputs.reference
    steps = int(round(simulated / plant.dt))

    def bare():
        plant.reset(ref.q[0], ref.qd[0], ref.base_pose[0], ref.base_twist[0])
        for _ in range(steps):
            mujoco.mj_step(plant.model, plant.data)

    base, _ = timed(bare, args.repeat)
    rows.append(("mujoco only", base, None))
    wall, m = timed(lambda: loop(), args.repeat)
    rows.append(("reference", wall, m))
    if inputs.fmus:
        wall, m = timed(lambda: loop(fmu=inputs.fmus[0]), args.repeat)
        rows.append((f"fmu ({inputs.fmus[0].name})", wall, m))
    if not args.no_meshes:
        try:
            wall, m = timed(lambda: loop(collision="meshes"), args.repeat)
            rows.append(("meshes", wall, m))
        except Exception as exc:  # a robot without collision meshes
            print(f"(meshes variant skipped: {exc})")
    wall, report = timed(lambda: stage.simulate_result(result, {"robustness": []}, out_dir=tmp / "stage",
                                                       progress=open(os.devnull, "w")), args.repeat)
    rows.append(("stage", wall, report["nominal"]))

    print(f"\n{'variant':<24} {'wall [s]':>9} {'s per sim s':>12} {'x mujoco':>9}  verdict")
    for name, wall, m in rows:
        per = wall / simulated
        ratio = wall / base if base else float("nan")
        verdict = "" if m is None else f"{m['verdict']}, tracking max {m['tracking']['max']:.3g}"
        print(f"{name:<24} {wall:9.2f} {per:12.2f} {ratio:9.1f}  {verdict}")
    worst = max(wall / simulated for name, wall, _ in rows if name != "mujoco only")
    print(f"\nworst {worst:.2f} s per simulated s (target <= {TARGET:g}): {'met' if worst <= TARGET else 'NOT met'}")
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
