"""Compile a per-point Function together with its Jacobian into one cached library.

casadi.external finds a function's Jacobian in the same library when it is named `jac_<name>`, so
the MX graph of the NLP differentiates through the compiled code instead of the SX interpreter.
"""

from __future__ import annotations

from pathlib import Path

from ..cache import cache_dir, content_hash
from ..dynamics.codegen import DEFAULT_OPT, _build, compiler_command


def compile_with_jacobian(fun, opt: str = DEFAULT_OPT, *, extra=(), with_jacobian: bool = True):
    """casadi.external of `fun` whose `jacobian()` is compiled too (plus any `extra` Functions,
    loadable by name from the same library via `load(name)`). Returns (external, load)."""
    import casadi

    gen = casadi.CodeGenerator(f"{fun.name()}.c", {"with_header": False})
    gen.add(fun)
    if with_jacobian:
        gen.add(fun.jacobian())
    for f in extra:
        gen.add(f)
    source = gen.dump()
    key = content_hash(source, " ".join(compiler_command()), opt, casadi.__version__)
    lib = cache_dir("codegen") / f"{fun.name()}_{key}.so"
    if not lib.is_file():
        _build(lib, source, opt, verbose=False)

    def load(name: str):
        return casadi.external(name, str(lib))

    return load(fun.name()), load


def library_exists(fun) -> bool:
    """Whether a compiled library for `fun` is already cached (for progress messages)."""
    return any(Path(cache_dir("codegen")).glob(f"{fun.name()}_*.so"))
