"""motionopt: optimal whole-body motions for robots.

Stages (each reads the previous stage's saved result): study YAML -> validated config ->
symbolic problem -> IPOPT -> result store -> post-processing -> exports and dashboards.
Heavy dependencies (casadi, pinocchio, rerun, ...) are imported by the stage that needs them,
never here, so `import motionopt` and `motionopt --help` stay instant.
"""

__version__ = "0.1.0"
