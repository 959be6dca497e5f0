"""Symbolic quantities at one time point, built lazily from the point input z.

z = (q, q_s, q_ss, w_1..w_m, T): joint positions and their first and second derivatives with respect
to normalised time s = t / T, the wrenches of the extra contacts (in units of setup.wrench_scale),
and the final time. Velocities are
q_s / T and accelerations q_ss / T^2. Every quantity a criterion or constraint needs (torques,
support wrench, frame placements and velocities, centre of mass) is computed here once per graph,
so terms stay declarative.

With `split_dynamics`, the joint torques before friction and the support wrench are free symbols
(`y`) instead of expressions: the Gauss-Newton Hessian differentiates terms with respect to y and
chains through the dynamics' Jacobian, never forming the dynamics' second derivatives.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..dynamics import rnea as dyn
from ..dynamics.tree import KinematicTree
from .setup import MotionSetup


def tree_of(robot) -> KinematicTree:
    """KinematicTree cached on the pinocchio model object (robot values are immutable)."""
    cache = _TREES.get(id(robot.model))
    if cache is None or cache[0] is not robot.model:
        cache = (robot.model, KinematicTree.from_model(robot.model))
        _TREES[id(robot.model)] = cache
    return cache[1]


_TREES: dict = {}


def _se3(placement):
    return (placement.rotation.tolist(), placement.translation.tolist())


class PointSymbols:
    """Lazily built SX quantities at one point. `z` and `p` are the inputs of the point function:
    p = (c_r, friction_scale) so friction continuation never rebuilds or recompiles anything."""

    def __init__(self, setup: MotionSetup, split_dynamics: bool = False):
        self.setup = setup
        self.robot = setup.robot
        self.tree = tree_of(self.robot)
        n = self.robot.n_joints
        self.n = n
        self.q = ca.SX.sym("q", n)
        self.q_s = ca.SX.sym("q_s", n)
        self.q_ss = ca.SX.sym("q_ss", n)
        self.w = {c: ca.SX.sym(f"w_{c}".replace(":", "_"), 6) for c in setup.wrench_names}
        self.T = ca.SX.sym("T")
        self.c_r = ca.SX.sym("c_r")
        self.friction_scale = ca.SX.sym("friction_scale")
        self.z = ca.vertcat(self.q, self.q_s, self.q_ss, *self.w.values(), self.T)
        self.p = ca.vertcat(self.c_r, self.friction_scale)
        self.split = split_dynamics
        n_y = n + (6 if self.floating else 0)
        self.y = ca.SX.sym("y", n_y) if split_dynamics else None
        if setup.closed_legs or setup.closed_arms:
            # z keeps the splines of every joint; a closing leg's (arm's) entries are placeholders
            # and q, q_s, q_ss below are the joints with that leg computed from the others
            self.q, self.q_s, self.q_ss = self._close_legs(self.q, self.q_s, self.q_ss)

    def _close_legs(self, q, q_s, q_ss):
        """Joints with each closing leg from its closed-form IK (base from the support foot) and
        its s-derivatives by the chain rule: q_c = ik(q), q_c,s = J q_s, q_c,ss = J q_ss + J_s q_s."""
        from ..dynamics import spatial as sp
        from ..dynamics.arm_ik import arm_angles, placement_below
        from ..dynamics.leg_ik import leg_angles, parent_placement

        setup, tree = self.setup, self.tree
        if self.floating:
            fid = self.robot.contacts[setup.support].frame_id
            # the base pose that holds the support still: oMb = oMs * bMs(q)^-1
            base = sp.se3_compose(_se3(setup.support_placement),
                                  sp.se3_inverse(dyn.frame_in_base(tree, fid, q)))
        else:
            base = (np.eye(3).tolist(), [0.0, 0.0, 0.0])
        entries = [[q[i] for i in range(self.n)], [q_s[i] for i in range(self.n)],
                   [q_ss[i] for i in range(self.n)]]

        def put(dofs, ang):
            ang_s = ca.jtimes(ang, q, q_s)
            ang_ss = ca.jtimes(ang_s, ca.vertcat(q, q_s), ca.vertcat(q_s, q_ss))
            for k, d in enumerate(dofs):
                entries[0][d], entries[1][d], entries[2][d] = ang[k], ang_s[k], ang_ss[k]

        for contact, chain in setup.closed_legs:
            target = setup.contact_placements[contact]
            Rp, pp = parent_placement(tree, chain, base, q)
            put(chain.dofs, leg_angles(chain, Rp, pp, ca.DM(target.rotation), ca.DM(target.translation)))
        for name, chain, guess in setup.closed_arms:
            # the second hand's target: where it holds the object on the first hand, in the
            # arm's parent frame (it depends on the first arm's joints only)
            gid = self.robot.grasps[name].object_frame_id
            Rt, pt = placement_below(tree, chain.parent, gid, q)
            ang = arm_angles(chain, ca.DM.eye(3), ca.DM.zeros(3), Rt, pt, q[chain.free], q[guess])
            put(chain.driven, ca.vertcat(*[ang[k] for k in range(7) if k != 2]))
        return tuple(ca.vertcat(*e) for e in entries)

    # ---- layout of z -------------------------------------------------------------------------
    @property
    def floating(self) -> bool:
        return self.robot.floating_base

    @property
    def n_z(self) -> int:
        return self.z.numel()

    @cached_property
    def qd(self):
        return self.q_s / self.T

    @cached_property
    def qdd(self):
        return self.q_ss / self.T ** 2

    # ---- base and dynamics ---------------------------------------------------------------------
    @cached_property
    def base(self):
        """(base_M, base_v, base_a, bMf): the free-flyer state that holds the support still."""
        if not self.floating:
            return None, None, None, None
        fid = self.robot.contacts[self.setup.support].frame_id
        return dyn.support_base_state(self.tree, fid, _se3(self.setup.support_placement),
                                      self.q, self.qd, self.qdd, with_frame_in_base=True)

    def _fext(self):
        """frame id -> wrench in that frame: extra contacts, and each grasp's pair (the object on
        the second hand, and its opposite where that hand holds the object)."""
        out = {}
        for c in self.w:
            grasp = self.robot.grasps.get(c)
            if grasp is None:
                out[self.robot.contacts[c].frame_id] = self.wrench(c)
            else:
                out[grasp.frame_id] = self.wrench(c)
                out[grasp.object_frame_id] = -self.wrench(c)
        return out

    @cached_property
    def dynamics(self):
        """(tau_m (n,), support wrench (6,) or None): eq. 3 with the support wrench from the base rows."""
        base_M, base_v, base_a, bMf = self.base
        tau = dyn.rnea_from_base(self.tree, base_M, base_v, base_a, self.q, self.qd, self.qdd,
                                 fext=self._fext() or None)
        if not self.floating:
            return tau, None
        fid = self.robot.contacts[self.setup.support].frame_id
        f_s = dyn.support_wrench(self.tree, fid, bMf, tau[:6])
        q_full = ca.vertcat(ca.DM.zeros(7), self.q)
        jt = dyn.frame_jacobian_transpose_times(self.tree, q_full, fid, f_s)
        return tau[6:] - jt[6:], f_s

    @cached_property
    def y_expr(self):
        """The dynamics outputs as expressions of z (what `y` stands for when split)."""
        tau_m, f_s = self.dynamics
        return tau_m if f_s is None else ca.vertcat(tau_m, f_s)

    @property
    def tau_m(self):
        """Joint torques of the rigid-body dynamics (before friction), (n,)."""
        if self.split:
            return self.y[: self.n]
        return self.dynamics[0]

    @property
    def support_wrench(self):
        if not self.floating:
            return None
        if self.split:
            return self.y[self.n:]
        return self.dynamics[1]

    @cached_property
    def friction(self):
        act = self.robot.actuators
        return self.friction_scale * (2.0 * ca.DM(act.u_d) / np.pi * ca.atan(self.c_r * self.qd)
                                      + ca.DM(act.u_v) * self.qd)

    @cached_property
    def u(self):
        """Actuator torque u = u_m + friction (eq. 4), (n,)."""
        return self.tau_m + self.friction

    def wrench(self, contact: str):
        """Ground-on-robot wrench of a contact, in its frame (6,)."""
        if contact == self.setup.support:
            return self.support_wrench
        return self.setup.wrench_scale * self.w[contact]

    # ---- kinematics ------------------------------------------------------------------------------
    def frame_placement(self, frame_id: int):
        """World (R 3x3 SX, p 3 SX) of a frame."""
        key = ("M", frame_id)
        if key not in self._memo:
            self._memo[key] = dyn.frame_placement_from_base(self.tree, self.base[0], self.q, frame_id)
        return self._memo[key]

    def frame_velocity_world(self, frame_id: int):
        """Twist (6,) of a frame in world-aligned axes: linear velocity of its origin first."""
        key = ("V", frame_id)
        if key not in self._memo:
            self._memo[key] = dyn.frame_velocity_from_base(
                self.tree, self.base[0], self.base[1], self.q, self.qd, frame_id,
                reference="world_aligned")
        return self._memo[key]

    @cached_property
    def com(self):
        return dyn.center_of_mass_from_base(self.tree, self.base[0], self.q)

    @cached_property
    def _memo(self) -> dict:
        return {}
