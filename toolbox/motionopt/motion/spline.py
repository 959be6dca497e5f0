"""Clamped uniform B-splines on s in [0, 1]: the motion parameterisation of the direct method (eq. 2).

A joint trajectory is q(s) = sum_i B_i(s) c_i with s = t / T. Values and derivatives at any s are
linear in the coefficients, so the optimizer precomputes basis matrices once per grid. Clamping makes
q(0) = c_0 and q(1) = c_{n-1}; the first derivative's coefficients are differences of c, which is
what bounds velocities by the convex-hull property.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class BSpline:
    """Clamped B-spline basis of `degree` with `n` coefficients and uniform interior knots on [0, 1]."""

    degree: int
    n: int

    def __post_init__(self):
        if self.degree < 1:
            raise ValueError("B-spline degree must be >= 1")
        if self.n <= self.degree:
            raise ValueError(f"{self.n} coefficients cannot carry a degree-{self.degree} spline (need > degree)")

    @cached_property
    def knots(self) -> np.ndarray:
        p, n = self.degree, self.n
        interior = np.linspace(0.0, 1.0, n - p + 1)[1:-1]
        return np.concatenate([np.zeros(p + 1), interior, np.ones(p + 1)])

    def _span(self, s: float) -> int:
        """Index k with knots[k] <= s < knots[k+1] (last non-empty span at s = 1)."""
        k = int(np.searchsorted(self.knots, s, side="right") - 1)
        return min(max(k, self.degree), self.n - 1)

    def basis(self, s: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Matrix (len(s), n) of the basis functions' `derivative`-th derivative in s at the points s."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if np.any(s < -1e-12) or np.any(s > 1 + 1e-12):
            raise ValueError("B-spline evaluated outside [0, 1]")
        s = np.clip(s, 0.0, 1.0)
        out = np.zeros((len(s), self.n))
        for row, si in enumerate(s):
            out[row] = self._basis_row(si, derivative)
        return out

    def _basis_row(self, s: float, derivative: int) -> np.ndarray:
        # Cox-de Boor recursion for the non-zero bases of every degree up to p at s.
        p, t = self.degree, self.knots
        if derivative > p:
            return np.zeros(self.n)
        k = self._span(s)
        table = [np.array([1.0])]
        for d in range(1, p + 1):
            prev = table[-1]
            cur = np.zeros(d + 1)
            for j in range(d + 1):
                i = k - d + j  # function index
                val = 0.0
                if j >= 1:  # term with N_{i,d-1}, stored at prev[j-1]
                    den = t[i + d] - t[i]
                    if den > 0:
                        val += (s - t[i]) / den * prev[j - 1]
                if j <= d - 1:  # term with N_{i+1,d-1}, stored at prev[j]
                    den = t[i + d + 1] - t[i + 1]
                    if den > 0:
                        val += (t[i + d + 1] - s) / den * prev[j]
                cur[j] = val
            table.append(cur)
        # d^r/ds^r of the degree-p bases = D_r^T (degree p-r bases on the knots without r at each
        # end); those lower-degree values at s are the recursion's row `p - r`.
        low = p - derivative
        lowfun = np.zeros(self.n - derivative)
        for j, value in enumerate(table[low]):
            idx = k - low + j - derivative
            if 0 <= idx < len(lowfun):
                lowfun[idx] = value
        return lowfun @ self.derivative_matrix(derivative)

    def derivative_matrix(self, order: int = 1) -> np.ndarray:
        """Matrix D (n - order, n): coefficients of the `order`-th derivative spline are D @ c.

        The derivative of a degree-p spline is a degree-(p-1) spline on the knots without the first
        and last one, with coefficients p (c_{i+1} - c_i) / (t_{i+p+1} - t_{i+1}).
        """
        D = np.eye(self.n)
        p, t = self.degree, self.knots
        for r in range(order):
            deg = p - r
            m = self.n - r
            step = np.zeros((m - 1, m))
            for i in range(m - 1):
                den = t[i + r + deg + 1] - t[i + r + 1]
                if den > 0:
                    step[i, i] = -deg / den
                    step[i, i + 1] = deg / den
            D = step @ D
        return D

    def greville(self) -> np.ndarray:
        """Greville abscissae: where each coefficient 'sits'; used to start from a sampled guess."""
        p, t = self.degree, self.knots
        return np.array([t[i + 1:i + p + 1].mean() for i in range(self.n)])

    def fit(self, s: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Least-squares coefficients (n, ...) of a spline through `values` sampled at `s`."""
        B = self.basis(s)
        coef, *_ = np.linalg.lstsq(B, values, rcond=None)
        return coef
