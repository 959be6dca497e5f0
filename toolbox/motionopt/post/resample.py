"""The joint path of a sampled reference as a smooth curve, and time warps of it.

A `Reference` carries q, qd and qdd at every sample. `HermitePath` joins consecutive samples by
the quintic that matches position, velocity and acceleration at both ends, so the curve is C2,
reproduces the samples exactly (q(t_k) = q_k, q'(t_k) = qd_k, q''(t_k) = qdd_k) and needs no
global solve. With the path parameter s equal to the reference's own time (shifted to start at 0),
the optimized timing is the path velocity sd = 1 everywhere.

`HermitePath` follows toppra's geometric-path protocol (`path(s, order)`, `dof`, `path_interval`),
so the toppra check uses it directly, and `warp` turns any timing law s(t) back into joint
trajectories: q = Q(s), qd = Q'(s) sd, qdd = Q''(s) sd^2 + Q'(s) sdd.
"""

from __future__ import annotations

import numpy as np

# Quintic Hermite basis on tau in [0, 1]: p(tau) = sum_i coeff[i] * tau^i, with the six
# boundary values (p0, h v0, h^2 a0, p1, h v1, h^2 a1) mapped to coefficients by _BASIS.
_POWERS = np.arange(6)


def _basis_matrix() -> np.ndarray:
    rows = []
    for tau in (0.0, 1.0):
        rows.append([tau ** i for i in range(6)])
        rows.append([i * tau ** (i - 1) if i >= 1 else 0.0 for i in range(6)])
        rows.append([i * (i - 1) * tau ** (i - 2) if i >= 2 else 0.0 for i in range(6)])
    # Row order: p(0), p'(0), p''(0), p(1), p'(1), p''(1).
    return np.linalg.inv(np.array(rows))


_BASIS = _basis_matrix()  # (6 coefficients, 6 boundary values)


class HermitePath:
    """C2 quintic-Hermite curve through samples (s_k, q_k, dq_k, ddq_k).

    Parameters
    ----------
    s : array, shape (N,)
        Strictly increasing path positions (for a reference: its times minus the first time).
    q, dq, ddq : array, shape (N, n)
        Values, first and second derivatives with respect to s at the samples.
    """

    def __init__(self, s, q, dq, ddq):
        self.s = np.asarray(s, dtype=float)
        q = np.atleast_2d(np.asarray(q, dtype=float).T).T
        dq = np.atleast_2d(np.asarray(dq, dtype=float).T).T
        ddq = np.atleast_2d(np.asarray(ddq, dtype=float).T).T
        if self.s.ndim != 1 or len(self.s) < 2:
            raise ValueError("HermitePath needs at least two samples")
        if not np.all(np.diff(self.s) > 0):
            raise ValueError("HermitePath: s must be strictly increasing")
        if not (q.shape == dq.shape == ddq.shape and q.shape[0] == len(self.s)):
            raise ValueError(f"HermitePath: shapes {q.shape}, {dq.shape}, {ddq.shape} do not match "
                             f"{len(self.s)} samples")
        self.q, self.dq, self.ddq = q, dq, ddq
        h = np.diff(self.s)[:, None]
        # boundary values per segment: (N-1, 6, n)
        bv = np.stack([q[:-1], h * dq[:-1], h ** 2 * ddq[:-1],
                       q[1:], h * dq[1:], h ** 2 * ddq[1:]], axis=1)
        self._coeff = np.einsum("cb,kbn->kcn", _BASIS, bv)  # (N-1, 6, n) polynomial in tau
        self._h = h[:, 0]

    # ---- toppra geometric-path protocol ------------------------------------------------
    @property
    def dof(self) -> int:
        return self.q.shape[1]

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([self.s[0], self.s[-1]])

    @property
    def duration(self) -> float:
        return float(self.s[-1] - self.s[0])

    def __call__(self, s, order: int = 0) -> np.ndarray:
        """Derivative `order` (0..3) at path positions `s`: shape (len(s), dof), or (dof,) for a scalar."""
        if order not in (0, 1, 2, 3):
            raise ValueError(f"HermitePath: derivative order {order} not in 0..3")
        scalar = np.ndim(s) == 0
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self._h) - 1)
        h = self._h[k]
        tau = (s - self.s[k]) / h
        c = self._coeff[k]  # (m, 6, n)
        # d^order/dtau^order of sum c_i tau^i, then chain rule 1/h^order.
        i = _POWERS
        fall = np.ones(6)
        for j in range(order):
            fall = fall * np.clip(i - j, 0, None)
        expo = np.clip(i - order, 0, None)
        w = fall[None, :] * tau[:, None] ** expo[None, :]  # (m, 6)
        out = np.einsum("mc,mcn->mn", w, c) / h[:, None] ** order
        return out[0] if scalar else out

    def eval(self, s):
        return self(s, 0)

    def evald(self, s):
        return self(s, 1)

    def evaldd(self, s):
        return self(s, 2)


def path_of(reference) -> HermitePath:
    """The joint path of a reference with s = t - t[0] (optimized timing: sd = 1)."""
    return HermitePath(reference.t - reference.t[0], reference.q, reference.qd, reference.qdd)


def sample_period(t: np.ndarray) -> float:
    """Controller period of a sampled time grid [s].

    A uniform grid (steps equal to 1e-9 relative) gives duration / steps, free of the rounding of
    individual differences (0.8 s in 160 steps is 0.005, not 0.005000000000000004); otherwise the
    median step.
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        raise ValueError("a time grid needs at least two samples")
    h = np.diff(t)
    mean = (t[-1] - t[0]) / (len(t) - 1)
    if np.all(np.abs(h - mean) <= 1e-9 * mean):
        return float(mean)
    return float(np.median(h))


def uniform_grid(duration: float, dt: float, *, rel_tol: float = 1e-9) -> tuple[np.ndarray, float]:
    """A grid 0, dt, ..., M dt covering `duration`, M = ceil(duration / dt).

    Returns (grid, M dt). A duration within `rel_tol` of a whole number of periods keeps that number
    (so 2.0 s at 200 Hz is 400 periods, not 401 from rounding noise); otherwise it is rounded *up*
    so the last sample is exactly the end of the path.
    """
    if duration <= 0 or dt <= 0:
        raise ValueError(f"uniform_grid: duration {duration} and period {dt} must be > 0")
    ratio = duration / dt
    m = int(round(ratio)) if abs(ratio - round(ratio)) <= rel_tol * max(1.0, ratio) else int(np.ceil(ratio))
    m = max(m, 1)
    return np.arange(m + 1) * dt, m * dt


def warp(path: HermitePath, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray):
    """Joint trajectories of the timing law s(t) (with sd, sdd) on `path`: (q, qd, qdd), each (M, n)."""
    s = np.clip(np.asarray(s, dtype=float), *path.path_interval)
    sd = np.asarray(sd, dtype=float)[:, None]
    sdd = np.asarray(sdd, dtype=float)[:, None]
    p1 = path(s, 1)
    return path(s, 0), p1 * sd, path(s, 2) * sd ** 2 + p1 * sdd


def const_accel_profile(gridpoints: np.ndarray, sd: np.ndarray):
    """Times of a path-velocity profile sd(s_i) with constant path acceleration between gridpoints.

    This is the parametrization toppra's `ParametrizeConstAccel` produces (toppra docs, "Using
    different parametrizers"): on [s_i, s_i+1] the path acceleration is u_i = (sd_i+1^2 - sd_i^2) /
    (2 (s_i+1 - s_i)), and the segment lasts 2 (s_i+1 - s_i) / (sd_i + sd_i+1). Returns (t_i, u_i):
    shapes (N+1,) and (N,). A segment with sd_i + sd_i+1 = 0 has infinite duration.
    """
    ss = np.asarray(gridpoints, dtype=float)
    sd = np.asarray(sd, dtype=float)
    ds = np.diff(ss)
    x = sd ** 2
    u = 0.5 * np.diff(x) / ds
    with np.errstate(divide="ignore"):
        dt = np.where(sd[:-1] + sd[1:] > 0, 2 * ds / np.maximum(sd[:-1] + sd[1:], 1e-300), np.inf)
    return np.concatenate([[0.0], np.cumsum(dt)]), u


def eval_const_accel(gridpoints, sd, times, u, t):
    """(s, sd, sdd) at times `t` of the constant-acceleration profile from `const_accel_profile`."""
    ss = np.asarray(gridpoints, dtype=float)
    t = np.asarray(t, dtype=float)
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(u) - 1)
    dt = t - times[i]
    sd_t = sd[i] + u[i] * dt
    s_t = ss[i] + sd[i] * dt + 0.5 * u[i] * dt ** 2
    return np.clip(s_t, ss[0], ss[-1]), np.maximum(sd_t, 0.0), u[i]
