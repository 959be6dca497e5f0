"""The values passed between stages: B-splines, `Solution` (solution.npz), `Reference` (reference.npz),
the summary.json contract, constraint rows (`Block`, from the problem and geometry to the optimizer)."""
