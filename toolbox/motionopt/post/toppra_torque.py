"""The torque family of the toppra check: toppra's torque form with per-gridpoint inverse dynamics.

toppra's `JointTorqueConstraint` takes one inverse dynamics f(q, qd, qdd). With further contacts
the torque also depends on where along the path one is (their wrenches are the reference's there,
plus a share of the base-wrench change), and the dry friction is eq. 4's, not toppra's sign law:
so the constraint here is toppra's form built from `torque_coefficients` of an inverse dynamics
per gridpoint index, `inv_dyn_at(i, q, qd, qdd)`.
"""

from __future__ import annotations

import numpy as np

from ..physics import numeric
from .phases import air_at
from .physics import WrenchSplit, full_state, support_inverse_dynamics


def torque_constraint(reference, robot, inv_dyn, grid, tau_lim, friction_at, moment_length):
    """(toppra constraint |tau| <= tau_lim, its inverse-dynamics cache, how the torque is computed).

    `grid`: the check's gridpoints and contact setup (`toppra_checks._Grid`)."""
    inv_dyn_at, memo, how = _inverse_dynamics(reference, robot, inv_dyn, grid, moment_length)
    return _grid_torque_constraint(inv_dyn_at, tau_lim, friction_at, grid.gridpoints), memo, how


def _inverse_dynamics(reference, robot, inv_dyn, grid, moment_length):
    """(inv_dyn_at(i, q, qd, qdd), cache, how).

    A caller's `inv_dyn` serves every gridpoint. Without one: further contacts or a carried
    object's grasps on a free-flyer, and contacts on a fixed base, make the torque depend on the
    gridpoint, so those closures take its index (and are cached with it); otherwise the default
    is `physics.support_inverse_dynamics`, the computation `inv_dyn` stands for, through the same
    gridpoint-free path as a caller's."""
    support, others = grid.support, grid.others
    if inv_dyn is None and (others or reference.grasp) and robot.floating_base:
        memo = _Memo(_split_inverse_dynamics(reference, robot, grid, moment_length))
        return memo, memo, ("Pinocchio, base from support '%s' at rest, other contacts %s: reference "
                            "wrenches + least-squares share of the change" % (support, list(others)))
    if inv_dyn is None and others:
        memo = _Memo(_fixed_base_inverse_dynamics(reference, robot, grid))
        return memo, memo, f"Pinocchio RNEA, fixed base, contact wrenches {list(others)} as in the reference"
    if inv_dyn is not None:
        how = "caller's inv_dyn"
    else:
        inv_dyn = support_inverse_dynamics(robot, support, grid.placement)
        how = ("Pinocchio RNEA" if not robot.floating_base else
               f"Pinocchio, base from support '{support}' held at rest, support wrench from the base rows")
    memo = _Memo(inv_dyn)
    return (lambda i, q, qd, qdd: memo(q, qd, qdd)), memo, how


def _split_inverse_dynamics(reference, robot, grid, moment_length):
    """Free-flyer with further contacts: their wrenches are the reference's at gridpoint i plus a
    least-squares share of the change of the base wrench (`physics.WrenchSplit`); a carried
    object's grasp wrenches (internal: no base-row change) as in the reference."""
    support, others, placement, idx = grid.support, grid.others, grid.placement, grid.idx
    split = WrenchSplit(robot, support, others, moment_length)
    data = robot.new_data()  # scratch workspace of this check's inverse dynamics
    base_ref = [split.base_rows(*full_state(robot, support, placement, reference.q[k],
                                            reference.qd[k], reference.qdd[k], data=data))
                for k in idx]
    others_ref = [{c: reference.wrenches[c][k] for c in others} for k in idx]
    grasp_ref = [{g: w[k] for g, w in reference.grasp.items()} for k in idx]
    air = air_at(reference, reference.t[idx]) or [frozenset()] * len(idx)  # contact phases

    def inv_dyn_at(i, q, qd, qdd):
        qf, vf, af = full_state(robot, support, placement, q, qd, qdd, data=data)
        split.air = air[i]
        w = split.others_for(qf, vf, af, base_ref[i], others_ref[i]) if others else {}
        return numeric.support_wrench(robot, qf, vf, af, support, {**w, **grasp_ref[i]}, data=data)[1]

    return inv_dyn_at


def _fixed_base_inverse_dynamics(reference, robot, grid):
    """Fixed base with contacts: RNEA with their wrenches as in the reference at gridpoint i."""
    import pinocchio as pin

    others_ref = [{c: reference.wrenches[c][k] for c in grid.others} for k in grid.idx]
    data = robot.new_data()

    def inv_dyn_at(i, q, qd, qdd):
        qf, vf, af = full_state(robot, None, None, q, qd, qdd, data=data)
        fext = numeric.contact_fext(robot, data, others_ref[i])
        return np.array(pin.rnea(robot.model, data, qf, vf, af, fext))[robot.v_index]

    return inv_dyn_at


def dry_friction(u_d, c_r):
    """speeds (N, n) -> (N, n) dry friction of eq. 4, 2 u_d / pi atan(c_r qd) [N m], the optimizer's.

    Not toppra's u_d sign(q'): where the path comes to rest (q' -> 0, the end of a rest-to-rest
    motion) the sign jumps to +-u_d on a q' of 1e-13 while eq. 4 goes to 0. On the lift that was
    arm_right_5's last gridpoint: 2.919 N m rigid + 0.090 sign friction over its 3 N m limit, an
    empty set; eq. 4 adds 1.3e-12 N m there."""
    u_d = np.asarray(u_d, dtype=float)

    def at(speeds):
        return (2.0 / np.pi) * u_d[None, :] * np.arctan(c_r * np.asarray(speeds, dtype=float))

    return at


def torque_coefficients(inv_dyn_at, friction_at, path, gridpoints):
    """(a, b, c), each (N, n): toppra's torque form tau = a sdd + b sd^2 + c at the gridpoints.

    toppra's JointTorqueConstraint coefficients (c = f(q, 0, 0), a = f(q, 0, q') - c,
    b = f(q, q', q'') - c) with the inverse dynamics `inv_dyn_at(i, q, qd, qdd)` of gridpoint i,
    and the dry friction `friction_at(q')` added to c: friction evaluated at the joint speeds of the
    optimized timing (sd = 1), so the torque toppra sees there is rigid body + eq. 4's dry term,
    exactly what the optimizer bounded but for the viscous u_v qd (see `not_in_toppra`). Friction
    depends on sd, which toppra's form cannot hold: at sd = 1, where the feasible and controllable
    verdicts are taken (x = 1, sdd = 0 at every gridpoint), it is exact; at other sd (the
    time-optimal profile) it is held at that value, off by at most u_d (1 - 2/pi atan(c_r |qd|))
    per joint, and the profile's `post_check` recomputes the exact friction."""
    grid = np.asarray(gridpoints, dtype=float)
    p, ps, pss = path(grid, 0), path(grid, 1), path(grid, 2)
    z = np.zeros(p.shape[1])
    c = np.array([inv_dyn_at(i, p[i], z, z) for i in range(len(grid))])
    a = np.array([inv_dyn_at(i, p[i], z, ps[i]) for i in range(len(grid))]) - c
    b = np.array([inv_dyn_at(i, p[i], ps[i], pss[i]) for i in range(len(grid))]) - c
    return a, b, c + friction_at(ps)


def _grid_torque_constraint(inv_dyn_at, tau_lim, friction_at, gridpoints):
    """toppra LinearConstraint |tau| <= tau_lim with `torque_coefficients` (inverse dynamics per
    gridpoint index: extra contact wrenches depend on where along the path one is; eq. 4's dry
    friction instead of toppra's sign law)."""
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    grid = np.asarray(gridpoints, dtype=float)

    class GridTorqueConstraint(LinearConstraint):
        def __init__(self):
            super().__init__()
            self.dof = tau_lim.shape[0]
            self.set_discretization_type(DiscretizationType.Interpolation)
            self.identical = True
            self._format_string = "    Torque limit (per-gridpoint inverse dynamics, eq. 4 dry friction)\n"

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            if len(gridpoints) != len(grid) or np.any(np.asarray(gridpoints) != grid):
                raise ValueError("GridTorqueConstraint evaluated on other gridpoints than built for")
            a, b, c = torque_coefficients(inv_dyn_at, friction_at, path, gridpoints)
            F = np.vstack([np.eye(self.dof), -np.eye(self.dof)])
            g = np.concatenate([tau_lim[:, 1], -tau_lim[:, 0]])
            return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)

    return GridTorqueConstraint()


class _Memo:
    """Caches inv_dyn(q, qd, qdd): the torque family and the combined problem share evaluations."""

    def __init__(self, fn):
        self.fn = fn
        self.cache = {}
        self.calls = 0

    def __call__(self, *args):
        key = tuple(np.asarray(a, dtype=float).tobytes() for a in args)
        if key not in self.cache:
            self.calls += 1
            self.cache[key] = np.asarray(self.fn(*args), dtype=float)
        return self.cache[key]
