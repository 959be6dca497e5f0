"""The sizes a study point asks for (time grids, coefficients, samples), against `motionopt.core.limits`.

Checked when the study loads, before anything is built: `integration_points: 100000000` or
`post.rate: 1e12` would otherwise allocate gigabytes to terabytes after the solve and end in an
empty "MemoryError". Each message says the limit, a memory estimate for the study's robot and the
variable that raises the limit. The estimates are orders of magnitude, from measurements on
mini_biped (the per-point derivative blocks of optimize.nlp are n_local^2 doubles, n_local =
(degree + 1) x joints + 1: 24 kB a point for 13 joints, measured 23 kB).
"""

from __future__ import annotations

from ..core.limits import LIMITS, human_bytes

DEFAULT_JOINTS = 30  # when the robot file cannot be read here (its own loader reports why)


def robot_joints(robot: str) -> int:
    """Actuated joints of a robot from its robot.yaml alone (its `joints` table), no Pinocchio."""
    try:
        from ..model.loader import resolve_robot_dir
        from ..core.yamlio import load_yaml

        doc = load_yaml(resolve_robot_dir(robot) / "robot.yaml", what="robot file")
        joints = doc.data.get("joints") if isinstance(doc.data, dict) else None
        return len(joints) if isinstance(joints, dict) and joints else DEFAULT_JOINTS
    except Exception:  # noqa: BLE001 - only an estimate; the robot loader reports real problems
        return DEFAULT_JOINTS


def size_problems(config, n_joints: int) -> list[tuple[tuple, str]]:
    """(field path, message) for every size of one validated point beyond its limit."""
    out = []
    disc = config.discretization
    n_local = (disc.degree + 1) * n_joints + 1
    robot = f"{n_joints} joints"

    def over(path, value, name, noun, bytes_each):
        cap = LIMITS[name].value()
        if value > cap:
            out.append((path, f"{value} {noun} is more than the limit of {cap} (about "
                              f"{human_bytes(value * bytes_each)} of memory for {robot}; {LIMITS[name].hint()})"))

    per_point = 8.0 * n_local * n_local
    over(("discretization", "integration_points"), disc.integration_points, "integration_points",
         "integration points", per_point)
    over(("discretization", "constraint_points"), disc.constraint_points, "constraint_points",
         "constraint points", per_point)
    # per coefficient: its Hessian band (n_joints x n_local) and its basis columns at every point
    over(("discretization", "coefficients"), disc.coefficients, "coefficients", "coefficients",
         8.0 * (n_joints * n_local + 3 * (disc.integration_points + disc.constraint_points)))
    dense = disc.dense_factor * disc.constraint_points
    over(("discretization", "dense_factor"), dense, "dense_points",
         f"dense points ({disc.dense_factor} x {disc.constraint_points} constraint points)",
         8.0 * 50 * n_joints)

    instants, first = 0, None
    for kind in ("criteria", "constraints"):
        for i, term in enumerate(getattr(config, kind)):
            at = getattr(term, "at", None)
            if at is None:
                continue
            instants += len(at) if isinstance(at, tuple) else 1
            if instants > LIMITS["instants"].value() and first is None:
                first = (kind, i, "at")
    if first is not None:
        over(first, instants, "instants", "instants of criteria and constraints", per_point)

    post = config.post
    if post.enabled:
        m = config.motion
        longest = m.duration_bounds[1] if m.free_time and m.duration_bounds else m.duration
        copies = 1.0 + (1.0 / post.retime_factor if post.retime_factor else 0.0)
        samples = post.rate * longest * copies
        cap = LIMITS["samples"].value()
        if samples > cap:
            retimed = " with its retimed copy" if post.retime_factor else ""
            # located at what made it large: the rate when set, else the retime factor or duration
            if post.rate * longest > cap and "rate" in post.model_fields_set:
                path = ("post", "rate")
            elif post.rate * longest <= cap:
                path = ("post", "retime_factor")
            else:
                path = ("motion", "duration_bounds" if m.free_time and m.duration_bounds else "duration")
            out.append((path, f"{post.rate:g} Hz over up to {longest:g} s{retimed} is "
                        f"{samples:.3g} reference samples, more than the limit of {cap} (about "
                        f"{human_bytes(samples * 8.0 * 4 * (5 * n_joints + 40))} of memory for {robot}; "
                        f"{LIMITS['samples'].hint()})"))
    sim = getattr(config, "simulate", None)
    if sim is not None and sim.enabled:
        out += _simulation_problems(config, sim, n_joints)
    return out


def _simulation_problems(config, sim, n_joints: int) -> list[tuple[tuple, str]]:
    """The simulate stage's clock and recorded samples (a plant_step of 1e-12 s or a control_rate
    of 1e-6 Hz would never end, a record_rate of 1e12 Hz would not fit in memory); the clock's
    rules are the stage's own (simulate.options.span_problems)."""
    from ..simulate.options import span_problems

    m = config.motion
    bounded = m.free_time and m.duration_bounds
    shortest, longest = m.duration_bounds if bounded else (m.duration, m.duration)
    span = sim.settle + longest + sim.hold

    def culprit(key):  # the value the user set that makes it large: the rate, else settle/hold/duration
        if key in sim.model_fields_set:
            return ("simulate", key)
        given = [k for k in ("settle", "hold") if k in sim.model_fields_set]
        if given:
            return ("simulate", max(given, key=lambda k: getattr(sim, k)))
        return ("motion", "duration_bounds" if bounded else "duration")

    out = [(culprit(key), message) for key, message in
           span_problems(sim.plant_step, sim.control_rate, sim.settle + shortest + sim.hold, span)]
    rate = sim.record_rate or sim.control_rate
    samples, cap = span * rate, LIMITS["samples"].value()
    if samples > cap:
        out.append((culprit("record_rate" if sim.record_rate else "control_rate"),
                    f"{rate:g} Hz over {span:g} s is {samples:.3g} recorded samples, more than the limit "
                    f"of {cap} (about {human_bytes(samples * 8.0 * 4 * (5 * n_joints + 40))} of memory "
                    f"for {n_joints} joints; {LIMITS['samples'].hint()})"))
    return out
