"""One exception type for mistakes a user can fix (bad file, unknown name, impossible limit).

The CLI prints these as one line and exits 2 (a `StorageError`, a disk that refused a write, exits
1); anything else is a bug and keeps its traceback.
"""

import errno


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


def dotted_path(path: tuple) -> str:
    """("constraints", 3, "frame") -> "constraints[3].frame": how messages name a field.

    Here, at the bottom layer, because `FieldError` needs it and `yamlio` imports this module
    (yamlio re-exports it for its callers)."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


class FieldError(UserError):
    """A UserError about one field of a study or robot file, located by its path.

    `path` is a tuple of keys/indices from the file's root (e.g. ("constraints", 3, "frame")); the
    study loader turns it into "file:line: constraints[3].frame: message".
    """

    def __init__(self, path: tuple, message: str):
        self.path = tuple(path)
        self.message = message
        super().__init__(message, field=dotted_path(self.path) or None)


def did_you_mean(name, choices) -> str:
    """' (did you mean 'x'?)' for the closest of `choices` to `name`, or ''."""
    from difflib import get_close_matches

    hint = get_close_matches(str(name), [str(c) for c in choices], n=1)
    return f" (did you mean '{hint[0]}'?)" if hint else ""


# The disk refused to hold more: full, over quota, file too large for the limits, read-only.
STORAGE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS})


class StorageError(UserError):
    """A write the disk refused (full, quota, read-only), naming the path: one line, exit 1.

    Nothing finished is lost by one (results are written atomically, summary.json last); the
    point being written stays unfinished and is solved again once there is space."""


def storage_error(exc: BaseException, path=None) -> "StorageError | None":
    """The StorageError an exception stands for (an OSError with a storage errno), else None."""
    if isinstance(exc, StorageError):
        return exc
    if isinstance(exc, OSError) and exc.errno in STORAGE_ERRNOS:
        where = path if path is not None else exc.filename
        return StorageError(f"cannot write: {exc.strerror or exc} (nothing finished is lost; free "
                            "space and run again)", source=str(where) if where else None)
    return None
