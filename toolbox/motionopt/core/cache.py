"""Per-user cache folder (platformdirs) for generated C, compiled libraries and other derived files.

Entries are keyed by a content hash so a changed expression never reuses a stale library, and
nothing is ever written into the repository. `MOTIONOPT_CACHE_DIR` overrides the location.
"""

from __future__ import annotations

import hashlib
import os
import sys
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


# ---- integrity of cached files --------------------------------------------------------------
# A cached library is loaded with dlopen (casadi.external): a truncated .so kills the process with
# SIGBUS, a garbage one fails with "Cannot load shared library", and both would stay in the cache
# for every later point. So each build records the sha256 of what it wrote, and the file is checked
# against it before it is loaded; a damaged file is removed, rebuilt by the caller, and reported.


def _sidecar(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def record_hash(built: Path, final: Path | None = None) -> None:
    """Record the sha256 of `built` (a freshly built file) for the cache entry `final` (default:
    the same path). Written before the file is moved into place, atomically."""
    from .atomic import write_text_atomic
    from .checksums import file_sha256

    write_text_atomic(_sidecar(Path(final or built)), file_sha256(built) + "\n")


def elf_complete(path: Path) -> bool:
    """Whether an ELF file holds every byte its header promises (a truncated shared object does
    not); True for files that are not ELF (other platforms' formats are not checked here)."""
    import struct

    with open(path, "rb") as fh:
        head = fh.read(64)
        size = fh.seek(0, os.SEEK_END)
    if head[:4] != b"\x7fELF":
        return not sys.platform.startswith("linux")
    if len(head) < 64 or head[4] not in (1, 2) or head[5] not in (1, 2):
        return False
    end = "<" if head[5] == 1 else ">"
    if head[4] == 2:
        phoff, shoff = struct.unpack_from(end + "QQ", head, 0x20)
        phentsize, phnum, shentsize, shnum = struct.unpack_from(end + "HHHH", head, 0x36)
    else:
        phoff, shoff = struct.unpack_from(end + "II", head, 0x1C)
        phentsize, phnum, shentsize, shnum = struct.unpack_from(end + "HHHH", head, 0x2A)
    return size >= phoff + phentsize * phnum and size >= shoff + shentsize * shnum and size > 64


def verify_cached(path: Path, *, what: str = "cached library") -> bool:
    """True if `path` exists and matches the hash recorded when it was built; a file built before
    hashes were recorded is adopted when it is a complete ELF object. A damaged file is removed
    (with its record) and reported on stderr; False tells the caller to build it again."""
    from .checksums import file_sha256

    path = Path(path)
    if not path.is_file():
        return False
    try:
        recorded = _sidecar(path).read_text(encoding="utf-8").strip()
    except FileNotFoundError:
        recorded = None
    except OSError:
        recorded = ""
    try:
        actual = file_sha256(path)
        if recorded is None:
            if elf_complete(path):
                record_hash(path)
                return True
            problem = "not a complete shared object"
        elif actual == recorded:
            return True
        else:
            problem = "its content differs from the hash recorded when it was built"
    except OSError as exc:
        problem = f"unreadable ({exc.strerror or exc})"
    print(f"motionopt: {what} {path} is damaged ({problem}): rebuilding it", file=sys.stderr, flush=True)
    for stale in (path, _sidecar(path)):
        try:
            stale.unlink()
        except FileNotFoundError:
            pass
    return False
