"""Shared fixtures: the three packaged robots, loaded once per session (RobotModel is immutable)."""

import os

import pytest

from motionopt.model import load_robot


def pytest_configure(config):
    config.addinivalue_line("markers", "codegen: compiles C with the system compiler (one test)")
    # no detached optimized builds after the tests' runs (they would compete with the tests for
    # the cores; tests/test_compile_tiers.py starts one on purpose)
    os.environ.setdefault("MOTIONOPT_BACKGROUND_BUILD", "0")


@pytest.fixture(scope="session")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="session")
def mini_biped():
    return load_robot("mini_biped")


@pytest.fixture(scope="session")
def rotor():
    return load_robot("rotor")


@pytest.fixture(scope="module")
def private_cache_dir(tmp_path_factory):
    """A cache folder of the module's own (MOTIONOPT_CACHE_DIR): its builds (FMUs) never touch the
    user's cache, and every run of the module builds them again."""
    root = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MOTIONOPT_CACHE_DIR", str(root))
        yield root
