"""The Lagrangian's Hessian (hess_lag for nlpsol): per point M_k = Lk^T H_k Lk in local
coefficients, H_k by the chain rule through y = dyn(z) (the modes: the package's docstring), the
local assembly that computes M_k (two compiled Functions), and the one constant sparse matrix that
adds every point's values to triu(H)."""

from __future__ import annotations


import casadi as ca
import numpy as np

from ..compiled import choose
from .functions import SX_OPTIONS, _code_key, _sparsity_text
from .groups import Group, _tag
from .maps import PointMaps, _sparse_sum


class HessianAssembly:
    """The Hessian of a `Transcription` (a mixin: uses its per-point Functions, `FunctionFactory`,
    and its maps, `PointMaps`). `_local_function`'s source is part of its libraries' keys
    (`_code_key`; see `Transcription` at the end of this module)."""

    def _union_sparsities(self):
        """Sparsity of Phi_yy, Phi_yz, Phi_zz over every criterion and constraint of the problem
        (the per-group Hessian pieces are projected on it, so one local assembly serves all)."""
        if "union" not in self.cache:
            terms = self.problem.terms
            grp = Group(s=np.zeros(1), w=np.ones(1), con=True, instant=None,
                        blocks=[b for b in terms.blocks if not b.separate],
                        endpoints=list(terms.endpoints))
            H = self._outer_sx(grp)["H"]
            nz = self._point_symbols(True).n_z
            self.cache["union"] = (H[nz:, nz:].sparsity(), H[nz:, :nz].sparsity(), H[:nz, :nz].sparsity())
        return self.cache["union"]

    def _local_function(self, todo, loads):
        """mo_hess_local (jy, hyy, hyz, hzz, c, basis) -> triu(M), M = Lk^T H Lk with
        H = Jy^T Phi_yy Jy + Jy^T Phi_yz + Phi_zy Jy + Phi_zz + c (c: the dynamics' curvature, or
        nothing for Gauss-Newton): the per-point Hessian in local coefficients (upper triangle).

        Two Functions, each compiled on its own (half the compiler's memory, in parallel): <stem>_h
        (jy, hyy, hyz, hzz, c) -> triu(H) and <stem>_m (triu(H), basis) -> triu(M); mo_hess_local
        is their composition (MX, `_local_composition`)."""
        curv = self._curvature_needed()
        key = self._key("local", curv)
        if key in self.cache or self._key("local_h", curv) in self.cache:
            return
        dyn, dyn_src = self._dyn_sx()
        sp_jy = dyn.sparsity_jac(0, 0)
        nz = dyn.size1_in(0)
        sp_c = self._curvature_sparsity() if curv else ca.Sparsity(nz, nz)
        sp_yy, sp_yz, sp_zz = self._union_sparsities()
        stem = "mo_hess_local" if curv else "mo_hess_local_gn"

        memo: list = []

        def make_h():
            if memo:
                return memo
            jy = ca.SX.sym("jy", sp_jy)
            hyy, hyz, hzz = ca.SX.sym("hyy", sp_yy), ca.SX.sym("hyz", sp_yz), ca.SX.sym("hzz", sp_zz)
            c = ca.SX.sym("c", sp_c)
            # only upper triangles reach the output, so the symmetric halves are computed once
            cross = ca.mtimes(jy.T, hyz)
            U = ca.triu(ca.mtimes(jy.T, ca.mtimes(hyy, jy)) + cross + cross.T + hzz + c)
            memo.append(ca.Function(stem + "_h", [jy, hyy, hyz, hzz, c], [U],
                                    ["jy", "hyy", "hyz", "hzz", "c"], ["u"], dict(SX_OPTIONS)))
            return memo

        def make_m():
            U = ca.SX.sym("u", make_h()[0].sparsity_out(0))
            basis = ca.SX.sym("basis", 3 * (self.problem.spline.degree + 1))
            H = U + ca.triu(U, False).T
            Lk = self._local_matrix(basis)
            M = ca.triu(ca.mtimes(Lk.T, ca.mtimes(H, Lk)))
            return [ca.Function(stem + "_m", [U, basis], [M], ["u", "basis"], ["m"], dict(SX_OPTIONS))]

        if not self.compile:
            self._register(self._key("local_h", curv), stem + "_h", make_h(), todo, loads)
            self._register(self._key("local_m", curv), stem + "_m", make_m(), todo, loads)
            return
        code = _code_key(HessianAssembly._local_function, PointMaps._local_matrix)
        parts = (dyn_src, code, stem, str(self.n_local),
                 *(_sparsity_text(sp) for sp in (sp_jy, sp_c, sp_yy, sp_yz, sp_zz)))
        for part, make in (("_h", make_h), ("_m", make_m)):
            path, queued = choose(stem + part, lambda b, part=part: parts + (part,), make, todo,
                                  mode=self.mode)
            self._queued += queued
            loads.append((self._key("local" + part, curv), [stem + part], path))

    def _local_composition(self):
        """mo_hess_local = <stem>_m(<stem>_h(jy, hyy, hyz, hzz, c), basis), an MX Function."""
        curv = self._curvature_needed()
        key = self._key("local", curv)
        if key in self.cache:
            return
        stem = "mo_hess_local" if curv else "mo_hess_local_gn"
        h = self._fn("local_h", curv)[stem + "_h"]
        m = self._fn("local_m", curv)[stem + "_m"]
        ins = [ca.MX.sym(h.name_in(i), h.sparsity_in(i)) for i in range(h.n_in())]
        basis = ca.MX.sym("basis", m.sparsity_in(1))
        self.cache[key] = {stem: ca.Function(stem, ins + [basis], [m(h(*ins), basis)],
                                             [h.name_in(i) for i in range(h.n_in())] + ["basis"], ["m"])}

    def _curvature_sparsity(self) -> ca.Sparsity:
        """Structural sparsity of Hess_z(mu . y), from the reverse-mode gradient (cheap)."""
        if "curv_sparsity" not in self.cache:
            pt = self._point_symbols(False)
            mu = ca.SX.sym("mu", pt.y_expr.numel())
            grad = ca.gradient(ca.dot(mu, pt.y_expr), pt.z)
            sp = ca.Function("grad_mu_y", [pt.z, mu], [grad]).sparsity_jac(0, 0, False, True)
            self.cache["curv_sparsity"] = sp
        return self.cache["curv_sparsity"]

    def hessian_function(self):
        """hess_lag for nlpsol: (x, p, lam_f, lam_g) -> triu(H).

        Per point M_k = Lk^T H_k Lk in local coefficients (upper triangle); every non-zero of
        every M_k is added to its entry of triu(H) by one constant sparse matrix (one non-zero per
        column: `_hessian_scatter`), so the assembly costs one pass over the per-point values."""
        x, p = self.x, self.p
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.g.numel())
        offsets = {id(grp): sl for label, grp, sl in self.g_index if grp is not None}
        values = []
        for gm in self.maps:
            grp = gm.group
            N = len(grp.s)
            if grp.n_g:
                sl = offsets[id(grp)]
                LAM = ca.reshape(lam_g[sl.start:sl.stop], grp.n_g, N)
            else:
                LAM = ca.MX(0, N)
            if grp.separate:  # z-space: _hessian_scatter maps it to x
                hf = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_hess"]
                M = self._mapped(hf, N)(gm.Z, self._p(grp, p), LAM)
            else:
                point = self._point_hessian(grp)
                M = self._mapped(point, N)(gm.Z, self._p(grp, p), ca.DM(grp.w).T, LAM,
                                           ca.repmat(lam_f, 1, N), gm.basis)
            values.append(M.nz[:])  # block k's non-zeros follow block k-1's (column-major)
        sp, Q = self._hessian_scatter()
        H = ca.MX(sp, ca.mtimes(Q, ca.vertcat(*values))) if values else ca.MX(self.n_x, self.n_x)
        return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])

    def _hessian_scatter(self):
        """(sparsity of triu(H), Q): triu(H)'s non-zeros = Q @ (the non-zeros of every point's
        upper-triangular M_k, in the order of `self.maps` and of the points). A local pair (r, c)
        goes to x pair (min, max) of its coefficients' x indices; an off-diagonal local pair whose
        coefficients are one x variable (tied coefficients) lands on the diagonal twice. A
        separate group's values are z-space (`_z_hessian_targets`): each may reach several
        x pairs."""
        local = next(iter(self._fn("local", self._curvature_needed()).values()))
        r_l, c_l = np.array(local.sparsity_out(0).get_triplet())
        cols, targets, weights = [], [], []  # one entry per (value, x pair) contribution
        n_values = 0
        for gm in self.maps:
            grp = gm.group
            if grp.separate:
                hf = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_hess"]
                v, t, w = self._z_hessian_targets(hf.sparsity_out(0), gm.A, gm.n_z, len(grp.s))
                cols.append(v + n_values)
                targets.append(t)
                weights.append(w)
                n_values += hf.sparsity_out(0).nnz() * len(grp.s)
                continue
            for start in gm.starts:
                idx = self.local_to_x(int(start))
                a, c = idx[r_l], idx[c_l]
                keep = (a >= 0) & (c >= 0)
                lo, hi = np.minimum(a, c), np.maximum(a, c)
                w = np.where((r_l != c_l) & (lo == hi), 2.0, 1.0)
                cols.append(n_values + np.flatnonzero(keep))
                targets.append((lo * self.n_x + hi)[keep])
                weights.append(w[keep])
                n_values += len(r_l)
        cols = np.concatenate(cols) if cols else np.zeros(0, int)
        targets = np.concatenate(targets) if targets else np.zeros(0, int)
        weights = np.concatenate(weights) if weights else np.zeros(0)
        used = np.unique(targets)
        n = self.n_x
        rows_h, cols_h = used // n, used % n  # (row <= col): upper triangle
        sp = ca.Sparsity.triplet(n, n, rows_h.tolist(), cols_h.tolist())
        # position of each (row, col) among sp's non-zeros (column-major)
        order = np.lexsort((rows_h, cols_h))
        pos = np.empty(len(used), int)
        pos[order] = np.arange(len(used))
        row_of = pos[np.searchsorted(used, targets)]
        Q = _sparse_sum(row_of, cols, weights, (len(used), n_values))
        return sp, Q

    def _z_hessian_targets(self, sp_z: ca.Sparsity, A: ca.DM, n_z: int, N: int):
        """(value index, target, weight) arrays for N stacked triu(H_z) blocks (sparsity sp_z
        each, values in that order) into triu(H_x), H_x = sum_k A_k^T H_z,k A_k with A_k the
        point map's rows of point k. A stored (i, j), i < j, stands for H_ij and H_ji, so each
        x pair (r, c) from A_ki[r] A_kj[c] is added once (twice on the diagonal r == c);
        i == j counts each unordered x pair once. target = row * n_x + col, row <= col."""
        from scipy.sparse import csr_matrix

        n = self.n_x
        Acsr = csr_matrix(ca.DM(A).sparse())  # never dense: with own variables x is large
        ri, ci = np.array(sp_z.get_triplet())
        nnz = len(ri)
        vals, targets, weights = [], [], []
        for k in range(N):
            for v, (i, j) in enumerate(zip(ri, ci)):
                ra = Acsr.indices[Acsr.indptr[k * n_z + i]:Acsr.indptr[k * n_z + i + 1]]
                va = Acsr.data[Acsr.indptr[k * n_z + i]:Acsr.indptr[k * n_z + i + 1]]
                rb = Acsr.indices[Acsr.indptr[k * n_z + j]:Acsr.indptr[k * n_z + j + 1]]
                vb = Acsr.data[Acsr.indptr[k * n_z + j]:Acsr.indptr[k * n_z + j + 1]]
                r, c = np.meshgrid(ra, rb, indexing="ij")
                w = np.outer(va, vb)
                r, c, w = r.ravel(), c.ravel(), w.ravel()
                if i == j:
                    keep = r <= c
                    r, c, w = r[keep], c[keep], w[keep]
                else:
                    w = np.where(r == c, 2.0 * w, w)
                vals.append(np.full(len(r), k * nnz + v))
                targets.append(np.minimum(r, c) * n + np.maximum(r, c))
                weights.append(w)
        if not vals:
            return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
        return np.concatenate(vals), np.concatenate(targets), np.concatenate(weights)

    def _point_hessian(self, grp: Group):
        """(z, p, w, lam, sigma, basis) -> M_k: chain rule through y = dyn(z), exact or GN."""
        curv_here = self.hessian == "exact" or (self.hessian == "exact-constraints" and grp.n_g > 0)
        key = self._key("point_hess", self.hessian, *grp.signature)
        if key not in self.cache:
            fns = self._fn("dyn")
            dyn, jac_dyn = fns["mo_dyn"], fns["jac_mo_dyn"]
            hf = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_hess"]
            curv = self._curvature_needed()
            local = self._fn("local", curv)["mo_hess_local" if curv else "mo_hess_local_gn"]
            z = ca.MX.sym("z", dyn.size1_in(0))
            p, w = ca.MX.sym("p", 2 + grp.n_params), ca.MX.sym("w")
            lam = ca.MX.sym("lam", grp.n_g)
            sigma = ca.MX.sym("sigma")
            basis = ca.MX.sym("basis", local.size1_in(5))
            y = dyn(z)
            jy = jac_dyn(z, ca.MX.zeros(jac_dyn.sparsity_in(1)))
            hyy, hyz, hzz, mu = hf(z, y, p, w, lam, sigma)
            if curv_here:
                c = self._fn("curv")["mo_dyn_curv"](z, mu)
            else:
                c = ca.MX.zeros(local.sparsity_in(4))
            M = local(jy, hyy, hyz, hzz, c, basis)
            self.cache[key] = ca.Function("mo_point_hess_" + _tag(grp), [z, p, w, lam, sigma, basis], [M])
        return self.cache[key]
