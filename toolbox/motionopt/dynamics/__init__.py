"""Symbolic rigid-body dynamics in CasADi SX, checked against Pinocchio.

Modules: `spatial` (spatial algebra on floats or SX), `tree` (numeric tree data from a
pinocchio.Model), `joints` (1-dof joint motions), `rnea` (inverse dynamics, frames, centre of mass,
floating base from a support frame), `friction` (joint friction and energy, paper eqs. 4-5),
`tangent` (configuration-to-tangent chain rule), `functions` (named, cached casadi Functions per
robot), `codegen` (compiled Functions in the per-user cache), `check` (comparison with Pinocchio).
Import the submodule you need; nothing heavy is imported here.
"""
