"""The Hessian modes of the NLP (`nlp.Transcription`, which documents them).

Kept out of the nlp package so that the study schema builds `solver.hessian` from them without
importing casadi.
"""

HESSIANS = ("exact", "gauss-newton", "exact-constraints", "limited-memory")
