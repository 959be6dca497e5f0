"""The Hessian modes of the NLP (`nlp.Transcription`, which documents them).

Kept out of nlp.py so that the study schema builds `solver.hessian` from them without importing
casadi.
"""

HESSIANS = ("exact", "gauss-newton", "exact-constraints", "limited-memory")
