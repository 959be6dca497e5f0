"""The FMU's C code under AddressSanitizer + UndefinedBehaviorSanitizer.

export/tests/mo_check.c drives the FMI 2 and FMI 3 glue (instantiate, parameters, steps past both
ends, error paths, free) on good and bad tables, and fuzzes the table parser with every truncation
and 3000 seeded mutations. Compiled once per module with -fsanitize=address,undefined
-fno-sanitize-recover=all, so any out-of-bounds access, leak or UB aborts the program.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from motionopt.core.errors import UserError
from motionopt.export.fmu.build import c_sources_dir, fmi_headers_dir, find_compiler
from motionopt.export.fmu.description import describe
from motionopt.export.fmu.table import HEADER, TABLE_FILE, encode_table
from test_export_data import make_reference

SAN_FLAGS = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]
WARN_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror"]
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:exitcode=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}


def _run(cmd, **kw):
    env = {**os.environ, **SAN_ENV}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env, **kw)


@pytest.fixture(scope="module")
def reference():
    return make_reference(n=30, duration=1.0, jitter=0.2)


@pytest.fixture(scope="module")
def checker(tmp_path_factory, reference):
    """The sanitized host program, or a skip naming what is missing."""
    try:
        cc = find_compiler()
    except UserError as exc:
        pytest.skip(f"no C compiler: {exc}")
    work = tmp_path_factory.mktemp("asan")
    probe = work / "probe.c"
    probe.write_text("#include <stdlib.h>\nint main(void){char *p = malloc(4); p[0] = 1; free(p); return 0;}\n")
    built = _run([*cc, *SAN_FLAGS, str(probe), "-o", str(work / "probe")])
    if built.returncode != 0:
        pytest.skip(f"sanitizer runtime missing (compiling with {' '.join(SAN_FLAGS[:1])} failed: "
                    f"{built.stderr.strip().splitlines()[-1] if built.stderr.strip() else 'no output'})")
    ran = _run([str(work / "probe")])
    if ran.returncode != 0:
        pytest.skip(f"sanitized programs cannot run here: {ran.stderr.strip()[:200]}")
    desc = describe(reference, 3)
    (work / "mo_config.h").write_text(desc.config_header())
    src = c_sources_dir()
    sources = [src / f for f in ("mo_fmi2.c", "mo_fmi3.c", "mo_model.c", "mo_table.c")]
    program = work / "mo_check"
    check_c = src.parent / "tests" / "mo_check.c"
    built = _run([*cc, *WARN_FLAGS, *SAN_FLAGS, "-I", str(work), "-I", str(src), "-I", str(fmi_headers_dir()),
                  str(check_c), *map(str, sources), "-o", str(program), "-lm"])
    assert built.returncode == 0, built.stderr
    good = work / "good"
    good.mkdir()
    (good / TABLE_FILE).write_bytes(desc.table)
    return program, desc


def _clean(result):
    text = result.stderr
    assert "AddressSanitizer" not in text and "runtime error" not in text and "LeakSanitizer" not in text, text


def test_good_table_plays_cleanly_through_both_fmi_versions(checker, tmp_path):
    program, desc = checker
    (tmp_path / TABLE_FILE).write_bytes(desc.table)
    result = _run([str(program), "play", str(tmp_path)])
    _clean(result)
    assert result.returncode == 10, result.stderr


def test_stepping_rules_of_the_standards_hold_in_both_glues(checker, tmp_path):
    """FMI 2.0.5 4.2.2 / FMI 3.0 4.2.1: a step starts at the current time and has a size > 0;
    FMI 2 serves no undeclared value reference 0. Each refusal is fmiError with a logged line."""
    program, desc = checker
    (tmp_path / TABLE_FILE).write_bytes(desc.table)
    result = _run([str(program), "steps", str(tmp_path)])
    _clean(result)
    assert result.returncode == 10, result.stderr
    log = result.stderr
    assert log.count("is not the current time") == 2 * 3  # back, forward, first step; both glues
    assert log.count("step size must be > 0") == 2 * 2  # zero, negative; both glues
    assert "fmi2GetReal: no Real variable with value reference 0" in log
    assert log.count("a previous step failed: reset or free the instance") == 2 * 4  # steps after an error


def _bad_tables(desc):
    blob = desc.table
    _, _, rows, cols, _ = HEADER.unpack_from(blob)
    data = np.frombuffer(blob, dtype="<f8", offset=HEADER.size).reshape(rows, cols).copy()
    nan, back = data.copy(), data.copy()
    nan[5, 2] = np.nan
    back[4, 0] = back[3, 0] - 1e-3
    return {
        "empty": b"",
        "header only": blob[:HEADER.size],
        "truncated": blob[:HEADER.size + 8 * cols * 3 + 4],
        "one byte short": blob[:-1],
        "trailing": blob + b"x",
        "wrong columns": encode_table(data[:, :-2]),
        "rows overflow": HEADER.pack(b"MOTIONTB", 1, 0xFFFFFFFF, 0xFFFFFFFF, 0) + blob[HEADER.size:],
        "nan": encode_table(nan),
        "time goes back": encode_table(back),
        "magic": b"MOTIONTX" + blob[8:],
    }


@pytest.mark.parametrize("case", ["empty", "header only", "truncated", "one byte short", "trailing",
                                  "wrong columns", "rows overflow", "nan", "time goes back", "magic", "missing"])
def test_bad_tables_are_rejected_cleanly(checker, tmp_path, case):
    program, desc = checker
    if case != "missing":
        (tmp_path / TABLE_FILE).write_bytes(_bad_tables(desc)[case])
    result = _run([str(program), "play", str(tmp_path)])
    _clean(result)
    assert result.returncode == 20, result.stderr  # both glues refused, nothing crashed
    assert "table" in result.stderr and "fmi2Instantiate" in result.stderr


def test_parser_survives_every_truncation_and_random_mutations(checker, tmp_path):
    program, desc = checker
    table = tmp_path / TABLE_FILE
    table.write_bytes(desc.table)
    result = _run([str(program), "fuzz", str(table)])
    _clean(result)
    assert result.returncode == 10, result.stderr


def test_glue_compiles_without_warnings_under_pedantic_c99(checker, tmp_path):
    """-Wall -Wextra -Werror -Wpedantic for the shared-library build of both versions."""
    program, desc = checker
    cc = find_compiler()
    src = c_sources_dir()
    (tmp_path / "mo_config.h").write_text(desc.config_header())
    for version in (2, 3):
        out = _run([*cc, *WARN_FLAGS, "-Wpedantic", "-fPIC", "-shared", "-I", str(tmp_path), "-I", str(src),
                    "-I", str(fmi_headers_dir()), str(src / f"mo_fmi{version}.c"), str(src / "mo_model.c"),
                    str(src / "mo_table.c"), "-o", str(tmp_path / f"lib{version}.so"), "-lm"])
        assert out.returncode == 0, out.stderr


def test_sources_dir_is_the_fixed_glue():
    src = c_sources_dir()
    assert sorted(p.name for p in src.glob("*.[ch]")) == [
        "mo_fmi2.c", "mo_fmi3.c", "mo_model.c", "mo_model.h", "mo_table.c", "mo_table.h"]
    assert not (src / "mo_config.h").exists()  # generated per FMU, never in the repo
    assert (Path(src).parent / "tests" / "mo_check.c").is_file()
