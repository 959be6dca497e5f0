"""One JSON clean-up for every file the toolbox writes (post.json, summary.json, study.json).

The post stage and the study store had a twin each; this is the one both use. It imports no
numpy: numpy scalars and arrays are recognised by their `tolist`, so the store stays light.
"""

from __future__ import annotations

import math
import os
from typing import Any


def json_safe(value: Any) -> Any:
    """Plain JSON types: numpy to Python, tuples to lists, NaN / inf to None, keys and paths to str.

    Anything else becomes its `str` (a report never fails to write over one odd value)."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, os.PathLike):
        return str(value)
    tolist = getattr(value, "tolist", None)  # numpy scalars and arrays
    if callable(tolist):
        return json_safe(tolist())
    return str(value)
