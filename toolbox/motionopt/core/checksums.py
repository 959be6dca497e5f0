"""Content checksums of a point's result files: recorded in its summary.json when the point
finishes, verified before a file is trusted (status, resume, warm starts, export, report,
dashboard), so a truncated or bit-flipped file is reported as corrupt instead of crashing a stage.

Logs are not vouched for (they are written while the point runs, and damage there loses nothing).
Files under `export/` (and simulated.npz) are vouched for but not essential: `motionopt export` may
rewrite them from reference.npz, so a difference there is reported, never a reason to solve the
point again.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from .errors import UserError

UNVOUCHED = ("summary.json", "point.log", "solve.log")
# rewritable from the point's other files by later commands (motionopt export; the simulate
# stage's simulated.npz): a difference is reported, the point is kept
DERIVED = ("export/", "simulated.npz")
CHUNK = 1 << 20


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(CHUNK), b""):
            h.update(block)
    return h.hexdigest()


def folder_checksums(folder: str | os.PathLike) -> dict[str, str]:
    """relative path -> sha256 of every regular file of a point folder it vouches for (sorted;
    hidden files, logs and summary.json excluded)."""
    folder = Path(folder)
    out = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if any(part.startswith(".") for part in rel.split("/")) or rel in UNVOUCHED:
            continue
        if path.is_file() and not path.is_symlink():
            out[rel] = file_sha256(path)
    return out


def verify_files(folder: str | os.PathLike, recorded: dict) -> tuple[list[str], list[str]]:
    """(essential problems, derived problems): one 'name: what' per file that is missing or whose
    content differs from its recorded checksum. Essential: the point's own results; derived: files
    under export/."""
    folder = Path(folder)
    essential, derived = [], []
    for rel, digest in recorded.items():
        path = folder / rel
        bucket = derived if rel.startswith(DERIVED) else essential
        try:
            if not path.is_file():
                bucket.append(f"{rel}: missing")
            elif file_sha256(path) != digest:
                bucket.append(f"{rel}: content differs from its checksum (truncated or modified)")
        except OSError as exc:
            bucket.append(f"{rel}: unreadable ({exc.strerror or exc})")
    return essential, derived


def verify_beside(path: str | os.PathLike) -> None:
    """UserError if the summary.json next to `path` records a checksum for it that its content
    does not match (nothing to check without such a summary)."""
    path = Path(path)
    summary = path.parent / "summary.json"
    try:
        recorded = json.loads(summary.read_text(encoding="utf-8")).get("files")
    except (OSError, ValueError, AttributeError):
        return
    if not isinstance(recorded, dict) or not isinstance(recorded.get(path.name), str):
        return
    try:
        actual = file_sha256(path)
    except OSError:
        return  # the reader reports the file itself
    if actual != recorded[path.name]:
        raise UserError("corrupt: its content differs from the checksum summary.json recorded when the "
                        "point finished (truncated or modified; `motionopt run` solves the point again)",
                        source=str(path))
