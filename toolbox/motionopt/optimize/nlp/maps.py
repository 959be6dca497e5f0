"""Linear maps between the decision vector x and the per-point inputs: the point map z = A x + b of
a group's points, each point's local coefficients (the degree+1 spline coefficients whose basis
functions are non-zero there, per joint and wrench component, plus T), their map Lk to z and their
scatter into x; `GroupMap`, what the NLP keeps of one group."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from .groups import Group


def _sparse_sum(rows, cols, vals, shape) -> ca.DM:
    """Sparse DM from triplets, duplicates summed (tied coefficients add their basis values)."""
    from scipy.sparse import coo_matrix

    m = coo_matrix((np.asarray(vals, float), (np.asarray(rows, int), np.asarray(cols, int))),
                   shape=shape).tocsc()
    m.sum_duplicates()
    m.eliminate_zeros()
    sp = ca.Sparsity(shape[0], shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(sp, m.data.tolist())


def _sparse_dm(M: np.ndarray) -> ca.DM:
    """DM with the structural zeros of M dropped: a dense DM of a 0/1 map would make every
    row built from it depend on every variable (dense Jacobian rows, dense KKT fill)."""
    r, c = np.nonzero(M)
    return _sparse_sum(r, c, M[r, c], M.shape)


class GroupMap(NamedTuple):
    """One group of points in the NLP (`Transcription.maps`, in the order of `groups`)."""

    group: Group
    A: ca.DM  # (n_z * N, n_x): z = A x + b, the points' z stacked (`PointMaps.point_map`)
    b: ca.DM
    n_z: int  # per-point input size (a separate block's own variables included)
    Z: ca.MX  # (n_z, N): the points' inputs as functions of the NLP's x
    Y: ca.MX | None  # the dynamics' outputs at the points (None for a separate group)
    starts: np.ndarray  # (N,) first local coefficient of each point (`PointMaps.local_basis`)
    basis: ca.DM  # (3 (degree+1), N): the basis values at the points


class PointMaps:
    """The linear maps of a `Transcription` (a mixin: reads `problem`, `layout` and `n_x`).
    `_local_matrix`'s source is part of the local assembly's library keys (`_code_key`)."""

    @property
    def n_local(self) -> int:
        lay, p = self.layout, self.problem.spline.degree
        return (p + 1) * (lay.n_joints + 6 * len(lay.wrench_contacts)) + 1

    def _local_matrix(self, basis):
        """(n_z, n_local): z = Lk @ (local coefficients) + constants, Lk from the basis values
        (3 (degree+1): the basis functions' values and first two s-derivatives at the point), as
        a sum of constant 0/1 maps scaled by the basis values (SX or MX, like `basis`)."""
        if "local_maps" not in self.cache:
            lay, p = self.layout, self.problem.spline.degree
            nb, n, n_w = p + 1, lay.n_joints, 6 * len(lay.wrench_contacts)
            n_z = 3 * n + n_w + 1
            maps = []
            for k in range(3 * nb):
                d, i = divmod(k, nb)
                rows = [d * n + j for j in range(n)]
                cols = [i * n + j for j in range(n)]
                if d == 0:  # wrench component c of contact c // 6 (values only)
                    for c in range(n_w):
                        m, comp = divmod(c, 6)
                        rows.append(3 * n + c)
                        cols.append(nb * n + m * 6 * nb + 6 * i + comp)
                maps.append(_sparse_sum(rows, cols, np.ones(len(rows)), (n_z, self.n_local)))
            self.cache["local_maps"] = (maps, _sparse_sum([n_z - 1], [self.n_local - 1], [1.0],
                                                          (n_z, self.n_local)))
        maps, time_map = self.cache["local_maps"]
        Lk = time_map
        for k, E in enumerate(maps):
            Lk = Lk + basis[k] * E
        return Lk

    def _local_transpose_times(self, v, basis):
        """Lk^T v for a column v (n_z,) without forming Lk: Lk is (B_d (x) I) per derivative order
        d, so its joint part is vec(V B) with V = [v_q v_qd v_qdd] (n_joints x 3) and B the
        (3 x degree+1) basis values; a wrench component only takes the values (d = 0). A few MX
        operations instead of a (n_z x n_local) product (the MX virtual machine pays per operation)."""
        lay = self.layout
        nb, n = self.problem.spline.degree + 1, lay.n_joints
        B = ca.reshape(basis, nb, 3).T  # (3, nb): row d = the d-th derivative's basis values
        parts = [ca.vec(ca.mtimes(ca.reshape(v[:3 * n], n, 3), B))]
        for m in range(len(lay.wrench_contacts)):
            vw = v[3 * n + 6 * m: 3 * n + 6 * m + 6]
            parts.append(ca.vec(ca.mtimes(vw, B[0, :])))
        parts.append(v[v.numel() - 1])
        return ca.vertcat(*parts)

    def point_map(self, s: np.ndarray, aux: tuple[int, int] = (0, 0)):
        """Sparse A (n_z*N, n_x) and b with z_k stacked: z = A x + b (z_k contiguous). `aux`:
        (first x index, count per point) of a separate block's own variables, appended to each
        z_k (n_z then counts them)."""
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
                for i in np.flatnonzero(Bw[k]):
                    for comp in range(6):
                        col = lay.wrench_index(m, i, comp)
                        if col >= 0:  # -1: a coefficient fixed at zero (outside the stance)
                            rows.append(base + 3 * n + 6 * m + comp)
                            cols.append(col)
                            vals.append(Bw[k, i])
            if lay.free_time:
                rows.append(base + n_z - 1)
                cols.append(lay.time_index)
                vals.append(1.0)
            else:
                b[base + n_z - 1] = prob.duration
        start, n_aux = aux
        if n_aux:  # z_k grows by the point's own variables: re-index its rows
            rows = np.asarray(rows, int)
            k, r = np.divmod(rows, n_z)
            rows = list(k * (n_z + n_aux) + r) + [k_ * (n_z + n_aux) + n_z + i
                                                  for k_ in range(N) for i in range(n_aux)]
            cols = list(cols) + [start + k_ * n_aux + i for k_ in range(N) for i in range(n_aux)]
            vals = list(vals) + [1.0] * (N * n_aux)
            b = np.concatenate([np.concatenate([b[k_ * n_z:(k_ + 1) * n_z], np.zeros(n_aux)])
                                for k_ in range(N)])
            n_z += n_aux
        return _sparse_sum(rows, cols, vals, (n_z * N, self.n_x)), ca.DM(b), n_z

    def local_basis(self, s: np.ndarray):
        """(starts (N,), basis (3 (degree+1), N)): per point the first index of its degree+1
        non-zero basis functions and their values and s-derivatives (the `basis` input)."""
        spline = self.problem.spline
        nb = spline.degree + 1
        B = [spline.basis(s, d) for d in range(3)]
        starts = np.zeros(len(s), int)
        vals = np.zeros((3 * nb, len(s)))
        for k in range(len(s)):
            nz = np.flatnonzero(np.any([np.abs(Bd[k]) > 0 for Bd in B], axis=0))
            start = min(int(nz.min()) if nz.size else 0, spline.n - nb)
            if nz.size and nz.max() >= start + nb:
                raise AssertionError("B-spline basis with more than degree+1 non-zero functions")
            starts[k] = start
            for d in range(3):
                vals[d * nb:(d + 1) * nb, k] = B[d][k, start:start + nb]
        return starts, vals

    def local_to_x(self, start: int) -> np.ndarray:
        """x index of each local coefficient at a point whose basis starts at `start` (-1: constant)."""
        lay = self.layout
        nb = self.problem.spline.degree + 1
        n = lay.n_joints
        out = np.full(self.n_local, -1, int)
        for i in range(nb):
            for j in range(n):
                cols = np.flatnonzero(lay.P[(start + i) * n + j])
                if cols.size:
                    out[i * n + j] = cols[0]
        for m in range(len(lay.wrench_contacts)):
            for i in range(nb):
                for comp in range(6):
                    out[nb * n + m * 6 * nb + 6 * i + comp] = lay.wrench_index(m, start + i, comp)
        if lay.free_time:
            out[-1] = lay.time_index
        return out

    def _scatter(self, starts) -> ca.DM:
        """(len(starts) * n_local, n_x) 0/1: stacked local coefficients -> x."""
        rows, cols = [], []
        L = self.n_local
        for k, start in enumerate(starts):
            idx = self.local_to_x(int(start))
            keep = np.flatnonzero(idx >= 0)
            rows.extend(k * L + keep)
            cols.extend(idx[keep])
        return _sparse_sum(rows, cols, np.ones(len(rows)), (len(starts) * L, self.n_x))
