"""The Pinocchio twin of the symbolic dynamics: numerics of a motion (base, wrenches, friction, CoP,
the sampled reference)."""
