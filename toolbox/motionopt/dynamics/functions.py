"""Named CasADi Functions of one robot, built once per process from SX and shared.

`SymbolicModel.for_robot(robot)` returns the same object for the same robot definition (source
folder, URDF, locked joints, contacts), so every stage maps the same Functions over its time points
(`fun.map(N, "serial" | "thread")`) instead of rebuilding graphs. Input/output names are those of
the docstrings; shapes follow `rnea` (q (nq,), v/a (nv,), qj/vj/aj (n_dof,), wrenches (6,)).
"""

from __future__ import annotations

import re
import threading

from . import rnea as dyn
from .tangent import integrate_jacobian
from .tree import KinematicTree

_LOCK = threading.Lock()
_MODELS: dict = {}


def _robot_key(robot) -> tuple:
    return (str(robot.source), str(robot.urdf), bool(robot.floating_base),
            tuple(sorted(robot.locked_joints.items())),
            tuple(sorted((c.name, c.frame) for c in robot.contacts.values())))


def function_name(*parts: str) -> str:
    """A valid casadi Function name from free text (letters, digits, single underscores)."""
    name = re.sub(r"[^A-Za-z0-9]+", "_", "_".join(parts)).strip("_")
    name = re.sub(r"_+", "_", name)
    return name if name[:1].isalpha() else "f_" + name


class SymbolicModel:
    """CasADi Functions of one robot's dynamics (SX, expanded), each built on first use."""

    def __init__(self, robot):
        import casadi

        self.robot = robot
        self.tree = KinematicTree.from_model(robot.model)
        self.contacts = tuple(robot.contacts)  # contact names, in the robot file's order
        t = self.tree
        self._q = casadi.SX.sym("q", t.nq)
        self._v = casadi.SX.sym("v", t.nv)
        self._a = casadi.SX.sym("a", t.nv)
        self._qj = casadi.SX.sym("qj", t.n_dof)
        self._vj = casadi.SX.sym("vj", t.n_dof)
        self._aj = casadi.SX.sym("aj", t.n_dof)
        self._cache: dict = {}
        self._lock = threading.RLock()

    @classmethod
    def for_robot(cls, robot) -> "SymbolicModel":
        """The shared SymbolicModel of a loaded `RobotModel`."""
        key = _robot_key(robot)
        with _LOCK:
            model = _MODELS.get(key)
            if model is None:
                model = _MODELS[key] = cls(robot)
            return model

    def _cached(self, key, build):
        with self._lock:
            if key not in self._cache:
                self._cache[key] = build()
            return self._cache[key]

    def _fext_symbols(self):
        import casadi

        return [casadi.SX.sym(f"f_{c}", 6) for c in self.contacts]

    def _fext(self, symbols):
        return {self.robot.contacts[c].frame_id: f for c, f in zip(self.contacts, symbols)}

    def _contact_frame(self, contact: str) -> int:
        if contact not in self.robot.contacts:
            from difflib import get_close_matches

            from ..core.errors import UserError

            hint = get_close_matches(contact, list(self.contacts), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise UserError(f"unknown contact '{contact}' for robot '{self.robot.name}'{extra}")
        return self.robot.contacts[contact].frame_id

    # -- inverse dynamics ----------------------------------------------------------------------
    @property
    def rnea(self):
        """("q", "v", "a") -> ("tau"): Pinocchio's rnea, tau (nv,) [N m or N]."""
        def build():
            import casadi

            q, v, a = self._q, self._v, self._a
            return casadi.Function("rnea", [q, v, a], [dyn.rnea(self.tree, q, v, a)],
                                   ["q", "v", "a"], ["tau"])
        return self._cached("rnea", build)

    @property
    def rnea_fext(self):
        """("q", "v", "a", "f_<contact>"...) -> ("tau"): one wrench (6,) per contact, in the
        contact frame at its origin, applied by the environment."""
        def build():
            import casadi

            q, v, a = self._q, self._v, self._a
            fs = self._fext_symbols()
            tau = dyn.rnea(self.tree, q, v, a, fext=self._fext(fs))
            return casadi.Function("rnea_fext", [q, v, a, *fs], [tau],
                                   ["q", "v", "a", *[f"f_{c}" for c in self.contacts]], ["tau"])
        return self._cached("rnea_fext", build)

    @property
    def rnea_derivatives(self):
        """("q", "v", "a") -> ("dtau_dq", "dtau_dv", "dtau_da"), each (nv, nv), in the tangent
        space as pin.computeRNEADerivatives (dtau_da is the mass matrix)."""
        def build():
            import casadi

            q, v, a = self._q, self._v, self._a
            tau = self.rnea(q, v, a)
            t = self.tree
            J = casadi.jacobian(tau, casadi.vertcat(q, v, a))
            dq = casadi.mtimes(J[:, :t.nq], integrate_jacobian(t, q))
            return casadi.Function("rnea_derivatives", [q, v, a],
                                   [dq, J[:, t.nq:t.nq + t.nv], J[:, t.nq + t.nv:]],
                                   ["q", "v", "a"], ["dtau_dq", "dtau_dv", "dtau_da"],
                                   {"cse": True})
        return self._cached("rnea_derivatives", build)

    @property
    def rnea_base(self):
        """("R", "p", "v", "a", "qj", "vj", "aj", "f_<contact>"...) -> ("tau"): inverse dynamics
        with the base pose (R (3, 3), p (3,)), local twist v (6,) and acceleration a (6,) given."""
        def build():
            import casadi

            R, p = casadi.SX.sym("R", 3, 3), casadi.SX.sym("p", 3)
            bv, ba = casadi.SX.sym("v", 6), casadi.SX.sym("a", 6)
            fs = self._fext_symbols()
            tau = dyn.rnea_from_base(self.tree, (R, p), bv, ba, self._qj, self._vj, self._aj,
                                     fext=self._fext(fs))
            return casadi.Function(
                "rnea_base", [R, p, bv, ba, self._qj, self._vj, self._aj, *fs], [tau],
                ["R", "p", "v", "a", "qj", "vj", "aj", *[f"f_{c}" for c in self.contacts]], ["tau"])
        return self._cached("rnea_base", build)

    # -- kinematics ------------------------------------------------------------------------------
    def frame_placement(self, frame: str):
        """("q") -> ("R", "p"): world placement of `frame` (a frame name)."""
        fid = self.robot.frame_id(frame)

        def build():
            import casadi

            R, p = dyn.frame_placement(self.tree, self._q, fid)
            return casadi.Function(function_name("frame_placement", frame), [self._q], [R, p],
                                   ["q"], ["R", "p"])
        return self._cached(("frame_placement", fid), build)

    def frame_velocity(self, frame: str, reference: str = "local"):
        """("q", "v") -> ("twist"): frame twist (6,), reference 'local' or 'world_aligned'."""
        fid = self.robot.frame_id(frame)

        def build():
            import casadi

            twist = dyn.frame_velocity(self.tree, self._q, self._v, fid, reference)
            return casadi.Function(function_name("frame_velocity", reference, frame),
                                   [self._q, self._v], [twist], ["q", "v"], ["twist"])
        return self._cached(("frame_velocity", fid, reference), build)

    def frame_acceleration(self, frame: str, reference: str = "local"):
        """("q", "v", "a") -> ("acc"): spatial acceleration (6,) of the frame, no gravity."""
        fid = self.robot.frame_id(frame)

        def build():
            import casadi

            acc = dyn.frame_acceleration(self.tree, self._q, self._v, self._a, fid, reference)
            return casadi.Function(function_name("frame_acceleration", reference, frame),
                                   [self._q, self._v, self._a], [acc], ["q", "v", "a"], ["acc"])
        return self._cached(("frame_acceleration", fid, reference), build)

    @property
    def com(self):
        """("q") -> ("com"): centre of mass (3,) [m] in the world."""
        def build():
            import casadi

            return casadi.Function("com", [self._q], [dyn.center_of_mass(self.tree, self._q)],
                                   ["q"], ["com"])
        return self._cached("com", build)

    # -- floating base from a support contact ----------------------------------------------------
    def support_base(self, contact: str):
        """("R_f", "p_f", "qj", "vj", "aj") -> ("R", "p", "v", "a", "R_bf", "p_bf").

        The base pose, local twist and spatial acceleration that hold the contact's frame still at
        world placement (R_f, p_f), and the frame's placement in the base (R_bf, p_bf).
        """
        fid = self._contact_frame(contact)

        def build():
            import casadi

            Rf, pf = casadi.SX.sym("R_f", 3, 3), casadi.SX.sym("p_f", 3)
            (R, p), bv, ba, (Rbf, pbf) = dyn.support_base_state(
                self.tree, fid, (Rf, pf), self._qj, self._vj, self._aj, with_frame_in_base=True)
            return casadi.Function(function_name("support_base", contact),
                                   [Rf, pf, self._qj, self._vj, self._aj], [R, p, bv, ba, Rbf, pbf],
                                   ["R_f", "p_f", "qj", "vj", "aj"],
                                   ["R", "p", "v", "a", "R_bf", "p_bf"])
        return self._cached(("support_base", contact), build)

    def support_wrench(self, contact: str):
        """("R_bf", "p_bf", "tau_base") -> ("f"): the contact wrench (6,), in its frame, that
        balances the 6 base rows tau_base of the inverse dynamics."""
        fid = self._contact_frame(contact)

        def build():
            import casadi

            Rbf, pbf = casadi.SX.sym("R_bf", 3, 3), casadi.SX.sym("p_bf", 3)
            tb = casadi.SX.sym("tau_base", 6)
            f = dyn.support_wrench(self.tree, fid, (Rbf, pbf), tb)
            return casadi.Function(function_name("support_wrench", contact), [Rbf, pbf, tb], [f],
                                   ["R_bf", "p_bf", "tau_base"], ["f"])
        return self._cached(("support_wrench", contact), build)
