"""Quick and optimized builds of the compiled libraries (problem.compiled.choose) and the background
process that optimizes them (problem.background_build), on tiny Functions in a private cache."""

import json
import os
import time

import casadi as ca
import numpy as np
import pytest

from motionopt.optimize import background_build, compiled


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache" / "codegen"


def functions():
    x = ca.SX.sym("x", 3)
    return [ca.Function("mo_tier", [x], [ca.vertcat(ca.sin(x[0]) * x[1], x[2] ** 2 - x[0])])]


def key(build):
    return (compiled.generate(functions(), build.stack),)


def values(path):
    f = ca.external("mo_tier", str(path))
    return np.array(f([0.3, -1.2, 2.0])).ravel()


def test_tiered_builds_quick_now_and_queues_the_optimized_build(cache):
    builder = compiled.LibraryBuilder(workers=2)
    path, queued = compiled.choose("mo_tier", key, functions, builder, mode="tiered")
    builder.wait()
    assert queued and path.is_file()
    assert path == compiled.library_path("mo_tier", *key(compiled.QUICK), opt="-O0")
    (job,) = background_build.jobs(cache)
    assert json.loads(job[1].read_text()) == {"library": compiled.library_path(
        "mo_tier", *key(compiled.OPTIMIZED), opt="-O1").name, "opt": "-O1"}
    # the background process's work, run here: the optimized library, then later runs load it
    assert background_build.run(cache) == 1
    assert background_build.jobs(cache) == []
    again = compiled.LibraryBuilder()
    best, queued = compiled.choose("mo_tier", key, functions, again, mode="tiered")
    assert not queued and len(again) == 0 and best != path and best.is_file()
    exact = np.array([np.sin(0.3) * -1.2, 4.0 - 0.3])
    assert np.allclose(values(path), exact, rtol=1e-15) and np.allclose(values(best), exact, rtol=1e-15)


def test_optimized_mode_compiles_the_optimized_build_at_once(cache):
    builder = compiled.LibraryBuilder()
    path, queued = compiled.choose("mo_tier", key, functions, builder, mode="optimized",
                                   optimized=compiled.Build("-O1", stack=True))
    builder.wait()
    assert not queued and path.is_file() and background_build.jobs(cache) == []
    assert path == compiled.library_path("mo_tier", *key(compiled.Build("-O1", True)), opt="-O1",
                                         stack=True)
    assert "w[" in compiled.generate(functions(), stack=True)  # work array, no local variables


def test_the_background_process_builds_the_queue_and_exits(cache, monkeypatch):
    builder = compiled.LibraryBuilder()
    compiled.choose("mo_tier", key, functions, builder, mode="tiered")
    builder.wait()
    monkeypatch.setenv(background_build.DISABLE_ENV, "0")
    assert background_build.start(cache) is None  # disabled
    monkeypatch.delenv(background_build.DISABLE_ENV)
    pid = background_build.start(cache)
    assert pid is not None
    best = compiled.library_path("mo_tier", *key(compiled.OPTIMIZED), opt="-O1")
    deadline = time.monotonic() + 120
    while (background_build.jobs(cache) or background_build.running(cache)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert best.is_file() and background_build.jobs(cache) == []
    assert background_build.start(cache) is None  # nothing left to do


def test_a_job_that_does_not_compile_is_dropped_and_logged(cache):
    folder = compiled.pending_dir()
    (folder / "mo_bad_0123456789abcdef.c").write_text("this is not C\n")
    (folder / "mo_bad_0123456789abcdef.json").write_text(json.dumps(
        {"library": "mo_bad_0123456789abcdef.so", "opt": "-O1"}))
    assert background_build.run(cache) == 0
    assert background_build.jobs(cache) == []
    assert "mo_bad_0123456789abcdef.so: compiling" in (folder / "failed.log").read_text()
    assert not (cache / "mo_bad_0123456789abcdef.so").exists()


def test_compile_mode_comes_from_the_environment(monkeypatch):
    from motionopt.core.errors import UserError

    monkeypatch.delenv(compiled.COMPILE_ENV, raising=False)
    assert compiled.compile_mode() == "tiered"
    monkeypatch.setenv(compiled.COMPILE_ENV, "optimized")
    assert compiled.compile_mode() == "optimized"
    monkeypatch.setenv(compiled.COMPILE_ENV, "fast")
    with pytest.raises(UserError, match="MOTIONOPT_COMPILE='fast': expected one of tiered, optimized, quick"):
        compiled.compile_mode()


def test_building_in_process_keeps_the_callers_priority(tmp_path):
    """Only the detached build process runs at nice 19: `run` called in-process (as above) leaves
    the caller's priority alone (the test suite ran niced after it before)."""
    before = os.nice(0)
    background_build.run(tmp_path)  # nothing queued: returns at once
    assert os.nice(0) == before
