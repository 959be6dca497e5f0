"""No import circles inside the package (issue 20): the layers contract (tests/test_layers.py) sees
imports between folders only; two modules of one folder importing each other, even inside a
function, are a circle it misses. grimp (import-linter's graph library) builds the graph of
every import, lazy ones included; the test names each circle, and fails on a copy of the
package given one."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("grimp", reason="grimp comes with import-linter (the `test` extra has it)")

REPO = Path(__file__).resolve().parents[1]
FIND = """
import grimp
graph = grimp.build_graph("motionopt")
found = set()
for module in graph.modules:
    for imported in graph.find_modules_directly_imported_by(module):
        if imported != module and graph.chain_exists(importer=imported, imported=module):
            found.add(" <-> ".join(sorted((module, imported))))
print("\\n".join(sorted(found)))
"""


def circles(toolbox: Path, cwd: Path) -> list[str]:
    """The pairs of modules that import each other (directly or through others), one per line."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(toolbox), *filter(None, [env.get("PYTHONPATH")])])
    res = subprocess.run([sys.executable, "-c", FIND], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    return [line for line in res.stdout.splitlines() if line.strip()]


def test_no_module_imports_back_into_its_importers(tmp_path):
    found = circles(REPO / "toolbox", tmp_path)
    assert not found, "import circles: " + "; ".join(found)


def test_a_circle_is_found(tmp_path):
    """The check can fail: spline (motion) importing solution, which imports spline."""
    toolbox = tmp_path / "toolbox"
    shutil.copytree(REPO / "toolbox" / "motionopt", toolbox / "motionopt",
                    ignore=shutil.ignore_patterns("__pycache__"))
    spline = toolbox / "motionopt" / "motion" / "spline.py"
    spline.write_text(spline.read_text(encoding="utf-8") + "\n\ndef _circle():\n"
                      "    from . import solution  # noqa: F401\n", encoding="utf-8")
    found = circles(toolbox, tmp_path)
    assert any("motionopt.motion.spline" in line for line in found), found
