"""Find files shipped inside installed distributions (URDFs, SRDFs, meshes) through package metadata.

Never a hard-coded site-packages path: `importlib.metadata` lists each distribution's files, and we
pick the one whose path ends with the requested suffix (cmeel packages put theirs under
`cmeel.prefix/share/...`, which the suffix match does not need to know).
"""

from __future__ import annotations

import importlib.metadata as metadata
from functools import lru_cache
from pathlib import Path, PurePosixPath

from ..core.errors import UserError


@lru_cache(maxsize=None)
def _distribution_files(distribution: str) -> tuple[tuple[str, Path], ...]:
    try:
        dist = metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        raise UserError(
            f"Python distribution '{distribution}' is not installed (pip install {distribution})"
        ) from None
    files = dist.files or []
    return tuple((str(PurePosixPath(str(f))), Path(dist.locate_file(f))) for f in files)


def packaged_file(distribution: str, suffix: str) -> Path:
    """Absolute path of the file of `distribution` whose recorded path ends with `suffix`."""
    suffix = str(PurePosixPath(suffix)).lstrip("/")
    matches = [path for rel, path in _distribution_files(distribution)
               if rel == suffix or rel.endswith("/" + suffix)]
    if not matches:
        raise UserError(f"distribution '{distribution}' has no file ending in '{suffix}'")
    if len(matches) > 1:
        raise UserError(
            f"'{suffix}' is ambiguous in distribution '{distribution}' ({len(matches)} files); "
            "give more of its path"
        )
    return matches[0]


def package_root_for(urdf: Path, package: str) -> str | None:
    """Directory that contains the ROS package folder `package` above `urdf` (for package:// URIs)."""
    for parent in urdf.parents:
        if parent.name == package:
            return str(parent.parent)
    return None
