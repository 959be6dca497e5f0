"""Contact sequences (`motion.phases`): which contacts hold the robot in which part of the motion.

A motion of several phases keeps one support for the whole motion (a contact present in every
phase: the floating base's dynamics are written relative to it) and the joints as one B-spline;
each other contact is an extra contact active in some phases. Its wrench spline keeps only the
coefficients whose basis lies inside its stance (the others are not variables: its wrench is
exactly zero outside and reaches zero C^(p-1) at lift-off and touch-down), which is why phase
boundaries must lie on knots of the spline. Phase durations are fixed shares of the total time T.

Light (no casadi, no pinocchio at import): the study schema checks phase lists with it.
"""

from __future__ import annotations

from dataclasses import dataclass

EPS = 1e-9  # s: points closer than this are one point (as optimize.nlp's groups)


@dataclass(frozen=True)
class ContactPhases:
    """bounds: 0 = s_0 < s_1 < ... < s_K = 1 (normalised time); contacts: each phase's contacts;
    support: the contact of every phase the base follows from."""

    bounds: tuple[float, ...]
    contacts: tuple[tuple[str, ...], ...]
    support: str

    @property
    def phased(self) -> tuple[str, ...]:
        """The contacts not in every phase, in order of first appearance."""
        out = []
        for phase in self.contacts:
            out += [c for c in phase if c not in out and not all(c in p for p in self.contacts)]
        return tuple(out)

    def stance(self, contact: str) -> tuple[tuple[float, float], ...]:
        """Closed s intervals where `contact` holds (consecutive phases merged)."""
        out: list[list[float]] = []
        for k, phase in enumerate(self.contacts):
            if contact in phase:
                lo, hi = self.bounds[k], self.bounds[k + 1]
                if out and abs(out[-1][1] - lo) < EPS:
                    out[-1][1] = hi
                else:
                    out.append([lo, hi])
        return tuple((lo, hi) for lo, hi in out)

    def swing(self, contact: str) -> tuple[tuple[float, float], ...]:
        """Closed s intervals where `contact` is off the ground."""
        out, s = [], 0.0
        for lo, hi in self.stance(contact):
            if lo > s + EPS:
                out.append((s, lo))
            s = hi
        if s < 1.0 - EPS:
            out.append((s, 1.0))
        return tuple(out)

    def switches(self, contact: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(lift-off instants, touch-down instants) of `contact`, inside (0, 1)."""
        stance = self.stance(contact)
        lifts = tuple(hi for _, hi in stance if hi < 1.0 - EPS)
        lands = tuple(lo for lo, _ in stance if lo > EPS)
        return lifts, lands

    def open_stance(self, contact: str) -> tuple[tuple[float, float], ...]:
        """Stance intervals without their switch instants (where the wrench is zero)."""
        shrink = 1e-7
        return tuple((lo + (shrink if lo > EPS else 0.0), hi - (shrink if hi < 1.0 - EPS else 0.0))
                     for lo, hi in self.stance(contact))

    def active(self, contact: str, s: float) -> bool:
        return in_window(s, self.stance(contact))

    def describe(self, T: float) -> dict:
        """JSON-able description (reference meta, summary): phases with their times [s]."""
        return {"support": self.support,
                "phases": [{"contacts": list(c), "start": self.bounds[k] * T, "end": self.bounds[k + 1] * T}
                           for k, c in enumerate(self.contacts)],
                "switches": {c: {"lift_off": [s * T for s in self.switches(c)[0]],
                                 "touch_down": [s * T for s in self.switches(c)[1]]} for c in self.phased}}


def in_window(s: float, window) -> bool:
    """s inside one of the closed intervals of `window` (to EPS)."""
    return any(lo - EPS <= s <= hi + EPS for lo, hi in window)


def phase_guess(duration) -> float:
    """A phase's duration in the guess: the number, or the middle of [min, max]."""
    if isinstance(duration, (list, tuple)):
        return 0.5 * (float(duration[0]) + float(duration[1]))
    return float(duration)


def phase_bounds(phases) -> tuple[float, ...]:
    """The phase boundaries in s: cumulative shares of the guess durations."""
    guesses = [phase_guess(p["duration"]) for p in phases]
    total, acc, out = sum(guesses), 0.0, [0.0]
    for g in guesses[:-1]:
        acc += g
        out.append(acc / total)
    return tuple(out) + (1.0,)


def common_contacts(phases) -> list:
    """Contacts in every phase, in the first phase's order."""
    return [c for c in phases[0]["contacts"] if all(c in p["contacts"] for p in phases)]


def off_knot(bounds, degree: int, n_coef: int):
    """(phase index, s) of the first boundary not on a knot of the spline, or None."""
    spans = n_coef - degree
    for k, s in enumerate(bounds[1:-1]):
        if abs(s * spans - round(s * spans)) > 1e-6:
            return k, s
    return None


def knot_message(k: int, s: float, degree: int, n_coef: int) -> str:
    spans = n_coef - degree
    return (f"the switch after phase {k} is at {s:.6g} of the motion, not on a knot of the "
            f"degree-{degree} spline of {n_coef} coefficients (knots at multiples of 1/{spans}): "
            "expected phase durations whose shares of the total are multiples of "
            f"1/{spans} (or discretization.coefficients = degree + the number of spans that fits)")


def contact_phases(motion: dict) -> ContactPhases | None:
    """The motion's phases from the resolved config (None: one set of supports, motion.contacts)."""
    phases = motion.get("phases")
    if not phases:
        return None
    return ContactPhases(bounds=phase_bounds(phases),
                         contacts=tuple(tuple(p["contacts"]) for p in phases),
                         support=common_contacts(phases)[0])


def motion_contact_list(motion: dict) -> list:
    """[support, extra...]: motion.contacts, or the support then the phased contacts."""
    ph = contact_phases(motion)
    if ph is None:
        return list(motion.get("contacts") or [])
    always = common_contacts(motion["phases"])
    return always + [c for c in ph.phased]


def time_bounds(motion: dict) -> tuple[float, float] | None:
    """motion.duration_bounds narrowed by each phase's [min, max] through its share (free time)."""
    given = motion.get("duration_bounds")
    phases = motion.get("phases")
    if not phases or not motion.get("free_time"):
        return tuple(float(b) for b in given) if given else None
    lo, hi = (float(b) for b in given) if given else (0.0, float("inf"))
    bounds = phase_bounds(phases)
    for k, p in enumerate(phases):
        if isinstance(p["duration"], (list, tuple)):
            share = bounds[k + 1] - bounds[k]
            lo, hi = max(lo, float(p["duration"][0]) / share), min(hi, float(p["duration"][1]) / share)
    return lo, hi


def zero_coefficients(phases: ContactPhases, contact: str, degree: int, n_coef: int) -> tuple[int, ...]:
    """Indices of the wrench coefficients of `contact` whose basis support is not inside its
    stance: fixed to zero (not variables), so its wrench is zero outside the stance."""
    if contact not in phases.phased:
        return ()
    import numpy as np

    spans = n_coef - degree
    knots = np.concatenate([np.zeros(degree + 1), np.arange(1, spans) / spans, np.ones(degree + 1)])
    stance = phases.stance(contact)
    return tuple(i for i in range(n_coef)
                 if not any(lo - EPS <= knots[i] and knots[i + degree + 1] <= hi + EPS
                            for lo, hi in stance))


def wrench_zero(setup, degree: int, n_coef: int) -> tuple[tuple[int, ...], ...]:
    """Per wrench of `setup` (extra contacts, then grasps): its coefficients fixed at zero."""
    if setup.phases is None:
        return ()
    return tuple(zero_coefficients(setup.phases, c, degree, n_coef) for c in setup.wrench_names)


def phase_placements(robot, phases: ContactPhases | None, placements: dict, level) -> dict:
    """Where each phased contact holds: its placement at the initial posture when it is on the
    ground from the start, else that placement levelled onto the ground by `level(placement,
    z_surf)` (`postures._level`: z = 0, flat, same x, y and heading): a contact that lands later
    lands where the initial posture has it above."""
    if phases is None:
        return placements
    out = dict(placements)
    for c in phases.phased:
        if not phases.active(c, 0.0):
            out[c] = level(placements[c], robot.contacts[c].sole.z_surf)
    return out
