"""Reading motionopt's .npz files (solution.npz, reference.npz): plain arrays only, every problem
one line that names the file.

numpy's own messages for a file holding pickled objects advise loading it with `allow_pickle`,
which would run code from the file: our files never hold objects, so such a file is simply not one
of ours, and the message says that instead.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from .errors import UserError


def read_npz(path, what: str) -> dict:
    """{name: array} of the .npz file at `path`; UserError 'not a motionopt <what> file (...)'."""
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):  # a plain .npy array
            raise UserError(f"not a motionopt {what} file (a single .npy array, not an .npz archive)",
                            source=str(path))
        with data:
            return {name: np.array(data[name]) for name in data.files}
    except FileNotFoundError:
        raise UserError(f"{what} file not found", source=str(path)) from None
    except IsADirectoryError:
        raise UserError(f"expected a {what} .npz file, got a folder", source=str(path)) from None
    except ValueError as exc:
        why = ("it holds pickled Python objects, which motionopt never writes"
               if "pickle" in str(exc) else str(exc))
        raise UserError(f"not a motionopt {what} file ({why})", source=str(path)) from None
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        raise UserError(f"not a motionopt {what} file ({exc})", source=str(path)) from None
