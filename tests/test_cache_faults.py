"""A damaged compiled cache: truncated, garbage or bit-flipped libraries are found before they are
loaded (dlopen of a truncated .so is a SIGBUS), rebuilt, and reported; libraries built before
hashes were recorded are adopted when complete. Every test uses a private cache folder.
"""

from __future__ import annotations

import os
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from motionopt.core import cache
from motionopt.core.checksums import file_sha256
from motionopt.dynamics import codegen


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _function():
    x = ca.SX.sym("x", 3)
    return ca.Function("mo_fault_probe", [x], [ca.sin(x) * ca.dot(x, x)], ["x"], ["y"])


def truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])


def garbage(path):
    path.write_bytes(b"not a library at all" * 50)


def bitflip(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def test_a_truncated_library_would_crash_the_process_that_loads_it(private_cache):
    """Why the check matters: casadi.external of a truncated library kills the loading process
    or fails (checked in a subprocess, not here)."""
    fun = _function()
    codegen.compile_function(fun)
    lib, _ = codegen.library_path(fun)
    truncate(lib)
    proc = subprocess.run([sys.executable, "-c", "import casadi, sys; casadi.external('mo_fault_probe', "
                           f"{str(lib)!r})([1, 2, 3])"], capture_output=True, timeout=300)
    assert proc.returncode != 0


@pytest.mark.parametrize("damage", [truncate, garbage, bitflip])
def test_a_damaged_library_is_rebuilt_and_reported(private_cache, damage, capfd):
    fun = _function()
    codegen.compile_function(fun)
    lib, _ = codegen.library_path(fun)
    sidecar = lib.with_name(lib.name + ".sha256")
    recorded = sidecar.read_text().strip()
    assert recorded == file_sha256(lib)
    damage(lib)
    capfd.readouterr()
    compiled = codegen.compile_function(fun)
    err = capfd.readouterr().err
    assert f"cached library {lib} is damaged (its content differs from the hash recorded when it was " \
           "built): rebuilding it" in err
    x = np.array([0.3, -1.2, 2.0])
    assert np.allclose(np.asarray(compiled(x)).ravel(), np.asarray(fun(x)).ravel(), rtol=1e-13)
    assert file_sha256(lib) == sidecar.read_text().strip() == recorded


def test_a_library_built_before_hashes_were_recorded_is_adopted_when_complete(private_cache, capfd):
    fun = _function()
    codegen.compile_function(fun)
    lib, _ = codegen.library_path(fun)
    sidecar = lib.with_name(lib.name + ".sha256")
    sidecar.unlink()
    mtime = lib.stat().st_mtime_ns
    capfd.readouterr()
    codegen.compile_function(fun)
    assert "damaged" not in capfd.readouterr().err
    assert sidecar.is_file() and lib.stat().st_mtime_ns == mtime  # kept, not rebuilt
    sidecar.unlink()
    truncate(lib)  # a truncated legacy library: its ELF header promises more than the file holds
    assert cache.elf_complete(lib) is False
    codegen.compile_function(fun)
    assert "is damaged (not a complete shared object): rebuilding it" in capfd.readouterr().err
    assert cache.elf_complete(lib) and sidecar.is_file()


def test_the_transcription_rebuilds_damaged_libraries_and_still_solves(private_cache, capfd):
    """The per-point libraries of optimize/nlp/ (the rotor: a one-joint problem, compiled in
    seconds): every cached library damaged, the next transcription rebuilds them all."""
    from motionopt.problem.build import build_problem
    from motionopt.optimize.solve import solve

    from optim_cases import rotor_config

    config = rotor_config()
    config["solver"] = {**config["solver"], "compile": True}
    problem = build_problem(config)
    first = solve(problem, np.linspace(0, 1, 5), options=problem.config["solver"])
    libs = sorted((private_cache / "codegen").glob("*.so"))
    assert first.status == "converged" and libs
    for lib in libs:
        garbage(lib)
    capfd.readouterr()
    again = solve(problem, np.linspace(0, 1, 5), options=problem.config["solver"])
    err = capfd.readouterr().err
    assert err.count("is damaged") == len(libs) and again.timing["libraries_built"] == len(libs)
    assert again.status == "converged" and again.criterion == pytest.approx(first.criterion, rel=1e-9)


def test_a_damaged_fmu_binary_is_rebuilt(private_cache, tmp_path, capfd):
    from motionopt.export.fmu.build import build_fmu
    from test_export_data import make_reference

    ref = make_reference(n=11)
    first = build_fmu(ref, tmp_path / "a.fmu", version=2).read_bytes()
    (binary,) = (private_cache / "fmu-build").glob("*/*.so")
    truncate(binary)
    capfd.readouterr()
    again = build_fmu(ref, tmp_path / "b.fmu", version=2).read_bytes()
    assert "cached FMU binary" in capfd.readouterr().err
    assert again == first  # the same bytes as the first build (deterministic build and zip)
