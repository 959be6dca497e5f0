"""The optimized motion sampled at controller rate: the `Reference` every later stage reads."""

from __future__ import annotations


def sample_reference(problem, sol, rate: float, meta: dict | None = None):
    """The optimized motion at controller rate, recomputed with Pinocchio numerics: rows at
    t_k = k / rate exactly, the end T as the last row (`reference.controller_times`: a grid row
    when T is within 1e-3 of a period of one, else a row at T); meta["grid"] says which.
    `problem`: the `MotionProblem` solved (its robot, contact setup and carried object)."""
    from ..motion.reference import controller_times, grid_description
    from .numeric import reference_from_joint_motion

    t, at = controller_times(0.0, sol.T, rate)
    q, qd, qdd = sol.joints(at)
    setup = problem.setup
    if setup.closed_legs or setup.closed_arms:
        from .numeric import close_chains

        for k in range(len(t)):
            q[k], qd[k], qdd[k] = close_chains(problem.robot, setup, q[k], qd[k], qdd[k])
    others = sol.wrenches(at)
    info = {"support": setup.support, "others": list(setup.extra_contacts), "rate": rate,
            "grid": grid_description(t, sol.T, rate),
            "friction": setup.friction, "c_r": setup.c_r if setup.friction else None, **(meta or {})}
    if problem.object is not None:
        info["object"] = problem.object
    if setup.phases is not None:  # a contact sequence: its phases and switch instants [s]
        info["contact_phases"] = setup.phases.describe(sol.T)
    return reference_from_joint_motion(problem.robot, t, q, qd, qdd, support=setup.support,
                                       support_placement=setup.support_placement,
                                       other_wrenches=others, friction=setup.friction,
                                       c_r=setup.c_r, meta=info)
