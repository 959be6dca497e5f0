"""Transcription of a MotionProblem into an NLP for IPOPT (casadi.nlpsol).

Points in normalised time s (integration, constraint and instant points, shared where they coincide)
are grouped by what is evaluated at them; each group maps one per-point function over its points.
The per-point input z is linear in the decision vector x (z = A x + b), so the Lagrangian Hessian is
sum_k A_k^T H_k A_k with a small per-point H_k, which we build ourselves:
with the per-point Lagrangian Phi(z, y(z)) and y = dyn(z) the dynamics outputs (torques, support
wrench): H_k = Jy^T Phi_yy Jy + Jy^T Phi_yz + Phi_zy Jy + Phi_zz (+ Hess(mu . y) with mu = dPhi/dy)
- 'exact': all terms; the dynamics' curvature Hess(mu . y) is one compiled function of (z, mu),
- 'gauss-newton': without Hess(mu . y) (cheap: Jy is what the constraint Jacobian needs anyway),
- 'limited-memory': IPOPT's quasi-Newton approximation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .build import MotionProblem
from .point import PointSymbols
from .terms import Block

_KEY = 1e-9


@dataclass
class Group:
    """Points sharing one per-point function. `rows` lists (block, offset, size) within g_k."""

    s: np.ndarray
    w: np.ndarray
    con: bool
    instant: float | None
    blocks: list
    endpoints: list
    n_g: int = 0
    rows: list = field(default_factory=list)


def _sparse_sum(rows, cols, vals, shape) -> ca.DM:
    """Sparse DM from triplets, duplicates summed (tied coefficients add their basis values)."""
    from scipy.sparse import coo_matrix

    m = coo_matrix((np.asarray(vals, float), (np.asarray(rows, int), np.asarray(cols, int))),
                   shape=shape).tocsc()
    m.sum_duplicates()
    m.eliminate_zeros()
    sp = ca.Sparsity(shape[0], shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(sp, m.data.tolist())


def trapezoid_weights(n: int) -> np.ndarray:
    w = np.full(n, 1.0 / (n - 1))
    w[0] = w[-1] = 0.5 / (n - 1)
    return w


def make_groups(problem: MotionProblem, s_int: np.ndarray, s_con: np.ndarray) -> list[Group]:
    terms = problem.terms
    instants = sorted({a for b in terms.blocks if b.at for a in b.at} | {e.s for e in terms.endpoints})
    w_int = trapezoid_weights(len(s_int))
    points: dict[float, dict] = {}

    def key(s):
        return round(float(s) / _KEY) * _KEY

    for s, w in zip(s_int, w_int):
        points.setdefault(key(s), {"s": float(s), "w": 0.0, "con": False, "inst": None})["w"] += w
    for s in s_con:
        points.setdefault(key(s), {"s": float(s), "w": 0.0, "con": False, "inst": None})["con"] = True
    for s in instants:
        points.setdefault(key(s), {"s": float(s), "w": 0.0, "con": False, "inst": None})["inst"] = float(s)
    by_sig: dict = {}
    for p in sorted(points.values(), key=lambda p: p["s"]):
        sig = (p["con"], None if p["inst"] is None else key(p["inst"]))
        by_sig.setdefault(sig, []).append(p)
    groups = []
    for (con, inst), pts in by_sig.items():
        # every_point blocks (closure of extra contacts) hold at every point of every grid
        blocks = [b for b in terms.blocks if b.every_point or (con and b.at is None)
                  or (inst is not None and b.at and any(abs(a - inst) < _KEY for a in b.at))]
        endpoints = [e for e in terms.endpoints if inst is not None and abs(e.s - inst) < _KEY]
        g = Group(s=np.array([p["s"] for p in pts]), w=np.array([p["w"] for p in pts]), con=con,
                  instant=inst, blocks=blocks, endpoints=endpoints)
        off = 0
        for b in blocks:
            g.rows.append((b, off, len(b.lb)))
            off += len(b.lb)
        g.n_g = off
        groups.append(g)
    return groups


def _point_outputs(problem: MotionProblem, pt: PointSymbols, group: Group, w):
    """(objective contribution, constraint rows) at one point, as SX."""
    terms = problem.terms
    f_t = sum((it.weight * it.expr(pt) for it in terms.integrands if it.per_time), ca.SX(0))
    f_s = sum((it.weight * it.expr(pt) for it in terms.integrands if not it.per_time), ca.SX(0))
    obj = w * (pt.T * f_t + f_s)
    for e in group.endpoints:
        obj = obj + e.weight * e.expr(pt)
    g = ca.vertcat(*[ca.vec(b.expr(pt)) for b in group.blocks]) if group.blocks else ca.SX(0, 1)
    return obj, g


class Transcription:
    """The NLP of one problem on given constraint points; rebuilt cheaply when points are added
    (per-point functions are cached by signature and compiled once)."""

    def __init__(self, problem: MotionProblem, s_con: np.ndarray, *, hessian: str = "gauss-newton",
                 compile: bool = False, n_int: int | None = None, cache: dict | None = None):
        disc = problem.config["discretization"]
        self.problem = problem
        self.hessian = hessian
        self.compile = compile
        self.s_int = np.linspace(0.0, 1.0, int(n_int or disc["integration_points"]))
        self.s_con = np.unique(np.asarray(s_con, float))
        self.groups = make_groups(problem, self.s_int, self.s_con)
        self.cache = cache if cache is not None else {}
        self.layout = problem.layout
        self._build()

    # ---- per-point functions -------------------------------------------------------------------
    def _dyn(self):
        if "dyn" not in self.cache:
            pt = PointSymbols(self.problem.setup)
            f = ca.Function("mo_dyn", [pt.z], [pt.y_expr], ["z"], ["y"], {"cse": True})
            if self.compile:
                from .compiled import compile_with_jacobian

                f, _ = compile_with_jacobian(f)
            self.cache["dyn"] = f
        return self.cache["dyn"]

    def _outer(self, group: Group):
        """(z, y, p, w) -> (obj, g) with y the dynamics outputs as inputs; plus its GN pieces."""
        sig = ("outer", group.con, group.instant)
        if sig not in self.cache:
            pt = PointSymbols(self.problem.setup, split_dynamics=True)
            w = ca.SX.sym("w")
            obj, g = _point_outputs(self.problem, pt, group, w)
            name = f"mo_outer_{len(self.cache)}"
            f = ca.Function(name, [pt.z, pt.y, pt.p, w], [obj, g], ["z", "y", "p", "w"], ["obj", "g"],
                            {"cse": True})
            lam = ca.SX.sym("lam", g.numel())
            sig_f = ca.SX.sym("sigma")
            lag = sig_f * obj + (ca.dot(lam, g) if g.numel() else 0)
            zy = ca.vertcat(pt.z, pt.y)
            H = ca.hessian(lag, zy)[0]
            nz = pt.z.numel()
            hf = ca.Function(name + "_hess", [pt.z, pt.y, pt.p, w, lam, sig_f],
                             [H[nz:, nz:], H[nz:, :nz], H[:nz, :nz], ca.gradient(lag, pt.y)],
                             ["z", "y", "p", "w", "lam", "sigma"], ["Hyy", "Hyz", "Hzz", "mu"],
                             {"cse": True})
            if self.compile:
                from .compiled import compile_with_jacobian

                f, load = compile_with_jacobian(f, extra=[hf])
                hf = load(hf.name())
            self.cache[sig] = (f, hf)
        return self.cache[sig]

    def _dyn_curvature(self):
        """(z, mu) -> Hessian of mu . y(z): the dynamics' own curvature, weighted by dPhi/dy."""
        if "dyn_hess" not in self.cache:
            pt = PointSymbols(self.problem.setup)
            mu = ca.SX.sym("mu", pt.y_expr.numel())
            H = ca.hessian(ca.dot(mu, pt.y_expr), pt.z)[0]
            f = ca.Function("mo_dyn_hess", [pt.z, mu], [H], ["z", "mu"], ["H"], {"cse": True})
            if self.compile:
                from .compiled import compile_with_jacobian

                f, _ = compile_with_jacobian(f, with_jacobian=False)
            self.cache["dyn_hess"] = f
        return self.cache["dyn_hess"]

    # ---- linear maps -------------------------------------------------------------------------
    def point_map(self, s: np.ndarray):
        """Sparse A (n_z*N, n_x) and b with z_k stacked: z = A x + b (z_k contiguous)."""
        lay, prob = self.layout, self.problem
        n, N = lay.n_joints, len(s)
        B = [prob.spline.basis(s, d) for d in range(3)]
        Bw = prob.wrench_spline.basis(s) if prob.wrench_spline else None
        n_w = 6 * len(lay.wrench_contacts)
        n_z = 3 * n + n_w + 1
        rows, cols, vals = [], [], []
        b = np.zeros(n_z * N)
        Pj = lay.P
        for k in range(N):
            base = k * n_z
            for d in range(3):
                # q^(d)_k[j] = sum_i B[d][k, i] * C[i, j]; C[i, j] = P[i*n + j] @ x + c0[i*n + j]
                for i in np.flatnonzero(B[d][k]):
                    bik = B[d][k, i]
                    block = Pj[i * n:(i + 1) * n]
                    r, c = np.nonzero(block)
                    rows.extend(base + d * n + r)
                    cols.extend(c)
                    vals.extend(bik * block[r, c])
                    b[base + d * n: base + (d + 1) * n] += bik * lay.c0[i * n:(i + 1) * n]
            for m in range(len(lay.wrench_contacts)):
                sl = lay.wrench_slice(m)
                for i in np.flatnonzero(Bw[k]):
                    for comp in range(6):
                        rows.append(base + 3 * n + 6 * m + comp)
                        cols.append(sl.start + 6 * i + comp)
                        vals.append(Bw[k, i])
            if lay.free_time:
                rows.append(base + n_z - 1)
                cols.append(lay.time_index)
                vals.append(1.0)
            else:
                b[base + n_z - 1] = prob.duration
        return _sparse_sum(rows, cols, vals, (n_z * N, lay.n_x)), ca.DM(b), n_z

    # ---- NLP ---------------------------------------------------------------------------------
    def _build(self):
        lay, prob = self.layout, self.problem
        x = ca.MX.sym("x", lay.n_x)
        p = ca.MX.sym("p", 2)
        T = x[lay.time_index] if lay.free_time else prob.duration
        dyn = self._dyn()
        f = 0
        g_parts, lbg, ubg = [], [], []
        self.g_index = []  # (label, group or None, slice)
        # coefficient-level linear constraints (convex hull of the derivative spline)
        lbx, ubx = np.full(lay.n_x, -np.inf), np.full(lay.n_x, np.inf)
        for cb in prob.terms.coefficient_bounds:
            if cb.order == 0:
                for col in range(lay.n_joint_vars):
                    j = int(np.flatnonzero(lay.P[:, col])[0]) % lay.n_joints
                    lbx[col] = max(lbx[col], cb.lower[j])
                    ubx[col] = min(ubx[col], cb.upper[j])
            else:
                D = prob.spline.derivative_matrix(1)  # (n-1, n)
                Cm = ca.reshape(ca.mtimes(ca.DM(lay.P), x[: lay.n_joint_vars]) + ca.DM(lay.c0),
                                lay.n_joints, lay.n_coef)
                Dq = ca.mtimes(Cm, ca.DM(D).T)  # (n_joints, n_coef-1): coefficients of q_s
                qd_max = ca.DM(cb.upper)
                lim = ca.repmat(qd_max * T, 1, D.shape[0])
                start = sum(int(part.numel()) for part in g_parts)
                rows = ca.vertcat(ca.vec(Dq - lim), ca.vec(-Dq - lim))
                # drop rows that are constant (joints fixed or fully tied)
                g_parts.append(rows)
                lbg.append(np.full(rows.numel(), -np.inf))
                ubg.append(np.zeros(rows.numel()))
                self.g_index.append((cb.name, None, slice(start, start + rows.numel())))
        self.lbx0, self.ubx0 = lbx, ubx
        if lay.free_time:
            lbx[lay.time_index], ubx[lay.time_index] = prob.duration_bounds
        self.maps = []
        for grp in self.groups:
            N = len(grp.s)
            A, b, n_z = self.point_map(grp.s)
            Z = ca.reshape(ca.mtimes(A, x) + b, n_z, N)
            Y = dyn.map(N, "serial")(Z)
            outer, _ = self._outer(grp)
            OBJ, G = outer.map(N, "serial")(Z, Y, ca.repmat(p, 1, N), ca.DM(grp.w).T)
            f = f + ca.sum2(OBJ)
            if grp.n_g:
                start = sum(int(part.numel()) for part in g_parts)
                g_parts.append(ca.vec(G))
                lbg.append(np.tile(np.concatenate([b_.lb for b_, _, _ in grp.rows]), N))
                ubg.append(np.tile(np.concatenate([b_.ub for b_, _, _ in grp.rows]), N))
                self.g_index.append(("group", grp, slice(start, start + grp.n_g * N)))
            self.maps.append((grp, A, b, n_z, Z, Y))
        for tc in prob.terms.time_costs:
            f = f + tc.weight * T
        self.x, self.p, self.f = x, p, f
        self.g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.lbx, self.ubx = lbx, ubx

    def hessian_function(self):
        """hess_lag for nlpsol: (x, p, lam_f, lam_g) -> triu(H)."""
        lay = self.layout
        x, p = self.x, self.p
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.g.numel())
        H = ca.MX(lay.n_x, lay.n_x)
        offsets = {id(grp): sl for label, grp, sl in self.g_index if grp is not None}
        for grp, A, b, n_z, Z, Y in self.maps:
            N = len(grp.s)
            if grp.n_g:
                sl = offsets[id(grp)]
                LAM = ca.reshape(lam_g[sl.start:sl.stop], grp.n_g, N)
            else:
                LAM = ca.MX(0, N)
            P = ca.repmat(p, 1, N)
            W = ca.DM(grp.w).T
            SIG = ca.repmat(lam_f, 1, N)
            Hk = self._hess_point(grp, n_z).map(N, "serial")(Z, Y, P, W, LAM, SIG)
            blocks = ca.diagcat(*ca.horzsplit(Hk, n_z)) if N > 1 else Hk
            H = H + ca.mtimes(A.T, ca.mtimes(blocks, A))
        H = ca.triu(H)
        return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])

    def _hess_point(self, grp: Group, n_z: int):
        """Per-point Lagrangian Hessian: chain rule through y = dyn(z), exact or Gauss-Newton."""
        sig = (self.hessian, grp.con, grp.instant)
        if sig not in self.cache:
            dyn = self._dyn()
            _, hf = self._outer(grp)
            z = ca.MX.sym("z", n_z)
            y = ca.MX.sym("y", dyn.size1_out(0))
            p = ca.MX.sym("p", 2)
            w = ca.MX.sym("w")
            lam = ca.MX.sym("lam", grp.n_g)
            sigma = ca.MX.sym("sigma")
            Jy = ca.jacobian(dyn(z), z)
            Hyy, Hyz, Hzz, mu = hf(z, y, p, w, lam, sigma)
            cross = ca.mtimes(Jy.T, Hyz)
            H = ca.mtimes(Jy.T, ca.mtimes(Hyy, Jy)) + cross + cross.T + Hzz
            if self.hessian == "exact":
                H = H + self._dyn_curvature()(z, mu)
            self.cache[sig] = ca.Function("mo_hess_point", [z, y, p, w, lam, sigma], [H])
        return self.cache[sig]

    def nlp(self) -> dict:
        return {"x": self.x, "p": self.p, "f": self.f, "g": self.g}
