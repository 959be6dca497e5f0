"""Per-user cache folder (platformdirs) for generated C, compiled libraries and other derived files.

Entries are keyed by a content hash so a changed expression never reuses a stale library, and
nothing is ever written into the repository. `MOTIONOPT_CACHE_DIR` overrides the location.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def cache_root() -> Path:
    override = os.environ.get("MOTIONOPT_CACHE_DIR")
    if override:
        root = Path(override)
    else:
        import platformdirs

        root = Path(platformdirs.user_cache_dir("motionopt"))
    root.mkdir(parents=True, exist_ok=True)
    return root


def cache_dir(kind: str) -> Path:
    """Subfolder of the cache for one kind of entry (e.g. 'codegen', 'fmu-build')."""
    path = cache_root() / kind
    path.mkdir(parents=True, exist_ok=True)
    return path


def content_hash(*parts: str | bytes, length: int = 16) -> str:
    """Stable hex digest of the given text/bytes parts."""
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, str):
            part = part.encode("utf-8")
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()[:length]
