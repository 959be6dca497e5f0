"""The package keeps small modules and short functions (issue 20): no module over 500 lines, no
function over 80. Reading the tree is how a newcomer learns the pipeline; a module that grows past
this has more than one job. The test names every offender, so a failure says what to split."""

from __future__ import annotations

import ast
from pathlib import Path

import motionopt

MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
PACKAGE = Path(motionopt.__file__).resolve().parent


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _long_functions(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES:
                yield f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name} ({length} lines)"


def test_the_package_is_found_and_has_modules():
    assert len(_modules()) > 50  # the walk below sees the real package, not an empty folder


def test_no_module_over_500_lines():
    long = [f"{p.relative_to(PACKAGE)} ({n} lines)" for p in _modules()
            if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    assert not long, "modules over 500 lines: " + ", ".join(long)


def test_no_function_over_80_lines():
    long = [f for p in _modules() for f in _long_functions(p)]
    assert not long, "functions over 80 lines: " + ", ".join(long)


def test_the_checks_see_an_offender(tmp_path):
    """The function walk finds a long function (so the checks above can fail)."""
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    src = tmp_path / "long.py"
    src.write_text(f"def too_long():\n{body}\n")
    global PACKAGE
    saved, PACKAGE = PACKAGE, tmp_path
    try:
        assert [f.split(" ")[1] for f in _long_functions(src)] == ["too_long"]
    finally:
        PACKAGE = saved
