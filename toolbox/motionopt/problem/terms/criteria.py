"""Criteria: energy (paper eq. 5), time, a body's speed at an instant, regularization, posture deviation."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..options import term_option
from .base import Endpoint, Integrand, Terms, TimeCost, _instants, _name, _vec3, criterion


@criterion("energy")
def _energy(spec, ctx, path, terms: Terms):
    """Eq. 5: sum R u^2 / K^2 + u qd; 'positive' counts no regenerated power (smooth max(0, .))."""
    act = ctx.robot.actuators
    R_over_K2 = ca.DM(act.R / act.K_em ** 2)
    power = term_option(spec, "power")
    eps = float(term_option(spec, "positive_smoothing"))

    def integrand(pt):
        joule = ca.dot(R_over_K2, pt.u ** 2)
        mech = pt.u * pt.qd
        if power == "positive":
            mech = 0.5 * (mech + ca.sqrt(mech ** 2 + eps ** 2))
        return joule + ca.sum1(mech)

    terms.integrands.append(Integrand(_name(spec), integrand, float(term_option(spec, "weight"))))


@criterion("time")
def _time(spec, ctx, path, terms):
    terms.time_costs.append(TimeCost(_name(spec), float(term_option(spec, "weight"))))


@criterion("body_speed")
def _body_speed(spec, ctx, path, terms):
    """Maximise the speed of a body along a direction at an instant (a negative cost)."""
    fid = ctx.frame(spec["frame"], path + ("frame",))
    n = _vec3(spec, "direction", path)
    n = n / np.linalg.norm(n)
    for s in _instants(spec, path):
        terms.endpoints.append(Endpoint(_name(spec), s, lambda pt, fid=fid, n=n:
                                        -ca.dot(ca.DM(n), pt.frame_velocity_world(fid)[:3]),
                                        float(term_option(spec, "weight"))))


@criterion("regularization")
def _regularization(spec, ctx, path, terms):
    """Small smoothness term: integral of |q_ss|^2 ds (scale-free in time)."""
    terms.integrands.append(Integrand(_name(spec), lambda pt: ca.sumsqr(pt.q_ss),
                                      float(term_option(spec, "weight")), per_time=False))


@criterion("posture_deviation")
def _posture_deviation(spec, ctx, path, terms):
    """Squared distance of the joints to a posture, integrated over s (static posture solver)."""
    q_ref = ca.DM(ctx.posture_joints(spec.get("posture"), path + ("posture",)))
    terms.integrands.append(Integrand(_name(spec), lambda pt: ca.sumsqr(pt.q - q_ref),
                                      float(term_option(spec, "weight")), per_time=False))
