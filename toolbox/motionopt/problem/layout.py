"""Decision variables of the direct method and their linear map to spline coefficients.

Joint coefficients C (n_coef, n_joints) are tied or fixed where the study says so: rest at the ends
(the first/last min(degree, rest_order) + 1 coefficients equal, so the first `rest_order`
derivatives vanish: 1 = zero velocity, 2 = zero velocity and acceleration), a given
initial or final posture (constants), a final posture equal to the initial one (tied), joints held
fixed (all constants). What remains free, plus the wrench coefficients of the extra contacts and the
final time when free, is the NLP vector x. Every per-point quantity is then linear in x. A contact
active in some phases only (problem/phases.py) has the wrench coefficients whose basis lies outside
its stance fixed to zero: they are not in x (`wrench_zero`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Layout:
    """x -> coefficients. vec(C) = P @ x[:n_free] + c0 (column-major over joints is NOT used:
    entry (i, j) of C is at index i * n_joints + j)."""

    n_coef: int
    n_joints: int
    P: np.ndarray          # (n_coef * n_joints, n_joint_vars) selection (0/1) matrix
    c0: np.ndarray         # (n_coef * n_joints,) constants
    n_joint_vars: int
    wrench_contacts: tuple[str, ...]
    n_wrench_coef: int
    free_time: bool
    var_names: tuple[str, ...]
    wrench_scale: float = 1.0  # N per unit of a wrench variable
    # per wrench contact: the coefficients fixed at zero (outside its stance phases), not in x
    wrench_zero: tuple[tuple[int, ...], ...] = ()

    def wrench_free(self, k: int) -> tuple[int, ...]:
        """The coefficients of wrench contact k that are variables."""
        zero = set(self.wrench_zero[k]) if self.wrench_zero else set()
        return tuple(i for i in range(self.n_wrench_coef) if i not in zero)

    @cached_property
    def _wrench_index(self) -> np.ndarray:
        """(contacts, n_wrench_coef, 6) x index of each wrench coefficient component (-1: zero)."""
        out = np.full((len(self.wrench_contacts), self.n_wrench_coef, 6), -1, int)
        start = self.n_joint_vars
        for k in range(len(self.wrench_contacts)):
            for i in self.wrench_free(k):
                out[k, i] = start + np.arange(6)
                start += 6
        return out

    def wrench_index(self, k: int, i: int, comp: int) -> int:
        """x index of component `comp` of coefficient i of wrench contact k, -1 if fixed at zero."""
        return int(self._wrench_index[k, i, comp])

    @property
    def n_wrench_vars(self) -> int:
        return 6 * sum(len(self.wrench_free(k)) for k in range(len(self.wrench_contacts)))

    @property
    def n_x(self) -> int:
        return self.n_joint_vars + self.n_wrench_vars + (1 if self.free_time else 0)

    @property
    def time_index(self) -> int | None:
        return self.n_x - 1 if self.free_time else None

    def wrench_slice(self, k: int) -> slice:
        """x entries of wrench contact k: its free coefficients, 6 components each."""
        start = self.n_joint_vars + 6 * sum(len(self.wrench_free(m)) for m in range(k))
        return slice(start, start + 6 * len(self.wrench_free(k)))

    def joint_coefficients(self, x: np.ndarray) -> np.ndarray:
        """(n_coef, n_joints) numeric coefficients from x."""
        return (self.P @ x[: self.n_joint_vars] + self.c0).reshape(self.n_coef, self.n_joints)

    def wrench_coefficients(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """contact -> (n_wrench_coef, 6) numeric coefficients from x."""
        out = {}
        for k, c in enumerate(self.wrench_contacts):
            W = np.zeros((self.n_wrench_coef, 6))
            W[list(self.wrench_free(k))] = x[self.wrench_slice(k)].reshape(-1, 6)
            out[c] = self.wrench_scale * W
        return out

    def x_from(self, C: np.ndarray, wrenches: dict[str, np.ndarray] | None = None,
               T: float | None = None) -> np.ndarray:
        """Decision vector closest (least squares) to the given coefficients (initial guesses)."""
        x = np.zeros(self.n_x)
        rhs = C.reshape(-1) - self.c0
        counts = self.P.sum(axis=0)
        x[: self.n_joint_vars] = (self.P.T @ rhs) / np.maximum(counts, 1)
        for k, c in enumerate(self.wrench_contacts):
            if wrenches and c in wrenches:
                W = np.asarray(wrenches[c]).reshape(self.n_wrench_coef, 6)[list(self.wrench_free(k))]
                x[self.wrench_slice(k)] = W.reshape(-1) / self.wrench_scale
        if self.free_time:
            x[-1] = T
        return x


def build_layout(
    n_coef: int,
    degree: int,
    joint_names: tuple[str, ...],
    *,
    initial: np.ndarray | None,
    final: np.ndarray | str | None,
    rest_start: bool,
    rest_end: bool,
    fixed: dict[int, float],
    wrench_contacts: tuple[str, ...] = (),
    n_wrench_coef: int = 0,
    free_time: bool = False,
    rest_order: int = 2,
    wrench_scale: float = 1.0,
    driven: dict[int, float] | None = None,
    wrench_zero: tuple[tuple[int, ...], ...] = (),
) -> Layout:
    """Tie and fix coefficients.

    initial: joint values held fixed at s = 0, or None when the initial posture is optimised.
    final: joint values held at s = 1, "initial" to end where it started, or None (free).
    fixed: joint index -> value held for the whole motion.
    driven: joint index -> placeholder value: joints computed from the others (a leg closing a
    contact), so no coefficient of theirs is a variable and no posture or rest tie applies.
    wrench_zero: per wrench contact, the coefficients fixed at zero (outside its stance).
    """
    driven = dict(driven or {})
    n_j = len(joint_names)
    ties = _Ties(n_coef * n_j)
    idx = lambda i, j: i * n_j + j  # noqa: E731
    _tie_rests_and_ends(ties, idx, n_coef, n_j, min(degree, rest_order) + 1, final, rest_start, rest_end,
                        driven)
    _fix_values(ties, idx, n_coef, n_j, initial, final, fixed, driven)
    reps, P, c0 = ties.projection()
    names = [f"c[{r // n_j}]:{joint_names[r % n_j]}" for r in reps]
    for k, c in enumerate(wrench_contacts):
        zero = set(wrench_zero[k]) if wrench_zero else set()
        names += [f"w[{i}]:{c}:{comp}" for i in range(n_wrench_coef) if i not in zero
                  for comp in ("fx", "fy", "fz", "mx", "my", "mz")]
    if free_time:
        names.append("T")
    return Layout(n_coef=n_coef, n_joints=n_j, P=P, c0=c0, n_joint_vars=len(reps),
                  wrench_contacts=tuple(wrench_contacts), n_wrench_coef=n_wrench_coef,
                  free_time=free_time, var_names=tuple(names), wrench_scale=float(wrench_scale),
                  wrench_zero=tuple(tuple(int(i) for i in z) for z in wrench_zero))


class _Ties:
    """Union-find over the coefficient entries (i, j) -> representative, with the constant each
    fixed representative holds: coefficients tied together are one variable, or one value."""

    def __init__(self, n: int):
        self.parent = list(range(n))
        self.const: dict[int, float] = {}

    def find(self, a):
        parent = self.parent
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def tie(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)

    def fix(self, a, value):
        r = self.find(a)
        if r in self.const and abs(self.const[r] - value) > 1e-12:
            raise ValueError("conflicting fixed values for tied coefficients")
        self.const[r] = float(value)

    def projection(self):
        """(free representatives, P, c0): coefficients = P @ x + c0 over the free ones."""
        n, const = len(self.parent), self.const
        reps = sorted({self.find(a) for a in range(n)} - set(const))
        col = {r: k for k, r in enumerate(reps)}
        P = np.zeros((n, len(reps)))
        c0 = np.zeros(n)
        for a in range(n):
            r = self.find(a)
            if r in const:
                c0[a] = const[r]
            else:
                P[a, col[r]] = 1.0
        return reps, P, c0


def _tie_rests_and_ends(ties: _Ties, idx, n_coef: int, n_j: int, n_tie: int, final, rest_start: bool,
                        rest_end: bool, driven: dict) -> None:
    """Rest at an end: its first `n_tie` coefficients equal (zero velocity, and acceleration);
    final 'initial': the last coefficient is the first. Driven joints get no tie."""
    for j in range(n_j):
        if j in driven:
            continue
        if rest_start:
            for i in range(1, n_tie):
                ties.tie(idx(0, j), idx(i, j))
        if rest_end:
            for i in range(1, n_tie):
                ties.tie(idx(n_coef - 1, j), idx(n_coef - 1 - i, j))
        if isinstance(final, str) and final == "initial":
            ties.tie(idx(0, j), idx(n_coef - 1, j))


def _fix_values(ties: _Ties, idx, n_coef: int, n_j: int, initial, final, fixed: dict, driven: dict) -> None:
    """The held values: driven joints at their placeholder, the initial and final postures, the
    fixed joints over the whole motion (a conflict between tied coefficients is a ValueError)."""
    for j in range(n_j):
        if j in driven:
            for i in range(n_coef):
                ties.fix(idx(i, j), driven[j])
            continue
        if initial is not None:
            ties.fix(idx(0, j), initial[j])
        if final is not None and not isinstance(final, str):
            ties.fix(idx(n_coef - 1, j), final[j])
        if j in fixed:
            for i in range(n_coef):
                ties.fix(idx(i, j), fixed[j])
