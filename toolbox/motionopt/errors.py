"""One exception type for mistakes a user can fix (bad file, unknown name, impossible limit).

The CLI prints these as one line and exits 2; anything else is a bug and keeps its traceback.
"""


class UserError(Exception):
    """A problem in the user's input, with a message that names the file and the field."""

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.source = source
        self.field = field
        parts = []
        if source:
            parts.append(str(source))
        if field:
            parts.append(field)
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class SolverFailure(Exception):
    """The optimizer ran but did not produce a converged motion (result still written)."""
