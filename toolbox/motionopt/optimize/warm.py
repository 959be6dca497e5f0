"""Warm starts: the decision vector of a problem from a finished point's solution.npz."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import UserError


def warm_start_x(problem, folder) -> tuple[np.ndarray | None, str | None]:
    """(x0 from the finished point `folder`'s solution.npz, None), or (None, why not): a missing,
    truncated or corrupt file, or one that does not fit this problem, means a cold start, never a
    failed point."""
    from ..motion.solution import Solution

    if not folder:
        return None, None
    try:
        return warm_x(problem, Solution.load(Path(folder) / "solution.npz")), None
    except UserError as exc:
        return None, str(exc)
    except (ValueError, IndexError, TypeError, np.linalg.LinAlgError) as exc:
        return None, f"{Path(folder) / 'solution.npz'}: does not fit this problem ({exc})"


def warm_x(problem, prev):
    """Decision vector of this problem closest to a previous solution (re-fitted if shapes differ)."""
    lay = problem.layout
    C = prev.coefficients
    if C.shape != (lay.n_coef, lay.n_joints) or prev.degree != problem.spline.degree:
        s = np.linspace(0, 1, 4 * max(lay.n_coef, C.shape[0]))
        q, _, _ = prev.joints(s * prev.T)
        C = problem.spline.fit(s, q)
    W = {}
    for c in lay.wrench_contacts:
        if c in prev.wrench_coefficients and prev.wrench_coefficients[c].shape[0] == lay.n_wrench_coef:
            W[c] = prev.wrench_coefficients[c]
    return lay.x_from(C, W, prev.T)
