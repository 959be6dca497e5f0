"""The start of an optimization (`solver.guess`): the straight line between the postures
(`start.default_guess`), or a kinematic pre-solve from it.

`kinematic`: the same problem with only its kinematic rows (joint and speed limits, body targets,
half planes, self-collision planes, sole clearance, contact closures, CoM over the support) and a
smoothness criterion (the integral of |q_ss|^2), solved once; its joints and duration, with the
default guess's contact wrenches, start the friction continuation. Why: from the straight line
(for the kick a standing posture) IPOPT's first steps run bodies through each other while the
dynamics rows are far from holding, and a pair through each other costs tens of iterations to
undo (docs/performance.md, issue 19); the pre-solve's start meets the motion's targets and every
geometry row. Its rows need no dynamics, but its transcription still evaluates the per-point
dynamics Functions, so an iteration costs about what one of the full problem does. Not the
default (docs/performance.md, "A kinematic guess"): on the Talos kick `motionopt run` takes 489
iterations (the guess's 70 included) to 76.27 J with no refinement round, against 361 to
90.15 J and one round from the straight line, and post fails on the transition into its start
posture; the throw takes 541 iterations against 319.
"""

from __future__ import annotations

import dataclasses

# families whose rows need no torques or wrenches: the pre-solve keeps them
KINEMATIC_FAMILIES = frozenset({"body_position", "body_orientation", "body_velocity", "half_plane",
                                "self_collision", "ground_clearance", "contact_closure", "contact_switch",
                                "com_over_support"})


def kinematic_problem(problem):
    """`problem` with its kinematic rows only and the smoothness criterion."""
    import casadi as ca

    from ..problem.terms.base import Integrand

    smooth = Integrand("smoothness", lambda pt: ca.sumsqr(pt.q_ss), 1.0, per_time=False)
    terms = dataclasses.replace(problem.terms, integrands=[smooth], endpoints=[], time_costs=[],
                                blocks=[b for b in problem.terms.blocks if b.family in KINEMATIC_FAMILIES])
    return dataclasses.replace(problem, terms=terms)


def kinematic_guess(problem, s_con, run):
    """(x, outcome): the start from the kinematic pre-solve, `run(problem, s_con, label=...,
    own_cache=True)` one solve (the strategy's `Solves`, so that its iterations and time count;
    a function cache of its own: its per-point Functions have the full problem's names), or x
    None when it did not converge (the caller starts from the straight line)."""
    import numpy as np

    from .start import default_guess

    out = run(kinematic_problem(problem), s_con, label="[kinematic guess] ", own_cache=True)
    if not out.converged:
        return None, out
    lay = problem.layout
    x = np.array(default_guess(problem), float)  # its wrenches: the weight shared by the contacts
    x[:lay.n_joint_vars] = out.x[:lay.n_joint_vars]
    if lay.free_time:
        x[lay.time_index] = out.x[lay.time_index]
    return x, out
