"""The documentation stays true to the code.

Conventions (docs/README.md):

* a fenced block with info string ``console`` holds commands prefixed by ``$ `` that are fast; this
  test runs them, in document order, in a sandbox folder (a copy of ``studies/``, a link to
  ``models/``) and expects exit code 0; lines without ``$ `` are sample output and are not compared.
  ``console slow`` blocks run only with ``MOTIONOPT_DOCS_SLOW=1`` (a 15 s solve, a report);
* every ``motionopt ...`` line in any fenced block of any doc parses with the real argument parser
  (unknown subcommands or options fail here, without running anything);
* code cited in inline backticks exists: ``*.py`` paths (relative to the doc, the repository or the
  package), repository paths (``studies/...``), and dotted names whose first part is a module of
  the package (``numeric.support_wrench``, ``motionopt.cli:main``), which must import and resolve,
  or be a field path of the study schema (``post.rate``);
* complete studies shown as YAML in the guide validate against the robot, and a quoted
  ``studies/<name>.yaml`` equals the file;
* the summary.json fields the guide lists are the ones the pipeline and the store write;
* every image a doc shows (``![...](path.png)``) exists, is under 300 kB, and is listed in
  ``docs/images/manifest.json`` (written by ``docs/images/make_images.py``) with the study file
  that made it, which exists, and the commit, a commit of this repository when it is a git checkout.
"""

from __future__ import annotations

import ast
import json
import dataclasses
import glob
import importlib
import os
import re
import shlex
import shutil
import subprocess
import sys
import typing
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / "toolbox" / "motionopt"
DOCS = sorted((REPO / "docs").glob("*.md"))
READMES = [REPO / "README.md"] + sorted(REPO.glob("*/README.md")) + sorted(PKG.glob("README.md"))
ALL_DOCS = DOCS + READMES
GUIDE = REPO / "docs" / "index.md"
SLOW = os.environ.get("MOTIONOPT_DOCS_SLOW") == "1"
COMMAND_TIMEOUT = 300  # s: generous for a loaded 2-core machine; fast blocks take a few seconds

FENCE = re.compile(r"^(`{3,})([^\n`]*)\n(.*?)^\1[ \t]*$", re.M | re.S)
SPAN = re.compile(r"`([^`\n]+)`")
DOTTED = re.compile(r"^(?:motionopt[.:])?[a-z_][a-z0-9_]*(?:[.:][A-Za-z_][A-Za-z0-9_]*)+$")
REPO_DIRS = ("studies/", "models/", "docs/", "tests/", "benchmarks/", "toolbox/")
# last parts that make a dotted span a file name (reference.npz, post.json), not a code name
FILE_EXTS = {"json", "npz", "yaml", "yml", "csv", "parquet", "md", "png", "rrd", "fmu", "log", "lock",
             "txt", "xml", "h", "c", "so", "pos", "zmp", "waist", "torque", "wrenches", "vel", "acc",
             "motab", "pickle", "toml"}
TOP = ({p.stem for p in PKG.glob("*.py") if p.stem != "__init__"}
       | {p.name for p in PKG.iterdir() if (p / "__init__.py").is_file()})


def rel(path: Path) -> str:
    return str(path.relative_to(REPO))


def fences(path: Path):
    """(info string, body) of every fenced block of a Markdown file."""
    return [(m.group(2).strip(), m.group(3)) for m in FENCE.finditer(path.read_text(encoding="utf-8"))]


def prose(path: Path) -> str:
    return FENCE.sub("", path.read_text(encoding="utf-8"))


# ---------------------------------------------------------------------------------------------
# motionopt command lines

def command_lines(path: Path) -> list[str]:
    """Every `motionopt ...` command in the fenced blocks of a doc (synopses with [...] or | skipped)."""
    out = []
    for info, body in fences(path):
        if info.split()[:1] in (["python"], ["yaml"]):
            continue
        for line in body.splitlines():
            line = line.strip()
            if line.startswith("$ "):
                line = line[2:]
            for part in line.split("&&"):
                part = part.strip()
                if not part.startswith("motionopt "):
                    continue
                if "[" in part.split("#")[0] or "|" in part.split("#")[0]:
                    continue  # a usage synopsis, not a command
                out.append(part)
    return out


COMMANDS = [(rel(p), c) for p in ALL_DOCS for c in command_lines(p)]


def parse_problem(command: str) -> str | None:
    """Why `command` does not parse with motionopt's real argument parser (None if it does)."""
    import contextlib
    import io

    from motionopt.cli import build_parser

    argv = shlex.split(command, comments=True)[1:]
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return None if exc.code == 0 else err.getvalue().strip().splitlines()[-1]
    return None if getattr(args, "func", None) else "no subcommand"


@pytest.mark.parametrize("doc, command", COMMANDS, ids=[f"{d}:{c[:60]}" for d, c in COMMANDS])
def test_documented_command_parses(doc, command):
    problem = parse_problem(command)
    assert problem is None, f"{doc}: `{command}` does not parse: {problem}"


def test_command_check_rejects_wrong_commands():
    assert parse_problem("motionopt run studies/mini_kick.yaml --workers 2  # a comment") is None
    assert "unrecognized arguments" in parse_problem("motionopt run studies/x.yaml --no-such-option")
    assert "invalid choice" in parse_problem("motionopt no-such-command")
    assert parse_problem("motionopt") == "no subcommand"


def subcommands() -> list[str]:
    import argparse

    from motionopt.cli import build_parser

    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(action.choices)


@pytest.mark.parametrize("name", subcommands())
def test_subcommand_help_and_guide(name, capsys):
    """Each subcommand answers --help (instantly: argparse only) and the guide mentions it."""
    from motionopt.cli import main

    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0
    assert f"usage: motionopt {name}" in capsys.readouterr().out
    assert f"motionopt {name}" in GUIDE.read_text(encoding="utf-8"), f"docs/index.md never shows `motionopt {name}`"


def test_entry_point_help():
    """The installed `motionopt` script (the one the docs call) starts and lists every subcommand."""
    exe = Path(sys.executable).with_name("motionopt")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "motionopt"]
    res = subprocess.run(cmd + ["--help"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    for name in subcommands():
        assert name in res.stdout


# ---------------------------------------------------------------------------------------------
# console blocks, run

def console_blocks(path: Path) -> list[tuple[bool, list[str]]]:
    """(slow, commands) of every ```console block, in order."""
    out = []
    for info, body in fences(path):
        words = info.split()
        if words[:1] != ["console"]:
            continue
        cmds = [line[2:].strip() for line in body.splitlines() if line.startswith("$ ")]
        out.append(("slow" in words[1:], cmds))
    return out


def guide_studies(path: Path) -> dict[str, str]:
    """name -> text of the complete studies (name plus robot or extends) among a doc's YAML blocks."""
    out = {}
    for info, body in fences(path):
        if info.split()[:1] != ["yaml"]:
            continue
        data = yaml.safe_load(body)
        if isinstance(data, dict) and "name" in data and ("robot" in data or "extends" in data):
            out[str(data["name"])] = body
    return out


def make_sandbox(root: Path, doc: Path) -> Path:
    """Working folder for a doc's commands: studies/ copied (plus the doc's own studies), models/ linked."""
    box = root / "sandbox"
    (box / "studies").mkdir(parents=True)
    for f in (REPO / "studies").glob("*.yaml"):
        shutil.copy(f, box / "studies" / f.name)
    for name, text in guide_studies(doc).items():
        (box / "studies" / f"{name}.yaml").write_text(text, encoding="utf-8")
    (box / "models").symlink_to(REPO / "models", target_is_directory=True)
    return box


def command_env() -> dict:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


DOCS_WITH_CONSOLE = [p for p in ALL_DOCS if console_blocks(p)]


def test_guide_has_runnable_examples():
    assert GUIDE in DOCS_WITH_CONSOLE, "docs/index.md has no ```console block"
    assert any(not slow for slow, _ in console_blocks(GUIDE))


@pytest.mark.parametrize("doc", DOCS_WITH_CONSOLE, ids=rel)
def test_console_blocks_run(doc, tmp_path):
    box = make_sandbox(tmp_path, doc)
    env = command_env()
    ran = 0
    for slow, cmds in console_blocks(doc):
        if slow and not SLOW:
            continue
        for cmd in cmds:
            res = subprocess.run(["bash", "-c", cmd], cwd=box, env=env, capture_output=True, text=True,
                                 timeout=COMMAND_TIMEOUT)
            assert res.returncode == 0, (f"{rel(doc)}: `{cmd}` exited {res.returncode}\n"
                                         f"stdout:\n{res.stdout[-2000:]}\nstderr:\n{res.stderr[-2000:]}")
            ran += 1
    assert ran, f"{rel(doc)}: no console command ran"


def test_quoted_studies_match_the_files():
    """A study the guide quotes under the name of a file in studies/ is that file (as data)."""
    quoted = {n: t for n, t in guide_studies(GUIDE).items() if (REPO / "studies" / f"{n}.yaml").is_file()}
    assert quoted, "the guide quotes no study of studies/"
    for name, text in quoted.items():
        on_disk = yaml.safe_load((REPO / "studies" / f"{name}.yaml").read_text(encoding="utf-8"))
        assert yaml.safe_load(text) == on_disk, f"docs/index.md quotes studies/{name}.yaml, which has changed"


def test_guide_studies_validate(tmp_path):
    """Every complete study the guide shows loads, validates and names real robot parts."""
    from motionopt.study import check_robot_names, load_study

    studies = guide_studies(GUIDE)
    assert studies, "the guide shows no study YAML"
    box = make_sandbox(tmp_path, GUIDE)
    for name in studies:
        study = load_study(box / "studies" / f"{name}.yaml")
        check_robot_names(study)
        assert study.points


# ---------------------------------------------------------------------------------------------
# cited names

def _schema_path_exists(parts: list[str]) -> bool:
    """Whether dotted parts are a field path of the study schema (criteria/constraints: any type)."""
    from pydantic import BaseModel

    from motionopt.study.schema import StudyConfig

    def models_in(tp) -> list:
        tp = typing.get_origin(tp) is typing.Annotated and typing.get_args(tp)[0] or tp
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            return [tp]
        return [m for a in typing.get_args(tp) for m in models_in(a)]

    current = [StudyConfig]
    for part in parts:
        nxt = []
        for model in current:
            fields = model.model_fields
            if part in fields:
                nxt.extend(models_in(fields[part].annotation) or [None])
        if not nxt:
            return False
        current = [m for m in nxt if m is not None]
        if not current:  # a leaf or a free mapping: whatever follows is data
            return True
    return True


def _resolve(parts: list[str]) -> bool:
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module("motionopt." + ".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        rest = parts[cut:]
        for k, attr in enumerate(rest):
            if hasattr(obj, attr):
                obj = getattr(obj, attr)
                continue
            is_field = ((dataclasses.is_dataclass(obj) and attr in {f.name for f in dataclasses.fields(obj)})
                        or (isinstance(obj, type) and attr in getattr(obj, "model_fields", {})))
            # a dataclass / pydantic field without a class-level value: only as the last part
            return is_field and k == len(rest) - 1
        return True
    return False


def _path_exists(doc: Path, span: str) -> bool:
    if any(ch in span for ch in "<>{}"):
        return True  # a placeholder such as models/<robot>/
    bases = (doc.parent, REPO, PKG)
    if any(glob.glob(str(b / span)) for b in bases):
        return True
    if "/" not in span:  # a bare file name of the package (`commands.py` of every area)
        return any(PKG.rglob(span))
    return False


def cited_problems(doc: Path) -> list[str]:
    problems = []
    for span in SPAN.findall(prose(doc)):
        name = span.split("(")[0].strip()
        if name.endswith(".py") or name.startswith(REPO_DIRS):
            if not _path_exists(doc, name):
                problems.append(f"file `{name}` not found")
            continue
        if not DOTTED.match(name):
            continue
        parts = re.split(r"[.:]", name)
        if parts[0] == "motionopt":
            parts = parts[1:]
        if parts[0] not in TOP or parts[-1] in FILE_EXTS:
            continue
        if not (_resolve(parts) or _schema_path_exists(parts)):
            problems.append(f"name `{name}` does not resolve in the motionopt package or the study schema")
    return sorted(set(problems))


@pytest.mark.parametrize("doc", ALL_DOCS, ids=rel)
def test_cited_names_exist(doc):
    problems = cited_problems(doc)
    assert not problems, f"{rel(doc)}:\n  " + "\n  ".join(problems)


def test_python_examples_import(tmp_path):
    """`from motionopt... import name` lines of the docs' Python blocks resolve."""
    problems = []
    for doc in ALL_DOCS:
        for info, body in fences(doc):
            if info.split()[:1] != ["python"]:
                continue
            for node in ast.walk(ast.parse(body)):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("motionopt"):
                    parts = node.module.split(".")[1:]
                    for alias in node.names:
                        if not _resolve(parts + [alias.name]):
                            problems.append(f"{rel(doc)}: from {node.module} import {alias.name}")
    assert not problems, "\n".join(problems)


def test_cited_names_detector_rejects_wrong_names(tmp_path):
    """The check above can fail: a wrong function, file and study field are reported."""
    fake = tmp_path / "fake.md"
    fake.write_text("`physics.numeric.no_such_function`, `problem/no_such.py`, `post.no_such_field`, "
                    "`physics.numeric.support_wrench`, `post.rate`, `reference.npz`\n", encoding="utf-8")
    problems = cited_problems(fake)
    assert len(problems) == 3, problems


# ---------------------------------------------------------------------------------------------
# summary.json fields

def _string_keys(path: Path) -> set[str]:
    """String keys written by a module: dict-literal keys, `x["key"] = ...` targets, `x.update(key=...)`."""
    keys = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Dict):
            keys |= {k.value for k in node.keys if isinstance(k, ast.Constant) and isinstance(k.value, str)}
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Subscript) and isinstance(t.slice, ast.Constant):
                    keys.add(t.slice.value)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "update"):
            keys |= {kw.arg for kw in node.keywords if kw.arg}
    return keys


def documented_summary_fields() -> set[str]:
    """First-column names of the guide's summary.json table."""
    text = prose(GUIDE)
    start = text.index("`summary.json` fields")
    table = text[start:].split("\n\n")[1]
    names = set()
    for row in table.splitlines()[2:]:
        first = row.split("|")[1]
        names |= set(SPAN.findall(first))
    return names


def _summary_keys_of_pipeline() -> set[str]:
    """Keys of the summary `pipeline.run_point` returns: its `summary = {...}` literal, every
    `summary["key"] = ...` (in pipeline.py and the stages it calls: post, export, simulate), and
    the energy terms (`verify.energy_terms`' returned dict)."""
    keys = set()
    trees = [ast.parse(path.read_text(encoding="utf-8"))
             for path in (PKG / "pipeline.py", *(PKG / stage / "stage.py" for stage in ("post", "export", "simulate")))]
    for node in (n for tree in trees for n in ast.walk(tree)):
        if not isinstance(node, ast.Assign):
            continue
        for t in node.targets:
            if isinstance(t, ast.Name) and t.id == "summary" and isinstance(node.value, ast.Dict):
                keys |= {k.value for k in node.value.keys if isinstance(k, ast.Constant)}
            if (isinstance(t, ast.Subscript) and isinstance(t.value, ast.Name) and t.value.id == "summary"
                    and isinstance(t.slice, ast.Constant)):
                keys.add(t.slice.value)
    verify_tree = ast.parse((PKG / "verify" / "verify.py").read_text(encoding="utf-8"))
    fn = next(n for n in ast.walk(verify_tree) if isinstance(n, ast.FunctionDef) and n.name == "energy_terms")
    for node in ast.walk(fn):
        if isinstance(node, ast.Return) and isinstance(node.value, ast.Dict):
            keys |= {k.value for k in node.value.keys if isinstance(k, ast.Constant)}
    return keys


def test_summary_fields_match_the_code():
    documented = documented_summary_fields()
    runner = _summary_keys_of_pipeline()
    assert {"status", "criterion", "joule_losses"} <= runner, "the summary parser found too little"
    # the store keeps a runner field whose name it uses itself as runner_<name> (docs/studies.md)
    missing = runner - documented - {"warm_start"}
    assert not missing, f"fields pipeline.run_point writes that docs/index.md does not list: {sorted(missing)}"
    store = _string_keys(PKG / "runs" / "executor.py")
    unknown = documented - runner - store - {"runner_warm_start"}
    assert not unknown, f"docs/index.md lists summary fields nobody writes: {sorted(unknown)}"


# ---------------------------------------------------------------------------------------------
# images

IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+\.png)\)")
MANIFEST = REPO / "docs" / "images" / "manifest.json"
MAX_IMAGE_BYTES = 300_000
IMAGES = [(rel(p), m.group(1)) for p in ALL_DOCS for m in IMAGE.finditer(prose(p))
          if "://" not in m.group(1)]


def test_docs_show_images():
    shown = {(REPO / d).parent.joinpath(t).resolve().name for d, t in IMAGES}
    assert {"kick.png"} <= shown, "README.md / docs/index.md show no filmstrip"


@pytest.mark.parametrize("doc, target", IMAGES, ids=[f"{d}:{t}" for d, t in IMAGES])
def test_doc_image_exists_and_was_made_from_a_study(doc, target):
    path = ((REPO / doc).parent / target).resolve()
    assert path.is_file(), f"{doc} shows {target}, which does not exist"
    assert path.stat().st_size < MAX_IMAGE_BYTES, f"{target}: {path.stat().st_size} bytes"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", target
    manifest = json.loads(MANIFEST.read_text(encoding="utf-8"))
    entry = manifest.get(str(path.relative_to(MANIFEST.parent)))
    assert entry, f"{target} is not in {rel(MANIFEST)} (run docs/images/make_images.py)"
    assert (REPO / entry["study"]).is_file(), f"{target} was made from {entry['study']}, which does not exist"
    assert re.fullmatch(r"[0-9a-f]{7,40}", entry["commit"]), entry
    if (REPO / ".git").exists() and shutil.which("git"):
        found = subprocess.run(["git", "cat-file", "-e", f"{entry['commit']}^{{commit}}"], cwd=REPO,
                               capture_output=True)
        assert found.returncode == 0, f"{target}: commit {entry['commit']} is not in this repository"
