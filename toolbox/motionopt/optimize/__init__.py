"""The optimizer: the transcription of a `MotionProblem` into an NLP (CasADi), compiled per-point
libraries, IPOPT options and the solve, static postures."""
