"""Resample a `Reference` on a uniform time grid, with the same interpolation rules as the FMUs.

Linear, or cubic Hermite whose slopes are the reference's own derivative signals where it has them
(q from qd, qd from qdd) and finite differences elsewhere (`numpy.gradient`, edge_order=1). The
base quaternion is interpolated per component and renormalised.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..core.errors import UserError


def hermite_slopes(t: np.ndarray, y: np.ndarray, derivative: np.ndarray | None = None) -> np.ndarray:
    """Slopes dy/dt at the samples, shape of `y` ((N,) or (N, m)): `derivative` if given, else
    finite differences."""
    if derivative is not None:
        return np.asarray(derivative, dtype=float)
    if len(t) < 2:
        return np.zeros_like(y, dtype=float)
    return np.gradient(y, t, axis=0, edge_order=1)


def interpolate(t: np.ndarray, y: np.ndarray, t_new: np.ndarray, kind: str = "linear",
                slopes: np.ndarray | None = None) -> np.ndarray:
    """Values of the samples (t, y) at `t_new` (clamped to [t[0], t[-1]]), y of shape (N,) or
    (N, m). kind: "linear" or "hermite" (slopes from `hermite_slopes` when not given)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    tq = np.clip(np.asarray(t_new, dtype=float), t[0], t[-1])
    if len(t) == 1:
        return np.repeat(y[:1], len(tq), axis=0)
    k = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    h = t[k + 1] - t[k]
    s = (tq - t[k]) / h
    if y.ndim == 2:
        s, h = s[:, None], h[:, None]
    y0, y1 = y[k], y[k + 1]
    if kind == "linear":
        return y0 + s * (y1 - y0)
    m = hermite_slopes(t, y) if slopes is None else np.asarray(slopes, dtype=float)
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * m[k]
            + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * m[k + 1])


def resample(reference, rate: float, interpolation: str = "hermite"):
    """A new Reference at `rate` Hz (the input is unchanged): rows at t_0 + k / rate exactly, the
    reference's end as the last row (`reference.controller_times`).

    meta gains "export_rate_hz", "grid" (`reference.grid_description`) and "resampled_from_samples".
    """
    from ..motion.reference import controller_times, grid_description

    try:
        rate = float(rate)
    except (TypeError, ValueError):
        raise UserError(f"rate must be a number of Hz, not {rate!r}", field="rate") from None
    if not np.isfinite(rate) or rate <= 0:
        raise UserError(f"rate must be a positive number of Hz, not {rate!r}", field="rate")
    t = reference.t
    from ..core.limits import LIMITS, human_bytes

    samples, cap = (float(t[-1]) - float(t[0])) * rate + 1, LIMITS["samples"].value()
    if samples > cap:  # checked before the grid is allocated
        raise UserError(f"{rate:g} Hz over {reference.duration:g} s is {samples:.3g} samples, more than "
                        f"the limit of {cap} (about {human_bytes(samples * 8.0 * reference.q.shape[1] * 8)}"
                        f" of memory; {LIMITS['samples'].hint()})", field="rate")
    t_new, at = controller_times(float(t[0]), float(t[-1]), rate)
    grid = grid_description(t_new, float(t[-1]), rate)
    if len(t) > 1 and grid["rows_on_grid"] < 2:
        raise UserError(f"rate {rate:g} Hz gives a single sample over {reference.duration:g} s "
                        "(its period is longer than the motion)", field="rate")

    def lerp(y, slopes=None):
        return interpolate(t, y, at, interpolation, slopes)

    def slope(y, dy=None):
        return hermite_slopes(t, y, dy) if interpolation == "hermite" else None

    q = lerp(reference.q, slope(reference.q, reference.qd))
    qd = lerp(reference.qd, slope(reference.qd, reference.qdd))
    pose = lerp(reference.base_pose)
    norm = np.linalg.norm(pose[:, 3:], axis=1, keepdims=True)
    pose[:, 3:] /= np.where(norm > 0, norm, 1.0)
    return replace(
        reference, t=t_new, q=q, qd=qd, qdd=lerp(reference.qdd), base_pose=pose,
        base_twist=lerp(reference.base_twist), base_acc=lerp(reference.base_acc),
        tau=lerp(reference.tau), tau_friction=lerp(reference.tau_friction),
        com=lerp(reference.com), zmp=lerp(reference.zmp),
        wrenches={k: lerp(v) for k, v in reference.wrenches.items()},
        cop={k: lerp(v) for k, v in reference.cop.items()},
        grasp={k: lerp(v) for k, v in reference.grasp.items()},
        meta={**reference.meta, "export_rate_hz": rate, "grid": grid,
              "resampled_from_samples": len(t)},
    )
