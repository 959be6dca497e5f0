"""Diagonal scaling of the decision variables, x = D * x_scaled, from the Hessian at the start.

Why: IPOPT convexifies an indefinite Hessian by adding delta * I. On the humanoid the objective's
curvature spans three to four orders of magnitude between variables (support-leg coefficients
against wrist or head ones), so a delta large enough for the legs' negative curvature freezes the
light joints, which then crawl for hundreds of iterations. In variables scaled to unit curvature
the same delta is proportional to each variable's own curvature. IPOPT scales f and g itself
(gradient-based) but not x, so the transcription's Functions are wrapped here.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

SCALINGS = ("hessian", "none")


def hessian_scaling(hess: ca.Function, x0: np.ndarray, p, n_g: int, limit: float = 100.0) -> np.ndarray:
    """D = sqrt(median(h) / h_i) for the diagonal h of the objective's Hessian at x0 (variables
    with no curvature there keep 1), clipped to [1/limit, limit]: the typical variable keeps its
    unit, the others get the typical curvature."""
    H = ca.DM(hess(x0, p, 1.0, np.zeros(n_g)))
    h = np.abs(np.array(ca.diag(H).full()).ravel())
    D = np.ones(len(h))
    curved = h > 1e-12 * max(float(h.max()), 1e-300)
    if curved.any():
        D[curved] = np.sqrt(np.median(h[curved]) / h[curved])
    return np.clip(D, 1.0 / limit, limit)


class ScaledNLP:
    """The NLP in x_scaled = x / D with its derivative Functions (chain rule through diag(D)),
    under the names and output names nlpsol expects from user derivative Functions."""

    def __init__(self, x: ca.MX, p: ca.MX, f: ca.MX, g: ca.MX, functions: dict, D: np.ndarray):
        self.D = np.asarray(D, float)
        n = len(self.D)
        Dm = ca.DM(self.D)
        Ddiag = ca.diag(Dm)  # sparse diagonal: products keep J's and H's sparsity
        xs = ca.MX.sym("x", n)
        xu = Dm * xs
        fg = ca.Function("fg", [x, p], [f, g])
        f_s, g_s = fg(xu, p)
        self.nlp = {"x": xs, "p": p, "f": f_s, "g": g_s}
        self.functions = {}
        grad = functions.get("grad_f")
        if grad is not None:
            fv, gr = grad(xu, p)
            self.functions["grad_f"] = ca.Function("nlp_grad_f", [xs, p], [fv, Dm * gr], ["x", "p"],
                                                   ["f", "grad_f_x"])
        jac = functions.get("jac_g")
        if jac is not None:
            gv, J = jac(xu, p)
            self.functions["jac_g"] = ca.Function("nlp_jac_g", [xs, p], [gv, ca.mtimes(J, Ddiag)],
                                                  ["x", "p"], ["g", "jac_g_x"])
        hess = functions.get("hess_lag")
        if hess is not None:
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", g.numel())
            H = hess(xu, p, lam_f, lam_g)
            self.functions["hess_lag"] = ca.Function(
                "nlp_hess_l", [xs, p, lam_f, lam_g], [ca.mtimes(Ddiag, ca.mtimes(H, Ddiag))],
                ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])

    # conversions between the user's variables and IPOPT's
    def to_scaled(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, float) / self.D

    def from_scaled(self, xs: np.ndarray) -> np.ndarray:
        return np.asarray(xs, float) * self.D

    def bound_multipliers_to_scaled(self, lam_x: np.ndarray) -> np.ndarray:
        """d L / d x_scaled = D * d L / d x."""
        return np.asarray(lam_x, float) * self.D

    def bound_multipliers_from_scaled(self, lam_xs: np.ndarray) -> np.ndarray:
        return np.asarray(lam_xs, float) / self.D
