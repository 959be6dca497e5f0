"""The package's import structure holds: `lint-imports` with the contract of pyproject.toml
([tool.importlinter]: the folders in flow order, a layer imports only the layers below it) passes
on this checkout, and there is no import circle inside a folder either (which the layers contract
does not see: grimp, import-linter's graph library, lazy imports included); each check fails on a
copy of the package given one such import."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("importlinter", reason="import-linter is not installed (the `test` extra has it)")

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "pyproject.toml"
LINT = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"


CIRCLES = """
import grimp
graph = grimp.build_graph("motionopt")
found = set()
for module in graph.modules:
    for imported in graph.find_modules_directly_imported_by(module):
        if imported != module and graph.chain_exists(importer=imported, imported=module):
            found.add(" <-> ".join(sorted((module, imported))))
print("\\n".join(sorted(found)))
"""


def _run(toolbox: Path, cwd: Path, *args) -> subprocess.CompletedProcess:
    """Python with the motionopt package found in `toolbox` first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(toolbox), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=600)


def lint_imports(toolbox: Path, cwd: Path) -> subprocess.CompletedProcess:
    """`lint-imports` on the motionopt package found in `toolbox`, no cache files."""
    return _run(toolbox, cwd, "-c", LINT, "--config", str(CONFIG), "--no-cache")


def circles(toolbox: Path, cwd: Path) -> list[str]:
    """The pairs of modules that import each other (directly or through others), one per line."""
    res = _run(toolbox, cwd, "-c", CIRCLES)
    assert res.returncode == 0, res.stderr[-3000:]
    return [line for line in res.stdout.splitlines() if line.strip()]


def package_with(tmp_path: Path, module: str, function: str) -> Path:
    """A copy of the package (its toolbox folder) with `function`'s source appended to `module`."""
    toolbox = tmp_path / "toolbox"
    shutil.copytree(REPO / "toolbox" / "motionopt", toolbox / "motionopt",
                    ignore=shutil.ignore_patterns("__pycache__"))
    path = toolbox / "motionopt" / module
    path.write_text(path.read_text(encoding="utf-8") + "\n\n" + function, encoding="utf-8")
    return toolbox


def test_layers_contract_is_kept(tmp_path):
    res = lint_imports(REPO / "toolbox", tmp_path)
    assert res.returncode == 0, f"lint-imports found an import that runs back up:\n{res.stdout[-4000:]}{res.stderr[-2000:]}"
    assert "0 broken" in res.stdout


def test_an_upward_import_breaks_the_contract(tmp_path):
    """The check can fail: core (the bottom layer) importing the optimizer is reported."""
    toolbox = package_with(tmp_path, "core/errors.py",
                           "def _upward():\n    from ..optimize import solve  # noqa: F401\n")
    res = lint_imports(toolbox, tmp_path)
    assert res.returncode != 0, res.stdout[-4000:]
    assert "motionopt.core.errors -> motionopt.optimize.solve" in res.stdout, res.stdout[-4000:]


def test_no_module_imports_back_into_its_importers(tmp_path):
    found = circles(REPO / "toolbox", tmp_path)
    assert not found, "import circles: " + "; ".join(found)


def test_a_circle_is_found(tmp_path):
    """The check can fail: spline (motion) importing solution, which imports spline."""
    toolbox = package_with(tmp_path, "motion/spline.py",
                           "def _circle():\n    from . import solution  # noqa: F401\n")
    found = circles(toolbox, tmp_path)
    assert any("motionopt.motion.spline" in line for line in found), found
