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

The package, in the order a transcription is made: `groups` (the points and what is evaluated at
them), `maps` (z = A x + b, local coefficients and their scatter into x; `GroupMap`), `functions`
(the per-point Functions: symbolic build, compile scheduling, cache), `derivatives` (grad_f,
jac_g), `hessian` (hess_lag), `transcription` (`Transcription`, the NLP assembled from them).
"""

from .groups import Group, _tag, make_groups, trapezoid_weights
from .maps import GroupMap
from .transcription import Transcription

__all__ = ["Group", "GroupMap", "Transcription", "make_groups", "trapezoid_weights"]
