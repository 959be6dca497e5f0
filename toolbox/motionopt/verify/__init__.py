"""Dense verification of a solution with Pinocchio; the energy split."""
