"""The optimisation problem as a description: layout, per-point symbols, named terms (NLP: optimize/nlp)."""
