"""Assemble a trajectory-source FMU: generated files + the fixed C sources of export/src/, compiled
for this platform with the C compiler (a direct compiler call, cached by content hash), zipped
atomically.

Why a direct compiler call and not fmpy.build / CMake: one `cc` command compiles the three C files
in well under a second with our exact warning flags (-Wall -Wextra -Werror) and hidden visibility,
needs no CMake, and its inputs (sources, flags, compiler version) are easy to hash for the cache.
The FMU still carries everything an importer needs to rebuild it: `sources/` with every C file,
`buildDescription.xml` (FMI 3) or `<SourceFiles>` in modelDescription.xml (FMI 2); the tests
rebuild both versions with fmpy.build (CMake) to prove it.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from ...core.atomic import atomic_path
from ...core.cache import cache_dir, content_hash, record_hash, verify_cached
from ...core.errors import UserError
from .description import HEADERS, FmuDescription, describe
from .table import PLANT_FILE, TABLE_FILE

COMPILE_FLAGS = ("-std=c99", "-O1", "-fPIC", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def c_sources_dir() -> Path:
    """export/src of the source tree (or $MOTIONOPT_FMU_SOURCES)."""
    override = os.environ.get("MOTIONOPT_FMU_SOURCES")
    path = Path(override) if override else Path(__file__).resolve().parents[4] / "export" / "src"
    if not (path / "mo_model.c").is_file():
        raise UserError("FMU C sources not found (set MOTIONOPT_FMU_SOURCES to motionopt's export/src)",
                        source=str(path))
    return path


def fmi_headers_dir() -> Path:
    """The FMI 2.0 / 3.0 standard headers shipped with fmpy."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file() or not (path / "fmi3Functions.h").is_file():
        raise UserError("FMI headers not found in the fmpy installation", source=str(path))
    return path


def find_compiler() -> list[str]:
    """The C compiler command: $CC, else cc, gcc or clang on PATH."""
    env = os.environ.get("CC")
    if env:
        cmd = shlex.split(env)
        if cmd and shutil.which(cmd[0]):
            return cmd
        raise UserError(f"C compiler {env!r} (from $CC) not found; install one or use --source-only",
                        field="CC")
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return [found]
    raise UserError("no C compiler found to build the FMU binary (install gcc or set CC); "
                    "use --source-only for an FMU with sources only", field="CC")


def binary_location(version: int) -> tuple[str, str, tuple[str, ...]]:
    """(binaries/ subfolder, library suffix, link flags) for this platform."""
    import fmpy

    folder = fmpy.platform if version == 2 else fmpy.platform_tuple
    if sys.platform.startswith("linux"):
        return folder, ".so", ("-shared",)
    if sys.platform == "darwin":
        return folder, ".dylib", ("-dynamiclib",)
    raise UserError(f"building FMU binaries on {sys.platform} is not supported; use --source-only",
                    field="platform")


def _compiler_identity(cc: list[str]) -> str:
    try:
        out = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise UserError(f"C compiler {cc[0]} does not run ({exc})", field="CC") from None
    return (out.stdout or out.stderr).splitlines()[0] if (out.stdout or out.stderr) else cc[0]


def compile_binary(desc: FmuDescription, sources: dict[str, bytes], *, extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile `sources` (file name -> content) into the platform library of `desc`, in the
    per-user cache keyed by the content hash of everything that goes into it; return its path."""
    cc = find_compiler()
    folder, suffix, link = binary_location(desc.version)
    headers = fmi_headers_dir()
    flags = (*COMPILE_FLAGS, *link, *extra_flags)
    header_text = b"".join((headers / f"fmi{desc.version}{n}.h").read_bytes()
                           for n in (("Functions", "FunctionTypes", "TypesPlatform") if desc.version == 2
                                     else ("Functions", "FunctionTypes", "PlatformTypes")))
    parts = [_compiler_identity(cc), " ".join(cc), " ".join(flags), folder, header_text]
    for name in sorted(sources):
        parts += [name, sources[name]]
    key = content_hash(*parts, length=24)
    root = cache_dir("fmu-build")
    entry = root / key
    library = entry / f"{desc.model_identifier}{suffix}"
    if verify_cached(library, what="cached FMU binary"):
        return library
    shutil.rmtree(entry, ignore_errors=True)  # damaged or partial: built again below
    work = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
    try:
        src = work / "sources"
        src.mkdir()
        for name, content in sources.items():
            (src / name).write_bytes(content)
        c_files = [str(src / n) for n in desc.source_files]
        cmd = [*cc, *flags, "-I", str(src), "-I", str(headers), *c_files, "-o",
               str(work / library.name), "-lm"]
        (work / "command.txt").write_text(shlex.join(cmd) + "\n")
        try:
            result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise UserError(f"C compiler failed to run ({exc})", field="CC") from None
        (work / "build.log").write_text(result.stdout + result.stderr)
        if result.returncode == 0:
            record_hash(work / library.name, work / library.name)
        if result.returncode != 0:
            log = root / f"{key}.failed.log"
            log.write_text(shlex.join(cmd) + "\n" + result.stdout + result.stderr)
            first = next((ln for ln in result.stderr.splitlines() if "error" in ln), result.stderr.strip()[:300])
            raise UserError(f"C compiler failed building the FMU binary: {first}", source=str(log))
        try:
            os.replace(work, entry)
        except OSError:  # another process built the same entry meanwhile
            if not library.is_file():
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)  # nothing left after a successful rename
    return library


def fmu_files(desc: FmuDescription) -> dict[str, bytes]:
    """Every file of the FMU except the binary: archive path -> content."""
    src_dir = c_sources_dir()
    sources = {name: (src_dir / name).read_bytes() for name in (*desc.source_files, *HEADERS)}
    sources["mo_config.h"] = desc.config_header().encode()
    files = {"modelDescription.xml": desc.model_description_xml().encode(),
             f"resources/{TABLE_FILE}": desc.table}
    for name, content in sources.items():
        files[f"sources/{name}"] = content
    if desc.version == 3:
        files["sources/buildDescription.xml"] = desc.build_description_xml().encode()
    files["sources/README.md"] = _sources_readme(desc).encode()
    return files


def _sources_readme(desc: FmuDescription) -> str:
    c_files = " ".join(desc.source_files)
    return (
        f"# Sources of {desc.model_identifier} (FMI {desc.version}.0 Co-Simulation)\n\n"
        "Generated by motionopt. `mo_config.h` is generated from the FMU's signal description; the\n"
        "other files are motionopt's fixed FMI glue (export/src). Rebuild with any C99 compiler and\n"
        f"the FMI {desc.version}.0 standard headers (fmi{desc.version}Functions.h and the headers it includes):\n\n"
        f"    cc -std=c99 -O2 -fPIC -shared -I. -I<fmi-headers> {c_files} -o {desc.model_identifier}.so -lm\n\n"
        "The table played by the FMU is `resources/table.motab` (format described in mo_table.h).\n"
    )


def write_fmu(path: str | os.PathLike, files: dict[str, bytes]) -> Path:
    """Zip `files` into `path` atomically (fixed timestamps: same content, same bytes)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(files):
                info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, files[name])
    return path


def build_fmu(reference, path: str | os.PathLike, *, version: int = 2, interpolation: str = "hermite",
              end: str = "hold", time_offset: float = 0.0, source_only: bool = False,
              include_wrenches: bool = True, joint_units: dict[str, str] | None = None,
              model_identifier: str | None = None) -> Path:
    """Write the trajectory-source FMU of `reference` to `path` (FMI `version` 2 or 3)."""
    desc = describe(reference, version, interpolation=interpolation, end=end, time_offset=time_offset,
                    include_wrenches=include_wrenches, joint_units=joint_units,
                    model_identifier=model_identifier)
    files = fmu_files(desc)
    if reference.meta.get("plant"):  # what `motionopt simulate` builds its plant from
        import json

        files[f"resources/{PLANT_FILE}"] = json.dumps(reference.meta["plant"], indent=1).encode()
    if not source_only:
        sources = {n[len("sources/"):]: c for n, c in files.items()
                   if n.startswith("sources/") and n.endswith((".c", ".h"))}
        library = compile_binary(desc, sources)
        folder, suffix, _ = binary_location(version)
        files[f"binaries/{folder}/{desc.model_identifier}{suffix}"] = library.read_bytes()
    return write_fmu(path, files)
