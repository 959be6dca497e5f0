"""Compile a casadi Function to C once per expression, cached per user, loaded with casadi.external.

The cache key is a hash of the generated C source, the compiler command and casadi's version, so an
identical expression reuses its library and a changed one never picks up a stale library. Compiling
happens in a private temporary folder inside the cache and the library is renamed into place, so
two processes compiling the same function at once both end with a complete file. The sha256 of each
built library is recorded beside it and checked before it is loaded (`cache.verify_cached`): a
damaged library is rebuilt, never loaded.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..core.cache import cache_dir, content_hash, record_hash, verify_cached
from ..core.errors import UserError

DEFAULT_OPT = "-O1"  # measured: compiles ~15x faster than -O2 for the 36-dof Jacobian, runs as fast


def compiler_command() -> list[str]:
    """The C compiler to use: $CC (may hold flags), else cc or gcc on PATH."""
    cc = os.environ.get("CC")
    if cc:
        cmd = shlex.split(cc)
        if shutil.which(cmd[0]):
            return cmd
        raise UserError(f"C compiler '{cmd[0]}' from $CC not found: install it or unset CC")
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    raise UserError("no C compiler found (cc, gcc or clang): install one (e.g. apt-get install gcc) "
                    "or set CC, or set solver.compile: false in the study (interpreted, slower)")


def generate_source(fun) -> str:
    """The C source of `fun` as casadi generates it (one translation unit)."""
    import casadi

    gen = casadi.CodeGenerator(f"{fun.name()}.c", {"with_header": False})
    gen.add(fun)
    return gen.dump()


def library_path(fun, opt: str = DEFAULT_OPT) -> tuple[Path, str]:
    """Where the compiled library of `fun` lives (whether built or not) and its C source."""
    import casadi

    source = generate_source(fun)
    cmd = compiler_command()
    key = content_hash(source, " ".join(cmd), opt, casadi.__version__)
    return cache_dir("codegen") / f"{fun.name()}_{key}.so", source


def compile_function(fun, opt: str = DEFAULT_OPT, *, verbose: bool = False):
    """A casadi.external Function equivalent to `fun`, compiled with `opt` (e.g. "-O1").

    Reuses the cached library when the generated C source is unchanged. Raises UserError with one
    line when no compiler is available or the compiler fails.
    """
    import casadi

    lib, source = library_path(fun, opt)
    if not verify_cached(lib):
        _build(lib, source, opt, verbose=verbose)
    return casadi.external(fun.name(), str(lib))


def _build(lib: Path, source: str, opt: str, *, verbose: bool) -> None:
    cmd = compiler_command()
    with tempfile.TemporaryDirectory(prefix=".build-", dir=lib.parent) as tmp:
        src = Path(tmp) / (lib.stem + ".c")
        src.write_text(source, encoding="utf-8")
        out = Path(tmp) / lib.name
        args = cmd + [*shlex.split(opt), "-fPIC", "-shared", "-o", str(out), str(src), "-lm"]
        if verbose:
            print(" ".join(args))
        try:
            proc = subprocess.run(args, capture_output=True, text=True)
        except OSError as exc:
            raise UserError(f"cannot run the C compiler '{cmd[0]}': {exc}") from None
        if proc.returncode != 0 or not out.is_file():
            lines = [ln for ln in (proc.stderr or proc.stdout).splitlines() if "error" in ln.lower()]
            first = lines[0] if lines else (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise UserError(f"compiling {lib.stem}.c failed ({cmd[0]} exit {proc.returncode}): {first}")
        record_hash(out, lib)  # checked by verify_cached before every load
        os.replace(out, lib)  # atomic: a concurrent build of the same key writes the same bytes
