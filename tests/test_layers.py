"""The package's layering holds: `lint-imports` with the contract of pyproject.toml ([tool.importlinter]:
the folders in flow order, a layer imports only the layers below it) passes on this checkout, and
fails on a copy of the package given one import that runs back up."""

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


def lint_imports(toolbox: Path, cwd: Path) -> subprocess.CompletedProcess:
    """`lint-imports` on the motionopt package found in `toolbox` (first on the path), no cache files."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(toolbox), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, "-c", LINT, "--config", str(CONFIG), "--no-cache"], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=600)


def test_layers_contract_is_kept(tmp_path):
    res = lint_imports(REPO / "toolbox", tmp_path)
    assert res.returncode == 0, f"lint-imports found an import that runs back up:\n{res.stdout[-4000:]}{res.stderr[-2000:]}"
    assert "0 broken" in res.stdout


def test_an_upward_import_breaks_the_contract(tmp_path):
    """The check can fail: core (the bottom layer) importing the optimizer is reported."""
    toolbox = tmp_path / "toolbox"
    shutil.copytree(REPO / "toolbox" / "motionopt", toolbox / "motionopt",
                    ignore=shutil.ignore_patterns("__pycache__"))
    errors = toolbox / "motionopt" / "core" / "errors.py"
    errors.write_text(errors.read_text(encoding="utf-8") + "\n\ndef _upward():\n"
                      "    from ..optimize import solve  # noqa: F401\n", encoding="utf-8")
    res = lint_imports(toolbox, tmp_path)
    assert res.returncode != 0, res.stdout[-4000:]
    assert "motionopt.core.errors -> motionopt.optimize.solve" in res.stdout, res.stdout[-4000:]
