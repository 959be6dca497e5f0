"""The NLP's first derivatives (grad_f and jac_g for nlpsol): per-point gradients and Jacobians in
local coefficients (the dynamics' reverse mode and Jacobian only where needed), summed into x by
the constant scatter maps; a separate group's z-space Jacobians go to x by its point map A."""

from __future__ import annotations

import casadi as ca
import numpy as np

from .groups import _tag


class Derivatives:
    """grad_f and jac_g of a `Transcription` (a mixin: uses its per-point Functions,
    `FunctionFactory`, and its maps, `PointMaps`)."""

    def _time_gradient(self) -> ca.DM:
        e = np.zeros(self.n_x)
        if self.layout.free_time:
            e[self.layout.time_index] = self.time_cost
        return ca.DM(e)

    def grad_f_function(self) -> ca.Function:
        """grad_f for nlpsol: (x, p) -> (f, grad_f_x), from the per-point gradients."""
        x, p = self.x, self.p
        f, grad = 0, self._time_gradient()
        for gm in self.maps:
            grp = gm.group
            if grp.separate:
                continue  # rows only
            N = len(grp.s)
            point = self._point_gradient(grp)
            OBJ, GL = self._mapped(point, N, heavy=False)(gm.Z, self._p(grp, p), ca.DM(grp.w).T,
                                                          gm.basis)
            f = f + ca.sum2(OBJ)
            grad = grad + ca.mtimes(self._scatter(gm.starts).T, ca.vec(GL))
        if self.time_cost:
            f = f + self.time_cost * (x[self.layout.time_index] if self.layout.free_time
                                      else self.problem.duration)
        return ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad_f_x"])

    def jac_g_function(self) -> ca.Function:
        """jac_g for nlpsol: (x, p) -> (g, jac_g_x): per-point Jacobians in local coefficients,
        scattered to x. The dynamics' Jacobian is evaluated only at points with constraints."""
        x, p = self.x, self.p
        g_parts = [self.linear_g] if self.n_linear_g else []
        J_parts = [ca.jacobian(self.linear_g, x)] if self.n_linear_g else []
        jac_dyn = self._fn("dyn")["jac_mo_dyn"]
        out_y = ca.MX.zeros(jac_dyn.sparsity_in(1))
        L = self.n_local
        for gm in self.maps:
            grp = gm.group
            if not grp.n_g:
                continue
            N = len(grp.s)
            if grp.separate:  # z-space Jacobians, mapped to x by the point map A
                fj = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_jac"]
                G, JZ = self._mapped(fj, N)(gm.Z, self._p(grp, p))
                g_parts.append(ca.vec(G))
                blocks = ca.diagcat(*ca.horzsplit(JZ, gm.n_z)) if N > 1 else JZ
                J_parts.append(ca.mtimes(blocks, gm.A))
                continue
            point = self._point_jacobian(grp, jac_dyn, out_y)
            G, JL = self._mapped(point, N)(gm.Z, self._p(grp, p), ca.DM(grp.w).T, gm.basis)
            g_parts.append(ca.vec(G))
            blocks = ca.diagcat(*ca.horzsplit(JL, L)) if N > 1 else JL
            J_parts.append(ca.mtimes(blocks, self._scatter(gm.starts)))
        g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        J = ca.vertcat(*J_parts) if J_parts else ca.MX(0, self.n_x)
        return ca.Function("nlp_jac_g", [x, p], [g, J], ["x", "p"], ["g", "jac_g_x"])

    def _group_jacobian(self, grp, z, y, p, w) -> dict:
        """{output name: MX} of jac_mo_<tag> at (z, y, p, w) (jac_obj_z, jac_g_y, ...)."""
        fns = self._fn("group", *grp.signature)
        f, jf = fns["mo_" + _tag(grp)], fns["jac_mo_" + _tag(grp)]
        outs = jf(z, y, p, w, *(ca.MX.zeros(jf.sparsity_in(i)) for i in (4, 5)))
        obj, g = f(z, y, p, w)
        return {"obj": obj, "g": g, **dict(zip(jf.name_out(), outs))}

    def _point_gradient(self, grp):
        """(z, p, w, basis) -> (obj, d obj / d local) = Lk^T (d obj/dz + Jy^T d obj/dy), the
        second term by the dynamics' reverse mode (adj1_mo_dyn)."""
        key = self._key("point_grad", *grp.signature)
        if key not in self.cache:
            fns = self._fn("dyn")
            dyn, adj = fns["mo_dyn"], fns["adj1_mo_dyn"]
            z = ca.MX.sym("z", dyn.size1_in(0))
            p, w = ca.MX.sym("p", 2 + grp.n_params), ca.MX.sym("w")
            basis = ca.MX.sym("basis", 3 * (self.problem.spline.degree + 1))
            y = dyn(z)
            d = self._group_jacobian(grp, z, y, p, w)
            obj = d["obj"]
            grad = d["jac_obj_z"].T + adj(z, y, ca.densify(d["jac_obj_y"].T))
            self.cache[key] = ca.Function("mo_point_grad_" + _tag(grp), [z, p, w, basis],
                                          [obj, self._local_transpose_times(grad, basis)])
        return self.cache[key]

    def _point_jacobian(self, grp, jac_dyn, out_y):
        """(z, p, w, basis) -> (g, d g / d local) = (dg/dz + dg/dy Jy) Lk."""
        key = self._key("point_jac", *grp.signature)
        if key not in self.cache:
            dyn = self._fn("dyn")["mo_dyn"]
            z = ca.MX.sym("z", dyn.size1_in(0))
            p, w = ca.MX.sym("p", 2 + grp.n_params), ca.MX.sym("w")
            basis = ca.MX.sym("basis", 3 * (self.problem.spline.degree + 1))
            d = self._group_jacobian(grp, z, dyn(z), p, w)
            g = d["g"]
            dg = d["jac_g_z"] + ca.mtimes(d["jac_g_y"], jac_dyn(z, out_y))
            self.cache[key] = ca.Function("mo_point_jac_" + _tag(grp), [z, p, w, basis],
                                          [g, ca.mtimes(dg, self._local_matrix(basis))])
        return self.cache[key]
