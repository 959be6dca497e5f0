"""What the self-collision rows cost symbolically, and how tight their bodies' support subsets are.

Prints, for Talos:

* per body: hull vertices, support-subset vertices and the subset's error e_b (the amount a row
  is conservative by, beside the soft minimum; docs/formulation.md, section 7);
* for the kick's four closest pairs: instructions and nodes of one Function computing the rows,
  their Jacobian and the Hessian of lambda . rows in z, with the soft minimum called through
  `geometry.constraint.soft_support` (never inlined, what the optimizer uses) against the same
  arithmetic inlined (the baseline, built in the same run), and the largest difference between
  the two at a random point (they are the same function).

    python benchmarks/collision_rows.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

PAIRS = ["base_link|arm_left_5_link", "base_link|arm_left_4_link", "leg_left_3_link|arm_left_7_link",
         "leg_left_4_link|leg_right_4_link"]
BETA = 1000.0  # 1 / the default smoothing


def inlined_gaps(pt, cm, pairs, frames, pp, beta):
    """The rows with the soft minimum written out over every subset vertex (the baseline)."""
    import casadi as ca

    from motionopt.geometry import constraint as gc

    rows = []
    for k, (a, b) in enumerate(pairs):
        c = pp[k * gc.PARAMS_PER_PAIR:(k + 1) * gc.PARAMS_PER_PAIR]
        n, h = c[0:3], c[3]
        Ra, pa = gc._root_placement(pt, frames[a])
        Rb, pb = gc._root_placement(pt, frames[b])
        R, p = ca.mtimes(Ra.T, Rb), ca.mtimes(Ra.T, pb - pa)
        x = ca.mtimes(ca.DM(cm.bodies[b].support_set), ca.mtimes(R.T, n)) + ca.dot(n, p)
        m = ca.mmin(x)
        rows.append(m - ca.log(ca.sum1(ca.exp(-beta * (x - m)))) / beta
                    - cm.bodies[b].support_error - h)
    return ca.vertcat(*rows)


def main() -> None:
    import casadi as ca

    from machine import machine_facts
    from motionopt.geometry import collision_model
    from motionopt.geometry import constraint as gc
    from motionopt.problem.build import build_problem
    from motionopt.problem.point import PointSymbols
    from optim_cases import study_config

    print(machine_facts("casadi"))
    config = study_config("kick")
    config["constraints"] = [c for c in config["constraints"] if c["type"] == "self_collision"]
    problem = build_problem(config)
    cm = collision_model(problem.robot)
    print("\nbody                  hull  subset  error [mm]")
    for b in cm.bodies:
        print(f"{b.name:20s} {len(b.vertices):5d} {len(b.support_set):7d} {1e3 * b.support_error:10.2f}")

    pairs = [next(p for p in cm.pairs if cm.pair_name(p) == n) for n in PAIRS]
    pt = PointSymbols(problem.setup)
    frames = {k: int(problem.robot.model.getFrameId(b.joint)) for k, b in enumerate(cm.bodies)}
    pp = ca.SX.sym("pp", gc.PARAMS_PER_PAIR * len(pairs))
    lam = ca.SX.sym("lam", len(pairs))
    funcs = {}
    print(f"\nkick, {len(pairs)} pairs: rows, Jacobian and Hessian in one Function")
    for label, rows in (("inlined (baseline)", inlined_gaps(pt, cm, pairs, frames, pp, BETA)),
                        ("soft_support calls", gc.pair_gaps(pt, cm, pairs, frames, pp, BETA))):
        t0 = time.perf_counter()
        H = ca.hessian(ca.dot(lam, rows), pt.z)[0]
        f = ca.Function("rows", [pt.z, pp, lam], [rows, ca.jacobian(rows, pt.z), ca.densify(H)])
        funcs[label] = f
        print(f"  {label:20s} instructions {f.n_instructions():7d}  nodes {f.n_nodes():7d}  "
              f"built in {time.perf_counter() - t0:.2f} s")
    base, new = (funcs[k].n_instructions() for k in funcs)
    print(f"  ratio soft_support / inlined: {new / base:.2f}")
    rng = np.random.default_rng(0)
    robot = problem.robot
    q = problem.initial_q[robot.q_index] + rng.normal(scale=0.1, size=robot.n_joints)
    w = gc.body_witnesses(cm, robot, gc.support_configuration(robot, problem.setup, q), pairs)
    params = np.concatenate([gc.pair_params(cm, w[p], p) for p in pairs])
    n = robot.n_joints
    z = np.concatenate([q, np.zeros(2 * n), np.zeros(pt.n_z - 3 * n - 1), [0.8]])
    lv = rng.normal(size=len(pairs))
    a, b = (f(z, params, lv) for f in funcs.values())
    diff = max(float(np.max(np.abs(np.array(x) - np.array(y)))) for x, y in zip(a, b))
    print(f"  largest difference of value, Jacobian, Hessian between the two: {diff:.1e}")


if __name__ == "__main__":
    main()
