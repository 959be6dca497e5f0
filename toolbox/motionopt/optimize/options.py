"""The optimize stage's option choices and value rules, light (no casadi): the study schema's
`solver` section (study/stages.py) builds its `Literal`s and checks from them, so a value added
here is accepted there and a value refused here is refused when the study loads.

The Hessian modes are the NLP's (`nlp.Transcription` documents them); the start choices are
`optimize.guess`'s; the allow-list of IPOPT options a study may set is `ipopt_options` (its
rules, re-exported here so the schema asks one module).
"""

from .ipopt_options import LINEAR_SOLVERS, check_option  # noqa: F401 (the schema's rules)

HESSIANS = ("exact", "gauss-newton", "exact-constraints", "limited-memory")
DEFAULT_HESSIAN = HESSIANS[0]
GUESSES = ("straight_line", "kinematic")
DEFAULT_GUESS = GUESSES[0]  # the earlier behaviour: out of the point hash (study.schema.LATER_OPTIONS)

# a solved posture (the schema's `postures:` entries, optimize/posture.py)
POSTURE = {"torque_scale": 0.8}  # static torques within this fraction of u_max
POSTURE_TARGET = {"axes": "xyz"}
