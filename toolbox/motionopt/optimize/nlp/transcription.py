"""`Transcription`: the NLP of one problem on given points (x, p, f, g and their bounds, the rows'
and variables' keys for warm starts), assembled from the mixins of this package: per-point
Functions (`functions`), linear maps (`maps`), first derivatives (`derivatives`), Hessian
(`hessian`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...problem.build import MotionProblem
from ..options import HESSIANS
from .derivatives import Derivatives
from .functions import FunctionFactory
from .groups import _point_key, _tag, make_groups
from .hessian import HessianAssembly
from .maps import GroupMap, PointMaps, _sparse_dm


class Transcription(FunctionFactory, PointMaps, Derivatives, HessianAssembly):
    """The NLP of one problem on given constraint points; rebuilt cheaply when points are added
    (per-point functions are cached in `cache` by signature and compiled once per content).

    s_con: the constraint grid, where every per-point block holds. extra_points: optional
    refinement points per block (block name -> s values): that block only also holds there
    (points already on s_con are dropped; what is left is `self.extra_points`).

    Per point k, z_k = A_k x + b_k only involves the degree+1 spline coefficients whose basis
    functions are non-zero at s_k ("local" coefficients: degree+1 per joint and per wrench
    component, plus T). Per-point derivative functions take the basis values as an input and return
    derivatives with respect to the local coefficients; they are summed into x-space by constant 0/1
    scatter matrices, after summing the points that share the same local coefficients.

    hessian: 'exact', 'gauss-newton' (no dynamics curvature), 'exact-constraints' (the curvature at
    points that carry constraints only), 'limited-memory' (no Hessian Functions: IPOPT's
    quasi-Newton approximation). threads: evaluations of per-point functions run in that
    many threads (casadi thread map), and missing libraries compile that many at a time.
    progress: a stream for the compile's progress lines (`compiled.LibraryBuilder`)."""

    def __init__(self, problem: MotionProblem, s_con: np.ndarray, *, hessian: str = "gauss-newton",
                 compile: bool = False, n_int: int | None = None, cache: dict | None = None,
                 threads: int = 1, extra_points: dict | None = None, progress=None):
        if hessian not in HESSIANS:
            raise ValueError(f"unknown Hessian mode '{hessian}' (known: {', '.join(HESSIANS)})")
        disc = problem.config["discretization"]
        self.problem = problem
        self.hessian = hessian
        self.compile = bool(compile)
        self.threads = max(1, int(threads))
        self.progress = progress
        self.s_int = np.linspace(0.0, 1.0, int(n_int or disc["integration_points"]))
        self.s_con = np.unique(np.asarray(s_con, float))
        on_grid = {_point_key(s) for s in self.s_con}
        self.extra_points = {}
        for name, pts in (extra_points or {}).items():
            pts = np.unique(np.atleast_1d(np.asarray(pts, float)))
            self.extra_points[name] = np.array([s for s in pts if _point_key(s) not in on_grid])
        self.groups = make_groups(problem, self.s_int, self.s_con, self.extra_points)
        self.extra_points = {k: v for k, v in self.extra_points.items() if v.size}
        self.cache = cache if cache is not None else {}
        self._params: dict = {}  # id(group) -> its blocks' per-point constants (DM)
        self.layout = problem.layout
        self.timing = {"symbolic": 0.0, "compile": 0.0, "libraries_built": 0}
        self._functions()
        self._build()

    # ---- NLP ---------------------------------------------------------------------------------
    def _build(self):
        """x, p, f, g, their bounds (lbx, ubx, lbg, ubg), `g_index` (label, group or None, slice)
        and `maps` (a `GroupMap` per group): the coefficients' linear rows, then each group's."""
        lay, prob = self.layout, self.problem
        self._allocate_aux()
        x = ca.MX.sym("x", self.n_x)
        p = ca.MX.sym("p", 2)
        T = x[lay.time_index] if lay.free_time else prob.duration
        g_parts, lbg, ubg = [], [], []
        self.g_index = []  # (label, group or None, slice)
        lbx, ubx = self._aux_bounds()
        self._coefficient_rows(x, T, lbx, ubx, g_parts, lbg, ubg)
        self.n_linear_g = sum(int(part.numel()) for part in g_parts)
        self.linear_g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        self.lbx0, self.ubx0 = lbx, ubx
        if lay.free_time:
            lbx[lay.time_index], ubx[lay.time_index] = prob.duration_bounds
        f = self._group_rows(x, p, g_parts, lbg, ubg)
        self.time_cost = sum(tc.weight for tc in prob.terms.time_costs)
        if self.time_cost:
            f = f + self.time_cost * T
        self.x, self.p, self.f = x, p, f
        self.g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.lbx, self.ubx = lbx, ubx

    def _aux_bounds(self):
        """(lbx, ubx): infinite, but for the separate blocks' own variables (`Block.aux_lb`, ...)."""
        lbx, ubx = np.full(self.n_x, -np.inf), np.full(self.n_x, np.inf)
        for grp, block, start in self.aux_slots:
            N = len(grp.s)
            lbx[start:start + N * block.n_aux] = np.tile(block.aux_lb, N)
            ubx[start:start + N * block.n_aux] = np.tile(block.aux_ub, N)
        return lbx, ubx

    def _coefficient_rows(self, x, T, lbx, ubx, g_parts, lbg, ubg):
        """Coefficient-level linear constraints (convex hull of the derivative spline): order 0
        tightens lbx, ubx; order 1 appends rows to g_parts, lbg, ubg and `g_index`."""
        lay, prob = self.layout, self.problem
        for cb in prob.terms.coefficient_bounds:
            if cb.order == 0:
                for col in range(lay.n_joint_vars):
                    j = int(np.flatnonzero(lay.P[:, col])[0]) % lay.n_joints
                    lbx[col] = max(lbx[col], cb.lower[j])
                    ubx[col] = min(ubx[col], cb.upper[j])
            else:
                D = prob.spline.derivative_matrix(1)  # (n-1, n)
                Cm = ca.reshape(ca.mtimes(_sparse_dm(lay.P), x[: lay.n_joint_vars]) + ca.DM(lay.c0),
                                lay.n_joints, lay.n_coef)
                Dq = ca.mtimes(Cm, ca.DM(D).T)  # (n_joints, n_coef-1): coefficients of q_s
                qd_max = ca.DM(cb.upper)
                lim = ca.repmat(qd_max * T, 1, D.shape[0])
                start = sum(int(part.numel()) for part in g_parts)
                rows = ca.vertcat(ca.vec(Dq - lim), ca.vec(-Dq - lim))
                g_parts.append(rows)
                lbg.append(np.full(rows.numel(), -np.inf))
                ubg.append(np.zeros(rows.numel()))
                self.g_index.append((cb.name, None, slice(start, start + rows.numel())))

    def _group_rows(self, x, p, g_parts, lbg, ubg):
        """Each group's criterion (returned, summed) and rows (appended to g_parts, lbg, ubg and
        `g_index`), evaluated by its mapped Functions at Z = A x + b; sets `maps`."""
        dyn = self._fn("dyn")["mo_dyn"]
        f = 0
        self.maps = []
        for grp in self.groups:
            N = len(grp.s)
            A, b, n_z = self.point_map(grp.s, self._aux_of.get(id(grp), (0, 0)))
            Z = ca.reshape(ca.mtimes(A, x) + b, n_z, N)
            outer = self._fn("group", *grp.signature)["mo_" + _tag(grp)]
            if grp.separate:
                Y = None
                G = self._mapped(outer, N, heavy=False)(Z, self._p(grp, p))
            else:
                Y = self._mapped(dyn, N, heavy=False)(Z)
                OBJ, G = self._mapped(outer, N, heavy=False)(Z, Y, self._p(grp, p), ca.DM(grp.w).T)
                f = f + ca.sum2(OBJ)
            if grp.n_g:
                start = sum(int(part.numel()) for part in g_parts)
                g_parts.append(ca.vec(G))
                lbg.append(np.tile(np.concatenate([b_.lb for b_, _, _ in grp.rows]), N))
                ubg.append(np.tile(np.concatenate([b_.ub for b_, _, _ in grp.rows]), N))
                self.g_index.append(("group", grp, slice(start, start + grp.n_g * N)))
            starts, basis = self.local_basis(grp.s)
            self.maps.append(GroupMap(grp, A, b, n_z, Z, Y, starts, ca.DM(basis)))
        return f

    def _allocate_aux(self):
        """x indices of the separate blocks' own per-point variables, after the layout's
        (`aux_slots`: (group, block, first index); `n_x` counts them)."""
        self.aux_slots, self._aux_of = [], {}
        n = self.layout.n_x
        for grp in self.groups:
            if grp.n_aux:
                self.aux_slots.append((grp, grp.blocks[0], n))
                self._aux_of[id(grp)] = (n, grp.n_aux)
                n += grp.n_aux * len(grp.s)
        self.n_x = n

    def aux_keys(self) -> list:
        """One key per variable after the layout's: (block name, s, index), so a variable at the
        same point of another transcription (refinement points added) starts where it ended."""
        return [(block.name, round(float(s), 9), name) for grp, block, _ in self.aux_slots
                for s in grp.s for name in (block.aux_names or range(block.n_aux))]

    def full_x(self, x, keys=None) -> np.ndarray:
        """x with this transcription's own variables: the layout's part of x, then the values of
        x's own variables with the same key (`keys`: the aux_keys of x's transcription), the rest
        from each block's `aux_init` at the layout part's solution."""
        from ..start import solution_from_x

        x = np.asarray(x, float)
        n = self.layout.n_x
        old = dict(zip(keys or [], x[n:])) if keys and len(x) == n + len(keys) else {}
        out = np.concatenate([x[:n], np.zeros(self.n_x - n)])
        new_keys = self.aux_keys()
        sol = (solution_from_x(self.problem, out, self.s_con)
               if any(k not in old for k in new_keys) else None)
        at = n
        for grp, block, start in self.aux_slots:
            m = block.n_aux
            here = new_keys[at - n:at - n + m * len(grp.s)]
            init = (np.asarray(block.aux_init(sol, grp.s), float).ravel()
                    if any(k not in old for k in here) else None)
            out[start:start + m * len(grp.s)] = [old[k] if k in old else init[i] for i, k in enumerate(here)]
            at += m * len(grp.s)
        return out

    def full_lam_x(self, lam_x, keys=None) -> np.ndarray:
        """Bound multipliers in this transcription's x: the layout's, then by key (else 0)."""
        n = self.layout.n_x
        lam_x = np.asarray(lam_x, float)
        old = dict(zip(keys or [], lam_x[n:])) if keys and len(lam_x) == n + len(keys) else {}
        return np.concatenate([lam_x[:n], [old.get(k, 0.0) for k in self.aux_keys()]])

    def row_keys(self) -> list:
        """One hashable key per row of g: (term name, s or None, row within the term): rows of
        another transcription of the same problem with the same key are the same constraint (to
        carry multipliers over when constraint or refinement points are added; a block's row at s
        has the same key whether s is a constraint point or one of the block's refinement points)."""
        keys = [None] * self.g.numel()
        for label, grp, sl in self.g_index:
            if grp is None:
                for i in range(sl.stop - sl.start):
                    keys[sl.start + i] = (label, None, i)
                continue
            row = sl.start
            for s in grp.s:
                for block, _, size in grp.rows:
                    # labelled rows (e.g. collision pairs) keep their key when rows come or go
                    labels = block.labels if len(block.labels) == size else range(size)
                    for label in labels:
                        keys[row] = (block.name, round(float(s), 9), label)
                        row += 1
        return keys

    def nlp(self) -> dict:
        return {"x": self.x, "p": self.p, "f": self.f, "g": self.g}

    def solver_functions(self, hessian: bool = True) -> dict:
        """nlpsol options with this transcription's own derivative Functions."""
        opts = {"grad_f": self.grad_f_function(), "jac_g": self.jac_g_function()}
        if hessian:
            opts["hess_lag"] = self.hessian_function()
        return opts
