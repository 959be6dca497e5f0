"""Trajectories the geometry rows are chosen or linearized along: full configurations by s in
[0, 1] (the straight-line guess, a solution), with the witnesses of body pairs along them.

Its own module so that the plane rows (`planes`) and the linearized rows (`constraint`) share it
without importing each other."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .collision_model import CollisionModel
from .distance import Witness, body_distances, body_witnesses

DEEP = 0.02             # m: a penetration deeper than this keeps an earlier side (Linearization)


@dataclass
class Linearization:
    """Full configurations of the trajectory the constraint is linearized about, by s in [0, 1]
    (`configuration(s)`), with the per-point constants computed once per s."""

    robot: object
    configuration: object          # s -> full Pinocchio configuration
    samples: int = 41              # points along s where the active set is screened
    previous: "Linearization | None" = None  # the trajectory linearized about before this one
    newcomers: frozenset = frozenset()  # pairs not constrained when `previous` was solved
    _witness: dict = field(default_factory=dict)

    def witnesses(self, cm: CollisionModel, s: float, pairs) -> dict:
        """Pair -> Witness at s. A pair that was not constrained in the solve this trajectory
        comes from (`newcomers`) and penetrates here by more than DEEP keeps the side of the
        latest earlier linearization where it was farther apart: a solve that ran an arm through
        a thigh before the pair was active would otherwise get the penetration's normal, which
        may push the arm on through (measured on the box lift: the wrists 17 cm inside the thighs
        after the first stage, then the next stage diverged). Pairs that were constrained take
        their new witness (falling back for them too let the kick's arm into the pelvis)."""
        key = (round(float(s), 9), tuple(pairs))
        if key not in self._witness:
            found = body_witnesses(cm, self.robot, self.configuration(s), pairs)
            if self.previous is not None:
                deep = [p for p, w in found.items() if w.distance < -DEEP and p in self.newcomers]
                if deep:
                    before = self.previous.witnesses(cm, s, deep)
                    found.update({p: _side_of(before[p], found[p]) for p in deep
                                  if before[p].distance > found[p].distance})
            self._witness[key] = found
        return self._witness[key]

    def min_distances(self, cm: CollisionModel) -> dict:
        """Body pair -> minimum hull distance over `samples` points along s (screened)."""
        out = {p: np.inf for p in cm.pairs}
        for s in np.linspace(0.0, 1.0, self.samples):
            for p, d in body_distances(cm, self.robot, self.configuration(s)).items():
                out[p] = min(out[p], d)
        return out


def _side_of(before: Witness, now: Witness) -> Witness:
    """`now` with the separating direction of `before` (fixed in body a's frame, turned with a to
    its placement now), so the row pushes b back to the side it came from."""
    Ra_then, Ra_now = before.rotations[0], now.rotations[0]
    normal = Ra_now @ (Ra_then.T @ before.normal)
    return Witness(now.distance, normal, now.on_a, now.on_b, now.rotations)


def default_linearization(ctx) -> Linearization:
    """The straight line between the initial and final postures (what solve.default_guess
    interpolates), base from the support contact."""
    q0, qf = ctx.initial_q, ctx.final_q
    robot = ctx.robot

    def configuration(s):
        return support_configuration(robot, ctx.setup, (1 - s) * q0[robot.q_index] + s * qf[robot.q_index])

    return Linearization(robot, configuration)


def support_configuration(robot, setup, qj) -> np.ndarray:
    """Full configuration of joint values qj with the base holding the support contact still
    (closing legs solved), or the fixed-base configuration."""
    from ..physics.numeric import close_chains, support_base_state

    qj = np.asarray(qj, float)
    if not robot.floating_base or setup.support is None:
        return robot.configuration(qj)
    zero = np.zeros_like(qj)
    qj, _, _ = close_chains(robot, setup, qj, zero, zero)
    fid = robot.contacts[setup.support].frame_id
    q, _, _ = support_base_state(robot, fid, setup.support_placement, qj, zero, zero)
    return q


def solution_linearization(problem, sol, previous: Linearization | None = None) -> Linearization:
    """The trajectory of a solution (joints by spline, base from the support, legs closed)."""
    robot, setup = problem.robot, problem.setup

    def configuration(s):
        q, _, _ = sol.joints(np.array([float(s) * sol.T]))
        return support_configuration(robot, setup, q[0])

    return Linearization(robot, configuration, previous=previous)
