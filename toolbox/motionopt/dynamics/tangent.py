"""From configuration to tangent space: d(q (+) dq)/d dq at dq = 0, to compare derivatives.

q has nq = nv + 1 entries with a free-flyer (the quaternion), so Jacobians taken with respect to q
are mapped to Pinocchio's tangent space by the chain rule: dtau/d dq = dtau/dq . T(q), T (nq, nv).
For pin.integrate (M exp(dq) on the base): dp/dv_lin = R(quat), dquat/dw = Q(quat)/2 with
Q the quaternion product quat (x) (w, 0); identity on the 1-dof joints.
"""

from __future__ import annotations

from . import spatial as sp


def integrate_jacobian(tree, q):
    """T(q) (nq, nv) such that q(+)dq = q + T(q) dq + O(|dq|^2); numpy or SX like q."""
    kind = sp.kind_of(q)
    qs = sp.elements(q, tree.nq)
    rows = [[0.0] * tree.nv for _ in range(tree.nq)]
    if tree.floating:
        x, y, z, w = qs[3:7]
        R = sp.l_quat_rotation(x, y, z, w)
        for i in range(3):
            for j in range(3):
                rows[i][j] = R[i][j]
        Q = [[w, -z, y], [z, w, -x], [-y, x, w], [-x, -y, -z]]
        for i in range(4):
            for j in range(3):
                rows[3 + i][3 + j] = 0.5 * Q[i][j]
        offset_q, offset_v = 7, 6
    else:
        offset_q, offset_v = 0, 0
    for k in range(tree.n_dof):
        rows[offset_q + k][offset_v + k] = 1.0
    if kind == sp.CASADI:  # sparse: only the entries that can be non-zero
        import casadi

        T = casadi.SX(tree.nq, tree.nv)
        for i, r in enumerate(rows):
            for j, e in enumerate(r):
                if not (isinstance(e, float) and e == 0.0):
                    T[i, j] = e
        return T
    import numpy as np

    return np.array([[float(e) for e in r] for r in rows])
