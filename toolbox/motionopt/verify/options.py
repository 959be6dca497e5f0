"""The dense check's options as one value (`DenseCheck`): how fine its grid is and where it draws
the line, from the study's `discretization` (`dense_factor`, `refinement.tolerance`).

Why one record: the strategy's refinement rounds, the check and its announcement all need the
same grid; the formula lives here once (`DenseCheck.grid`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DenseCheck:
    factor: int        # dense points per constraint interval (discretization.dense_factor)
    tolerance: float   # relative violation above which a term fails (discretization.refinement.tolerance)

    def grid(self, n_con: int) -> np.ndarray:
        """s of the dense points: `factor` times the `n_con` constraint points' grid."""
        return np.linspace(0.0, 1.0, max(self.factor * (n_con - 1) + 1, 2))
