"""Test-wide setup: keep rerun (and anything else) out of the real home directory."""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

_HOME = tempfile.mkdtemp(prefix="arcpath-test-home-")
for _var in ("HOME", "XDG_CONFIG_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME", "XDG_STATE_HOME"):
    os.environ[_var] = os.path.join(_HOME, _var.lower()) if _var != "HOME" else _HOME
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["RERUN_ANALYTICS"] = "off"


def pytest_unconfigure(config: pytest.Config) -> None:
    # The run's HOME goes with it: every run used to leave one in the temp directory.
    shutil.rmtree(_HOME, ignore_errors=True)


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--fuzz-long", action="store_true", help="run the fuzz and property tests with large budgets")


@pytest.fixture(scope="module")
def seed():
    """The bundled seed scene (a module may define its own ``seed`` instead)."""
    from .common import seed_scene

    return seed_scene()


@pytest.fixture(scope="module")
def planner(seed):
    """A Planner on the seed scene, its tangent graphs shared by the module's tests."""
    from arcpath.planner.plan import Planner

    return Planner(seed)
