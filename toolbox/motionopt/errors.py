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


class FieldError(UserError):
    """A UserError about one field of a study or robot file, located by its path.

    `path` is a tuple of keys/indices from the file's root (e.g. ("constraints", 3, "frame")); the
    study loader turns it into "file:line: constraints[3].frame: message".
    """

    def __init__(self, path: tuple, message: str):
        from .yamlio import dotted_path

        self.path = tuple(path)
        self.message = message
        super().__init__(message, field=dotted_path(self.path) or None)


def did_you_mean(name, choices) -> str:
    """' (did you mean 'x'?)' for the closest of `choices` to `name`, or ''."""
    from difflib import get_close_matches

    hint = get_close_matches(str(name), [str(c) for c in choices], n=1)
    return f" (did you mean '{hint[0]}'?)" if hint else ""
