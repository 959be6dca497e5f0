"""The symbolic optimisation problem: decision-variable layout, per-point functions, named terms, NLP."""
