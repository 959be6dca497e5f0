"""The `motion.phases` section: a contact sequence, each phase its contacts and its duration (a
number, or [min, max] with a free final time). The rules of this version (problem/phases.py,
docs/formulation.md section 4): one contact in every phase (the support of the floating base),
phase boundaries on knots of the spline, durations as fixed shares of the total time.
"""

from typing import Annotated, Union

from pydantic import Field, Tag, model_validator

from ..problem.phases import common_contacts, knot_message, off_knot, phase_bounds, phase_guess, time_bounds
from .values import Model, Name, Positive, _choice, _contacts_once, _is_number, _is_seq, field_error

PhaseDuration = Annotated[
    Union[Annotated[Positive, Tag("fixed")], Annotated[tuple[Positive, Positive], Tag("bounds")]],
    _choice({"fixed": _is_number, "bounds": _is_seq},
            "expected a duration in s, or [min, max] with motion.free_time: true"),
]


class Phase(Model):
    """One phase of a contact sequence: the contacts on the ground and how long it lasts."""

    contacts: Annotated[tuple[Name, ...], Field(min_length=1)]
    duration: PhaseDuration

    @model_validator(mode="after")
    def _check(self):
        _contacts_once(self.contacts)
        if isinstance(self.duration, tuple) and self.duration[0] >= self.duration[1]:
            raise field_error(("duration",), f"bounds not ordered: {self.duration[0]:g} >= "
                              f"{self.duration[1]:g} (expected [min, max] with min < max)")
        return self


def phases_problem(motion) -> None:
    """The rules of `motion.phases` within the motion section (a field_error at the first)."""
    phases = motion.phases
    if phases is None:
        return
    if motion.contacts:
        raise field_error(("phases",), "given with motion.contacts (expected one of them: contacts "
                          "for one set of supports, phases for a contact sequence)")
    if len(phases) < 2:
        raise field_error(("phases",), f"{len(phases)} phase (expected two or more; one set of "
                          "supports is motion.contacts)")
    for k in range(1, len(phases)):
        if set(phases[k].contacts) == set(phases[k - 1].contacts):
            raise field_error(("phases", k, "contacts"), "the contacts of the phase before (expected "
                              "a change of contacts between consecutive phases)")
    plain = [{"contacts": list(p.contacts), "duration": p.duration} for p in phases]
    if not common_contacts(plain):
        raise field_error(("phases",), "no contact is in every phase (expected one, the support "
                          "the floating base follows for the whole motion: a limit of this version)")
    for k, p in enumerate(phases):
        if isinstance(p.duration, tuple) and not motion.free_time:
            raise field_error(("phases", k, "duration"), "[min, max] needs motion.free_time: true "
                              "(expected a duration in s)")
    total = sum(phase_guess(p.duration) for p in phases)
    if abs(total - motion.duration) > 1e-6 * max(1.0, total):
        raise field_error(("duration",), f"{motion.duration:g} s, but the phases last {total:g} s "
                          "(expected their sum: a [min, max] phase counts its middle)")
    if motion.free_time:
        lo, hi = time_bounds({"duration_bounds": motion.duration_bounds, "phases": plain,
                              "free_time": True})
        if not lo <= motion.duration <= hi:
            raise field_error(("phases",), f"the phases' [min, max] durations, as shares of the "
                              f"total, bound it to [{lo:g}, {hi:g}] s, which excludes the guess "
                              f"{motion.duration:g} s or is empty (expected compatible bounds)")


def phase_config_problems(config) -> None:
    """The rules of `motion.phases` across sections: boundaries on the spline's knots."""
    phases = config.motion.phases
    if phases is None:
        return
    disc = config.discretization
    bounds = phase_bounds([{"duration": p.duration} for p in phases])
    bad = off_knot(bounds, disc.degree, disc.coefficients)
    if bad is not None:
        k, s = bad
        raise field_error(("motion", "phases", k, "duration"), knot_message(k, s, disc.degree,
                                                                                 disc.coefficients))
